# SPDX-License-Identifier: GPL-3.0-or-later
"""Inputs of the vortex-lattice engine: the validated half wing and the limits of optvl.

Every check here runs before any Fortran call: several bad inputs make optvl return garbage or
end the process (see the package docstring).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from .errors import LatticeInputError

__all__ = [
    "DEFAULT_ALPHAS_DEG",
    "DEFAULT_NCHORD",
    "DEFAULT_NSPAN",
    "INPUT_NAMES",
    "MACH_MAX",
    "MAX_VORTICES",
    "OPTVL_NSMAX",
    "OPTVL_NVMAX",
    "HalfWing",
    "check_alpha",
    "check_density",
    "check_mach",
]


# 6 x 20 = 120 half-wing vortices: 10x the 2x6 OpenAeroStruct mesh of OpenConcept's
# VLMDragPolar. B738 wing: e within 0.05 % of the 20x100 value; ~6 ms per polar.
DEFAULT_NCHORD = 6
DEFAULT_NSPAN = 20

# 0-6 deg spans CL ~0 to ~0.6 at cruise Mach, so the linear Cm fit is centred on the
# operating range; the CD(CL) quadratic is an identity for any three distinct angles.
DEFAULT_ALPHAS_DEG = (0.0, 3.0, 6.0)

# Prandtl-Glauert (AVL's only compressibility model) is singular at M = 1 and
# physically meaningless well before; 0.9 still covers dive Mach of transports.
MACH_MAX = 0.9

# optvl 2.5.0 compile-time limits (NVMAX, NSMAX from get_avl_constants). Beyond
# NVMAX optvl does not complain: it silently returns garbage (CL = -91.9 at 26x200).
OPTVL_NVMAX = 5000
OPTVL_NSMAX = 500
# Conservative cap: a dense LU makes cost ~N^3 (measured: 3 s per solve and 9 s per
# adjoint at 2000 vortices, 10 s / 17 s at 3000), useless for missions long before NVMAX.
MAX_VORTICES = 2000

# Angle of attack sanity range for evaluate(); the lattice is linear, so this is only
# a guard against nonsense (NaN, radians passed as degrees twice, ...).
_ALPHA_MAX_DEG = 30.0

# Leading-edge sweep guard. The lattice stays smooth to ~89 deg on the B738 planform but
# returns nonsense (negative lift) near 90; 80 deg is far beyond any transport wing.
_SWEEP_MAX_DEG = 80.0

_SECTION_KEYS = ("xles", "yles", "zles", "chords")

#: Differentiable inputs and their sizes, in the order of the flattened Jacobian.
INPUT_NAMES: Mapping[str, int] = MappingProxyType(
    {
        "xles": 2,
        "yles": 2,
        "zles": 2,
        "chords": 2,
        "Sref": 1,
        "Cref": 1,
        "Bref": 1,
        "XYZref": 3,
        "mach": 1,
    }
)
# --------------------------------------------------------------------------- inputs


def _vector(name: str, value: Any, size: int) -> np.ndarray:
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise LatticeInputError(f"{name} must be numeric, got {value!r}") from exc
    if arr.size != size:
        raise LatticeInputError(f"{name} must have {size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise LatticeInputError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _positive(name: str, value: Any) -> float:
    (val,) = _vector(name, value, 1)
    if not val > 0.0:
        raise LatticeInputError(f"{name} must be > 0, got {val}")
    return float(val)


@dataclass(frozen=True)
class HalfWing:
    """Trapezoidal half wing (root and tip section) plus reference data.

    Validated on construction, so an instance can always be handed to Fortran.
    Arrays are stored as read-only float copies.

    Parameters
    ----------
    xles, yles, zles : array_like, shape (2,)
        Leading-edge coordinates of root and tip section [m]. The wing is mirrored
        about y = 0, so ``0 <= yles[0] < yles[1]``.
    chords : array_like, shape (2,)
        Root and tip chord [m], finite and > 0. The leading-edge sweep implied by
        ``xles`` and ``yles`` must be within +-80 deg.
    Sref, Cref, Bref : float
        Reference area (full wing), chord and span (full span), all > 0.
    XYZref : array_like, shape (3,)
        Moment reference point [m] (the caller passes the quarter-MAC point). It must
        lie on the symmetry plane, ``|XYZref[1]| <= 1e-9 * Bref`` (stored as exactly 0),
        else roll and yaw moments would not vanish in symmetric flight.

    Raises
    ------
    LatticeInputError
        On any non-finite, mis-shaped or non-physical value.
    """

    xles: np.ndarray
    yles: np.ndarray
    zles: np.ndarray
    chords: np.ndarray
    Sref: float
    Cref: float
    Bref: float
    XYZref: np.ndarray
    _key: bytes = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        put = object.__setattr__  # frozen dataclass: normalise in place once
        for name in _SECTION_KEYS:
            put(self, name, _vector(name, getattr(self, name), 2))
        for name in ("Sref", "Cref", "Bref"):
            put(self, name, _positive(name, getattr(self, name)))
        xyz = _vector("XYZref", self.XYZref, 3)
        if abs(xyz[1]) > 1e-9 * self.Bref:
            raise LatticeInputError(f"XYZref must lie on the symmetry plane y = 0, got y = {xyz[1]}")
        xyz = np.array([xyz[0], 0.0, xyz[2]])
        xyz.setflags(write=False)
        put(self, "XYZref", xyz)
        if not np.all(self.chords > 0.0):
            raise LatticeInputError(f"chords must be > 0, got {self.chords.tolist()}")
        if self.yles[0] < 0.0:
            raise LatticeInputError(f"root yles must be >= 0 (y-symmetry plane), got {self.yles[0]}")
        if not self.yles[1] - self.yles[0] > 0.0:
            raise LatticeInputError(f"semi-span yles[1] - yles[0] must be > 0, got {self.yles.tolist()}")
        sweep = np.degrees(np.arctan2(self.xles[1] - self.xles[0], self.yles[1] - self.yles[0]))
        if abs(sweep) > _SWEEP_MAX_DEG:
            raise LatticeInputError(f"leading-edge sweep {sweep:.2f} deg exceeds +-{_SWEEP_MAX_DEG} deg")
        key = np.concatenate(
            [self.xles, self.yles, self.zles, self.chords, [self.Sref, self.Cref, self.Bref], self.XYZref]
        )
        put(self, "_key", key.tobytes())


def check_mach(mach: Any) -> float:
    """Return ``mach`` as a float in ``[0, MACH_MAX]``, else raise :class:`LatticeInputError`."""
    (val,) = _vector("mach", mach, 1)
    if not 0.0 <= val <= MACH_MAX:
        raise LatticeInputError(f"mach must be in [0, {MACH_MAX}] (Prandtl-Glauert), got {val}")
    return float(val)


def _check_count(name: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise LatticeInputError(f"{name} must be an integer, got {value!r}")
    if value < 1:
        raise LatticeInputError(f"{name} must be >= 1, got {value}")
    return int(value)


def check_density(nchord: Any, nspan: Any, names: tuple[str, str] = ("nchord", "nspan")) -> tuple[int, int]:
    """Return the vortex counts as ints within optvl's limits and the cost cap, else raise.

    ``names`` are what the messages call the two counts (a model's option names, say).
    """
    chord_name, span_name = names
    nchord = _check_count(chord_name, nchord)
    nspan = _check_count(span_name, nspan)
    if nspan > OPTVL_NSMAX:
        raise LatticeInputError(f"{span_name} = {nspan} exceeds optvl's strip limit {OPTVL_NSMAX}")
    if nchord * nspan > MAX_VORTICES:
        raise LatticeInputError(
            f"{chord_name} * {span_name} = {nchord * nspan} exceeds the cap of {MAX_VORTICES} vortices "
            f"(optvl's hard limit is {OPTVL_NVMAX}; cost grows as N^3)"
        )
    return nchord, nspan


def check_alpha(alpha_deg: Any) -> float:
    """Return the angle of attack [deg] as a float within +-30 deg, else raise."""
    (val,) = _vector("alpha_deg", alpha_deg, 1)
    if abs(val) > _ALPHA_MAX_DEG:
        raise LatticeInputError(f"alpha_deg must be within +-{_ALPHA_MAX_DEG}, got {val}")
    return float(val)
