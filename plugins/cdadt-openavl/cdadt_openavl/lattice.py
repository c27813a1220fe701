# SPDX-License-Identifier: GPL-3.0-or-later
r"""Vortex-lattice engine: exact induced-drag polars of a trapezoidal half wing via optvl.

This module depends only on numpy and optvl (imported lazily). It turns a two-section
half wing into the coefficients of the drag polar the loads model reports,

.. math:: C_D = C_{D,min} + k\,(C_L - C_{L,minD})^2, \qquad C_m = C_{m0} + \frac{dC_m}{dC_L} C_L,

with exact derivatives from optvl's adjoint, and validates every input before any
Fortran runs (several bad inputs make optvl return garbage or end the process).

Public surface
--------------
* :class:`HalfWing` - validated geometry and reference data.
* :class:`LatticeEngine` - owns one reusable ``OVLSolver`` per lattice density;
  :meth:`LatticeEngine.solve` (values), :meth:`LatticeEngine.solve_with_derivatives`,
  :meth:`LatticeEngine.evaluate` (raw coefficients at one angle of attack).
* :class:`Polar` - result of a solve.
* :func:`mach_weights`, :func:`interpolate` - natural cubic spline over Mach samples
  (by default in the Prandtl-Glauert factor), linear in the sample values.

CL and CD of the polar are the Trefftz-plane pair (CLff, CDff), for which the quadratic
is exact; the near-field CL differs by ~0.3 % and its CD is not exactly quadratic.
* :class:`LatticeError`, :class:`LatticeInputError` - the only exceptions raised on
  purpose.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
import threading
import warnings
import weakref
from collections import OrderedDict
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ._capture import FdCapture, gfortran_flushers

__all__ = [
    "DEFAULT_ALPHAS_DEG",
    "DEFAULT_NCHORD",
    "DEFAULT_NSPAN",
    "INPUT_NAMES",
    "MACH_MAX",
    "MAX_VORTICES",
    "OUTPUT_NAMES",
    "HalfWing",
    "LatticeEngine",
    "LatticeError",
    "LatticeInputError",
    "Polar",
    "interpolate",
    "mach_weights",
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

# Residual tolerance for the coefficients that must vanish in symmetric flight.
_SYMMETRY_TOL = 1e-9

# Spacing: cosine chordwise (clusters at leading and trailing edge, standard for VLM).
# Cosine spanwise too, not -sine (tip only): a swept wing's root on the symmetry plane
# is a planform kink with a steep loading gradient. Measured on the B738 wing, e at 6x20
# is 0.04 % off the 20x100 value with cosine and 0.07 % with -sine (M = 0).
_CSPACE = 1.0
_SSPACE = 1.0

_SURFACE = "Wing"
_SECTION_KEYS = ("xles", "yles", "zles", "chords")
_REF_KEYS = ("Sref", "Cref", "Bref", "XYZref")
_CG_KEYS = ("X cg", "Y cg", "Z cg")
_FUNCS = ("CLff", "CDff", "Cm")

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
#: Polar coefficients that carry derivatives.
OUTPUT_NAMES = ("CDmin", "k", "CLminD", "Cm0", "dCm_dCL")

_N_IN = sum(INPUT_NAMES.values())

# Messages optvl/AVL/LAPACK print instead of raising.
_FAILURE_MARKERS = (
    "Cannot trim",
    "Trim convergence failed",
    "Array overflow",
    "DGETRF",
    "parameter number",
    "NaN",
    "Error",
    "ERROR",
    "***",
)

# MExt hard-codes this path for the symlink to the bundled libgfortran (Linux).
_LIBS_LINK = "/tmp/optvl.libs"


class LatticeError(Exception):
    """The vortex-lattice engine failed (bad solver output, optvl error message)."""


class LatticeInputError(LatticeError, ValueError):
    """An input was rejected before reaching Fortran."""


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


def _check_mach(mach: Any) -> float:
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


def _check_density(nchord: Any, nspan: Any) -> tuple[int, int]:
    nchord = _check_count("nchord", nchord)
    nspan = _check_count("nspan", nspan)
    if nspan > OPTVL_NSMAX:
        raise LatticeInputError(f"nspan = {nspan} exceeds optvl's strip limit {OPTVL_NSMAX}")
    if nchord * nspan > MAX_VORTICES:
        raise LatticeInputError(
            f"nchord * nspan = {nchord * nspan} exceeds the cap of {MAX_VORTICES} vortices "
            f"(optvl's hard limit is {OPTVL_NVMAX}; cost grows as N^3)"
        )
    return nchord, nspan


def _check_alpha(alpha_deg: Any) -> float:
    (val,) = _vector("alpha_deg", alpha_deg, 1)
    if abs(val) > _ALPHA_MAX_DEG:
        raise LatticeInputError(f"alpha_deg must be within +-{_ALPHA_MAX_DEG}, got {val}")
    return float(val)


# --------------------------------------------------------------------------- result


@dataclass(frozen=True)
class Polar:
    """Induced-drag and pitching-moment polar of one wing at one Mach number.

    Attributes
    ----------
    mach : float
    CDmin, k, CLminD : float
        ``CD = CDmin + k * (CL - CLminD)**2`` with CL, CD the Trefftz-plane pair. Exact
        for the lattice (it is linear in the circulation).
    Cm0, dCm_dCL : float
        Least-squares line ``Cm = Cm0 + dCm_dCL * CL`` through the three samples
        (Cm about ``XYZref``, body axes). Not exact: the near-field moment carries
        ``sin(alpha) cos(alpha)`` terms, ~1e-3 off the line over 0-8 deg.
    alphas_deg : tuple of float
        Angles of attack of the samples.
    CL, CD, Cm : numpy.ndarray, shape (3,)
        Raw samples (CLff, CDff, Cm) at ``alphas_deg``.
    nchord, nspan : int
        Lattice density used.
    partials : dict or None
        ``partials[out][inp]`` for ``out`` in :data:`OUTPUT_NAMES` (the drag terms
        CDmin, k, CLminD only, with ``moments=False``) and ``inp`` in
        :data:`INPUT_NAMES`: a float for scalar inputs, an array of the input's shape
        otherwise. ``None`` from :meth:`LatticeEngine.solve`.
    """

    mach: float
    CDmin: float
    k: float
    CLminD: float
    Cm0: float
    dCm_dCL: float
    alphas_deg: tuple[float, ...]
    CL: np.ndarray
    CD: np.ndarray
    Cm: np.ndarray
    nchord: int
    nspan: int
    partials: Mapping[str, Mapping[str, Any]] | None = None

    def drag(self, cl: Any) -> np.ndarray:
        """Induced drag coefficient at lift coefficient(s) ``cl``."""
        return self.CDmin + self.k * (np.asarray(cl, dtype=float) - self.CLminD) ** 2

    def moment(self, cl: Any) -> np.ndarray:
        """Pitching-moment coefficient about ``XYZref`` at lift coefficient(s) ``cl``."""
        return self.Cm0 + self.dCm_dCL * np.asarray(cl, dtype=float)


def _fit(cl: np.ndarray, cd: np.ndarray, cm: np.ndarray) -> tuple[np.ndarray, ...]:
    """Quadratic CD(CL) through 3 points and least-squares line Cm(CL).

    Returns the values and the linear maps needed to differentiate them.
    """
    # Closed forms rather than np.linalg: a LAPACK call, however small, wakes OpenBLAS's worker
    # threads, which then spin for the rest of a mission (see _solve_tridiagonal).
    vand = np.vander(cl, 3, increasing=True)  # rows [1, CL, CL^2]
    x0, x1, x2 = cl
    if abs((x1 - x0) * (x2 - x0) * (x2 - x1)) < 1e-14:  # the Vandermonde determinant
        raise LatticeError(f"lift samples are (nearly) coincident: CL = {cl.tolist()}")
    # Column i of the inverse holds the coefficients of the i-th Lagrange basis polynomial.
    vinv = np.empty((3, 3))
    for i, (xi, xj, xk) in enumerate(((x0, x1, x2), (x1, x0, x2), (x2, x0, x1))):
        vinv[:, i] = np.array([xj * xk, -(xj + xk), 1.0]) / ((xi - xj) * (xi - xk))
    a, b, c = vinv @ cd
    if not c > 0.0:
        raise LatticeError(f"induced-drag curvature k = {c} is not positive")
    amat = vand[:, :2]
    (p, q), (_, r) = amat.T @ amat
    ninv = np.array([[r, -q], [-q, p]]) / (p * r - q * q)
    m0, m1 = ninv @ (amat.T @ cm)
    return np.array([a, b, c]), vinv, np.array([m0, m1]), amat, ninv


def _polar_partials(
    cl: np.ndarray,
    coef: np.ndarray,
    vinv: np.ndarray,
    mline: np.ndarray,
    amat: np.ndarray,
    ninv: np.ndarray,
    cm: np.ndarray,
    g_cl: np.ndarray,
    g_cd: np.ndarray,
    g_cm: np.ndarray,
) -> np.ndarray:
    """Chain sample gradients (3 x n_in each) through the fits; returns (5, n_in)."""
    _, b, c = coef
    # Differentiating V(CL) p = CD: V dp = dCD - (dV) p, and (dV) p = CD'(CL_i) dCL_i.
    slope = b + 2.0 * c * cl
    dp = vinv @ (g_cd - slope[:, None] * g_cl)
    da, db, dc = dp
    d_k = dc
    d_clmin = -db / (2.0 * c) + b * dc / (2.0 * c**2)
    d_cdmin = da - b * db / (2.0 * c) + b**2 * dc / (4.0 * c**2)
    # Least squares m = N^-1 A^T y: dm = N^-1 [A^T (dy - dA m) + dA^T r], r = y - A m.
    m1 = mline[1]
    resid = cm - amat @ mline
    rhs = amat.T @ (g_cm - m1 * g_cl)
    rhs[1] += resid @ g_cl
    dm = ninv @ rhs
    return np.vstack([d_cdmin, d_k, d_clmin, dm[0], dm[1]])


def _split_partials(jac: np.ndarray) -> Mapping[str, Mapping[str, Any]]:
    out: dict[str, Mapping[str, Any]] = {}
    for row, name in zip(jac, OUTPUT_NAMES[: len(jac)], strict=True):
        entry: dict[str, Any] = {}
        start = 0
        for inp, size in INPUT_NAMES.items():
            seg = row[start : start + size].copy()
            start += size
            if inp in ("Sref", "Cref", "Bref", "mach"):
                entry[inp] = float(seg[0])
            else:
                seg.setflags(write=False)
                entry[inp] = seg
        out[name] = MappingProxyType(entry)  # cached polars are shared: keep them intact
    return MappingProxyType(out)


# --------------------------------------------------------------------------- engine


@contextlib.contextmanager
def _temp_dir_off_sys_path() -> Iterator[None]:
    """Hide the temp directory from ``sys.path`` while optvl copies its library there.

    optvl names each library copy after a fresh ``mkdtemp`` directory and refuses it ("tmp
    directory collision") if that name is importable, which it always is when the temp
    directory is on ``sys.path`` (a script or the working directory in /tmp).
    """
    temp = os.path.realpath(tempfile.gettempdir())
    hidden = [(i, entry) for i, entry in enumerate(sys.path) if os.path.realpath(entry or os.getcwd()) == temp]
    for i, _ in reversed(hidden):
        del sys.path[i]
    try:
        yield
    finally:
        for i, entry in hidden:
            sys.path.insert(i, entry)


def _load_solver_class() -> type:
    """Import optvl lazily (1-2 s, ~200 MB), asking for unbuffered Fortran units."""
    # Only effective if libgfortran is not loaded yet (numpy's wheel loads one), hence
    # FdCapture also flushes the Fortran units explicitly.
    os.environ["GFORTRAN_UNBUFFERED_PRECONNECTED"] = "y"
    import optvl

    return optvl.OVLSolver


def _cleanup(tmp_dirs: list[str], link_state: dict[str, bool], capture: FdCapture) -> None:
    """Remove what optvl's MExt left on disk for our solvers (runs once, at close/exit)."""
    for path in tmp_dirs:
        # MExt normally deletes its package dir right after loading the library; this
        # covers the cases where it did not (e.g. an exception during loading).
        shutil.rmtree(path, ignore_errors=True)
    if link_state.get("created") and os.path.islink(_LIBS_LINK):
        # Only the link this process created. Another process that found it existing
        # may still be about to dlopen; LatticeEngine retries once for that race.
        try:
            os.unlink(_LIBS_LINK)
        except OSError:
            pass
    capture.close()


class _Slot:
    """One OVLSolver and the state it was last set to."""

    __slots__ = ("mach", "solver", "wing_key")

    def __init__(self, solver: Any, wing_key: bytes, mach: float) -> None:
        self.solver = solver
        self.wing_key = wing_key
        self.mach = mach


class LatticeEngine:
    """Owner of reusable optvl solvers, one per lattice density ``(nchord, nspan)``.

    An ``OVLSolver`` never frees its memory (~3 MB at 6x20, ~37 MB at 12x40 after an
    adjoint), so a solver is created once per density and updated in place for every
    new geometry and Mach number. The caller owns the engine; there is no module-level
    state.

    Not thread-safe: optvl holds the GIL, shares Fortran state per solver, and the
    output capture redirects process-wide file descriptors. Concurrent calls on one
    engine raise :class:`LatticeError`; do not use two engines from two threads.

    Parameters
    ----------
    alphas_deg : sequence of 3 floats, optional
        Angles of attack [deg] of the three samples behind every polar.
    cache_size : int, optional
        Number of recent polars remembered per engine (0 disables). Repeated calls with
        identical inputs, as OpenMDAO makes, then cost a dictionary lookup.
    """

    def __init__(self, alphas_deg: tuple[float, ...] = DEFAULT_ALPHAS_DEG, cache_size: int = 64) -> None:
        alphas = tuple(_check_alpha(a) for a in alphas_deg)
        if len(alphas) != 3 or len(set(alphas)) != 3:
            raise LatticeInputError(f"alphas_deg must be 3 distinct angles, got {alphas_deg!r}")
        if isinstance(cache_size, bool) or not isinstance(cache_size, int) or cache_size < 0:
            raise LatticeInputError(f"cache_size must be an integer >= 0, got {cache_size!r}")
        self._alphas = alphas
        self._cache_size = cache_size
        self._cache: OrderedDict[tuple, Polar] = OrderedDict()
        self._slots: dict[tuple[int, int], _Slot] = {}
        self._solver_cls: type | None = None
        self._busy = threading.Lock()
        self._capture = FdCapture()
        self._tmp_dirs: list[str] = []
        self._link_state: dict[str, bool] = {"created": False}
        self._closed = False
        self._finalizer = weakref.finalize(self, _cleanup, self._tmp_dirs, self._link_state, self._capture)

    # ----------------------------------------------------------------- public API

    @property
    def alphas_deg(self) -> tuple[float, ...]:
        """Angles of attack [deg] of the three samples."""
        return self._alphas

    @property
    def densities(self) -> tuple[tuple[int, int], ...]:
        """Lattice densities ``(nchord, nspan)`` that currently own a solver."""
        return tuple(self._slots)

    def solve(self, wing: HalfWing, mach: float, nchord: int = DEFAULT_NCHORD, nspan: int = DEFAULT_NSPAN) -> Polar:
        """Polar values only (three lattice solves, no adjoint).

        Parameters
        ----------
        wing : HalfWing
            Geometry and reference data.
        mach : float
            Freestream Mach number, ``0 <= mach <= MACH_MAX``.
        nchord, nspan : int
            Chordwise and spanwise vortex counts of the half wing.

        Returns
        -------
        Polar
            With ``partials = None``.

        Raises
        ------
        LatticeInputError
            Invalid inputs (before any Fortran call).
        LatticeError
            optvl printed a failure message or returned non-finite / asymmetric results.
        """
        return self._polar(wing, mach, nchord, nspan, derivatives=0)

    def solve_with_derivatives(
        self,
        wing: HalfWing,
        mach: float,
        nchord: int = DEFAULT_NCHORD,
        nspan: int = DEFAULT_NSPAN,
        moments: bool = True,
    ) -> Polar:
        """Polar values and their exact partials (optvl adjoint at each sample).

        Adjoint solves for CLff, CDff and (with ``moments``) Cm at each angle with non-zero
        circulation (two with the default angles), chained analytically through the fits.
        Parameters, return and exceptions as :meth:`solve`, with :attr:`Polar.partials`
        filled, including the Mach derivative. ``moments=False`` differentiates the drag
        terms (CDmin, k, CLminD) only: the adjoint's cost is linear in the number of
        functions, so a caller that differentiates drag alone saves a third.
        """
        return self._polar(wing, mach, nchord, nspan, derivatives=2 if moments else 1)

    def evaluate(
        self,
        wing: HalfWing,
        mach: float,
        alpha_deg: float,
        nchord: int = DEFAULT_NCHORD,
        nspan: int = DEFAULT_NSPAN,
    ) -> dict[str, float]:
        """Raw lattice coefficients at one angle of attack (for checks and diagnostics).

        Returns
        -------
        dict
            Keys ``CL CD CY Cl Cm Cn`` (near field, body-axis moments about ``XYZref``)
            and ``CLff CDff CYff`` (Trefftz plane).
        """
        alpha = _check_alpha(alpha_deg)
        with self._session(wing, mach, nchord, nspan) as slot:
            forces = self._run(slot, alpha)
        keys = ("CL", "CD", "CY", "Cl", "Cm", "Cn", "CLff", "CDff", "CYff")
        return {key: float(forces[key]) for key in keys}

    def close(self) -> None:
        """Drop the solvers and remove optvl's temporary files now (else at exit).

        The Fortran memory itself cannot be returned to the OS.
        """
        self._closed = True
        self._slots.clear()
        self._cache.clear()
        self._finalizer()

    # ----------------------------------------------------------------- internals

    def _polar(self, wing: HalfWing, mach: float, nchord: int, nspan: int, derivatives: int) -> Polar:
        """Solve (or recall) one polar; ``derivatives`` 0 none, 1 drag terms, 2 drag and moment."""
        if not isinstance(wing, HalfWing):
            raise LatticeInputError(f"wing must be a HalfWing, got {type(wing).__name__}")
        mach = _check_mach(mach)
        nchord, nspan = _check_density(nchord, nspan)
        key = (wing._key, mach, nchord, nspan)
        for level in range(2, derivatives - 1, -1):  # a richer cached result serves a poorer request
            hit = self._cache.get((*key, level))
            if hit is not None:
                self._cache.move_to_end((*key, level))
                return hit
        funcs = _FUNCS if derivatives == 2 else _FUNCS[:2]

        n = len(self._alphas)
        cl, cd, cm = np.empty(n), np.empty(n), np.empty(n)
        grads = {f: np.zeros((n, _N_IN)) for f in _FUNCS}
        with self._session(wing, mach, nchord, nspan) as slot:
            for i, alpha in enumerate(self._alphas):
                forces = self._run(slot, alpha)
                cl[i], cd[i], cm[i] = forces["CLff"], forces["CDff"], forces["Cm"]
                # Sections are flat plates at zero incidence and no input twists them, so
                # the freestream lies in every panel at alpha = 0: circulation vanishes for
                # every geometry and Mach, and so do the gradients. Saves 3 of 9 adjoints.
                trivial = all(float(forces[k]) == 0.0 for k in ("CL", "CLff", "CDff", "Cm"))
                if derivatives and not trivial:
                    sens = slot.solver.execute_run_sensitivities(list(funcs))
                    for func in funcs:
                        grads[func][i] = self._flatten(sens[func])
            if derivatives:
                # With iysym=1 an adjoint call leaves CL reading half until the next
                # solve; re-solve so the solver's state is consistent for later users.
                self._run(slot, self._alphas[-1])
                for func in funcs:
                    self._require_finite(slot, f"d{func}", grads[func])

        coef, vinv, mline, amat, ninv = _fit(cl, cd, cm)
        a, b, c = coef
        partials = None
        if derivatives:
            jac = _polar_partials(cl, coef, vinv, mline, amat, ninv, cm, grads["CLff"], grads["CDff"], grads["Cm"])
            partials = _split_partials(jac if derivatives == 2 else jac[:3])
        for arr in (cl, cd, cm):
            arr.setflags(write=False)
        polar = Polar(
            mach=mach,
            CDmin=float(a - b * b / (4.0 * c)),
            k=float(c),
            CLminD=float(-b / (2.0 * c)),
            Cm0=float(mline[0]),
            dCm_dCL=float(mline[1]),
            alphas_deg=self._alphas,
            CL=cl,
            CD=cd,
            Cm=cm,
            nchord=nchord,
            nspan=nspan,
            partials=partials,
        )
        if self._cache_size:
            self._cache[(*key, derivatives)] = polar
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        return polar

    @staticmethod
    def _flatten(sens: dict[str, Any]) -> np.ndarray:
        geom = sens[_SURFACE]
        parts = [np.asarray(geom[k], dtype=float).reshape(-1) for k in _SECTION_KEYS]
        parts += [np.asarray(sens[k], dtype=float).reshape(-1) for k in _REF_KEYS[:3]]
        # optvl's XYZref seed is always 0; the moment reference acts through "X/Y/Z cg".
        parts.append(np.array([float(sens[k]) for k in _CG_KEYS]))
        parts.append(np.asarray(sens["Mach"], dtype=float).reshape(-1))
        return np.concatenate(parts)

    def _session(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> _Session:
        if self._closed:
            raise LatticeError("LatticeEngine is closed")
        if not isinstance(wing, HalfWing):
            raise LatticeInputError(f"wing must be a HalfWing, got {type(wing).__name__}")
        return _Session(self, wing, _check_mach(mach), *_check_density(nchord, nspan))

    def _slot_for(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> _Slot:
        """Solver for this density, set to ``wing`` and ``mach`` (inside the capture)."""
        slot = self._slots.get((nchord, nspan))
        if slot is None:
            solver = self._new_solver(wing, mach, nchord, nspan)
            slot = self._slots[(nchord, nspan)] = _Slot(solver, wing._key, mach)
            return slot
        solver = slot.solver
        if slot.wing_key != wing._key:
            slot.wing_key = b""  # mark unknown until the update completes
            solver.set_surface_params({_SURFACE: {k: getattr(wing, k).copy() for k in _SECTION_KEYS}})
            solver.set_reference_data({k: np.array(getattr(wing, k), dtype=float) for k in _REF_KEYS})
            # AVL's run case takes the moment reference from the "X/Y/Z cg" parameters
            # (copied from XYZref only at load time): XYZref alone does not move it.
            for name, value in zip(_CG_KEYS, wing.XYZref, strict=True):
                solver.set_parameter(name, float(value))
            slot.wing_key = wing._key
        if slot.mach != mach:
            slot.mach = float("nan")
            solver.set_parameter("Mach", mach)
            slot.mach = mach
        return slot

    def _new_solver(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> Any:
        if self._solver_cls is None:
            self._solver_cls = _load_solver_class()
        config = {
            "title": "cdadt half wing",
            "mach": mach,
            "iysym": 1,
            "izsym": 0,
            "zsym": 0.0,
            "Sref": wing.Sref,
            "Cref": wing.Cref,
            "Bref": wing.Bref,
            "XYZref": wing.XYZref.copy(),
            "surfaces": {
                _SURFACE: {
                    "num_sections": 2,
                    "nchordwise": nchord,
                    "cspace": _CSPACE,
                    "nspan": nspan,
                    "sspace": _SSPACE,
                    # without it optvl builds 0 strips and LAPACK ends the process
                    "use surface spacing": True,
                    **{k: getattr(wing, k).copy() for k in _SECTION_KEYS},
                }
            },
        }
        link_existed = os.path.lexists(_LIBS_LINK)
        try:
            with _temp_dir_off_sys_path():
                try:
                    solver = self._solver_cls(input_dict=config)
                except ImportError:
                    # Another process removed the shared libgfortran link between MExt's
                    # check and its dlopen; MExt recreates it on a second attempt.
                    link_existed = os.path.lexists(_LIBS_LINK)
                    solver = self._solver_cls(input_dict=config)
        except (ImportError, OSError, ValueError, TypeError, KeyError) as exc:
            raise LatticeError(f"could not build the optvl solver: {exc}") from exc
        # A new library copy may have brought its own libgfortran: refresh the flushers.
        self._capture.flushers = gfortran_flushers()
        if not link_existed and os.path.islink(_LIBS_LINK):
            self._link_state["created"] = True
        lib_file = getattr(solver.avl, "__file__", None)
        if lib_file:
            self._tmp_dirs.append(os.path.dirname(lib_file))
        if solver.NVMAX < OPTVL_NVMAX or solver.NSMAX < OPTVL_NSMAX:
            raise LatticeError(f"optvl limits changed (NVMAX={solver.NVMAX}, NSMAX={solver.NSMAX})")
        return solver

    def _run(self, slot: _Slot, alpha: float) -> dict[str, float]:
        solver = slot.solver
        solver.set_variable("alpha", alpha)
        solver.execute_run()
        forces = solver.get_total_forces()
        values = np.array([forces[k] for k in ("CL", "CD", "Cm", "CLff", "CDff")], dtype=float)
        self._require_finite(slot, f"coefficients at alpha = {alpha} deg", values)
        side = max(abs(float(forces[k])) for k in ("CY", "Cl", "Cn", "CYff"))
        if side > _SYMMETRY_TOL:
            raise LatticeError(f"asymmetric result in symmetric flight (max |CY, Cl, Cn, CYff| = {side:.3g})")
        return forces

    def _require_finite(self, slot: _Slot, what: str, values: np.ndarray) -> None:
        if not np.all(np.isfinite(values)):
            # optvl stays NaN after a NaN solve; retire the solver (its memory is lost).
            self._slots = {d: s for d, s in self._slots.items() if s is not slot}
            raise LatticeError(f"optvl returned non-finite {what}")


class _Session:
    """Context: busy-lock, Fortran output capture, solver prepared for one request."""

    def __init__(self, engine: LatticeEngine, wing: HalfWing, mach: float, nchord: int, nspan: int) -> None:
        self._engine = engine
        self._args = (wing, mach, nchord, nspan)

    def __enter__(self) -> _Slot:
        engine = self._engine
        if not engine._busy.acquire(blocking=False):
            raise LatticeError("LatticeEngine is already in use (it is not thread-safe)")
        try:
            engine._capture.__enter__()
            try:
                return engine._slot_for(*self._args)
            except BaseException:
                engine._capture.__exit__(None, None, None)
                raise
        except BaseException:
            engine._busy.release()
            raise

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        engine = self._engine
        try:
            engine._capture.__exit__(None, None, None)
            text = engine._capture.text.strip()
        finally:
            engine._busy.release()
        if text and exc is None:
            bad = [m for m in _FAILURE_MARKERS if m in text]
            if bad:
                # The solver's state after such a message is unknown: retire it.
                engine._slots.pop(self._args[2:], None)
                raise LatticeError(f"optvl reported a failure: {text[:500]}")
            # Normal runs print nothing: unknown output is surfaced, not swallowed.
            warnings.warn(f"unexpected optvl output: {text[:500]}", RuntimeWarning, stacklevel=3)
        if text and exc is not None and isinstance(exc, LatticeError):
            exc.args = (f"{exc.args[0] if exc.args else ''} [optvl output: {text[:500]}]",)


# --------------------------------------------------------------------------- Mach


def mach_weights(samples: Any, mach: Any, variable: str = "pg") -> tuple[np.ndarray, np.ndarray]:
    """Natural cubic spline weights over Mach samples, and their Mach derivative.

    The spline through values ``y_j`` at ``samples[j]`` is ``s(M) = sum_j w_j(M) y_j``,
    so the same weights interpolate values and their geometry derivatives alike.
    Outside the sample range the spline continues linearly in the interpolation
    variable (C2, as the natural end condition has zero curvature).

    Parameters
    ----------
    samples : array_like, shape (n,)
        Strictly increasing Mach samples, ``n >= 2`` (n = 2 gives linear interpolation).
    mach : float or array_like, shape (m,)
        Evaluation point(s).
    variable : {"pg", "mach"}, optional
        Abscissa of the spline. ``"pg"`` (default) uses the Prandtl-Glauert factor
        ``1 / sqrt(1 - M**2)``: the lattice depends on Mach only through it, its slope
        is zero at M = 0 like the lattice's, and on the B738 wing it halves the
        interpolation error of ``k`` and ``dCm_dCL`` relative to plain Mach.
        Requires ``0 <= M < 1`` for samples and evaluation points.

    Returns
    -------
    w, dw_dmach : numpy.ndarray
        Shape ``(n,)`` for scalar ``mach``, else ``(m, n)``.
    """
    xs = np.asarray(samples, dtype=float).reshape(-1)
    if xs.size < 2 or not np.all(np.isfinite(xs)) or not np.all(np.diff(xs) > 0.0):
        raise LatticeInputError(f"samples must be >= 2 finite, strictly increasing values, got {xs.tolist()}")
    scalar = np.ndim(mach) == 0
    m = np.asarray(mach, dtype=float).reshape(-1)
    if not np.all(np.isfinite(m)):
        raise LatticeInputError("mach must be finite")
    if variable == "mach":
        w, dw = _spline_weights(xs, m)
    elif variable == "pg":
        if xs[0] < 0.0 or xs[-1] >= 1.0 or np.any(m < 0.0) or np.any(m >= 1.0):
            raise LatticeInputError("variable='pg' needs 0 <= Mach < 1 for samples and evaluation points")
        w, dw = _spline_weights(1.0 / np.sqrt(1.0 - xs**2), 1.0 / np.sqrt(1.0 - m**2))
        dw = dw * (m / (1.0 - m**2) ** 1.5)[:, None]
    else:
        raise LatticeInputError(f"variable must be 'pg' or 'mach', got {variable!r}")
    if scalar:
        return w[0], dw[0]
    return w, dw


def _solve_tridiagonal(off_diagonal: np.ndarray, diagonal: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Solve a symmetric, diagonally dominant tridiagonal system by elimination (Thomas).

    Written out rather than ``np.linalg.solve``: this runs at every mission evaluation, and a
    LAPACK call, however small, wakes OpenBLAS's worker threads, which then spin and burn a
    core for the rest of the mission.
    """
    size = len(diagonal)
    pivots = diagonal.astype(float)
    solution = rhs.astype(float)
    for i in range(1, size):
        factor = off_diagonal[i - 1] / pivots[i - 1]
        pivots[i] -= factor * off_diagonal[i - 1]
        solution[i] -= factor * solution[i - 1]
    solution[-1] /= pivots[-1]
    for i in range(size - 2, -1, -1):
        solution[i] = (solution[i] - off_diagonal[i] * solution[i + 1]) / pivots[i]
    return solution


def _spline_weights(xs: np.ndarray, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural cubic spline weights (m, n) and their x-derivative at points ``m``."""
    n = xs.size
    h = np.diff(xs)
    # Second derivatives s''(x_j) = Q @ y: natural spline (zero at both ends).
    q = np.zeros((n, n))
    if n > 2:
        diagonal = (h[:-1] + h[1:]) / 3.0
        off_diagonal = h[1:-1] / 6.0  # symmetric tridiagonal
        rhs = np.zeros((n - 2, n))
        for r in range(n - 2):
            rhs[r, r] += 1.0 / h[r]
            rhs[r, r + 1] -= 1.0 / h[r] + 1.0 / h[r + 1]
            rhs[r, r + 2] += 1.0 / h[r + 1]
        q[1:-1] = _solve_tridiagonal(off_diagonal, diagonal, rhs)
    eye = np.eye(n)
    idx = np.clip(np.searchsorted(xs, m, side="right") - 1, 0, n - 2)
    x0, hi = xs[idx], h[idx]
    t = (m - x0) / hi
    inside = (m >= xs[0]) & (m <= xs[-1])
    tc = np.clip(t, 0.0, 1.0)  # clamp the cubic part; extrapolate with the end slope
    a, b = 1.0 - tc, tc
    y0, y1 = eye[idx], eye[idx + 1]
    q0, q1 = q[idx], q[idx + 1]
    w_in = a[:, None] * y0 + b[:, None] * y1 + ((a**3 - a) * hi**2 / 6.0)[:, None] * q0
    w_in += ((b**3 - b) * hi**2 / 6.0)[:, None] * q1
    dw = (y1 - y0) / hi[:, None] - ((3 * a**2 - 1) * hi / 6.0)[:, None] * q0
    dw += ((3 * b**2 - 1) * hi / 6.0)[:, None] * q1
    xe = np.where(m < xs[0], xs[0], xs[-1])
    w = np.where(inside[:, None], w_in, w_in + (m - xe)[:, None] * dw)
    return w, dw


def interpolate(samples: Any, values: Any, mach: Any, variable: str = "pg") -> tuple[np.ndarray, np.ndarray]:
    """Natural cubic spline of ``values`` (sampled at ``samples``) evaluated at ``mach``.

    Parameters
    ----------
    samples : array_like, shape (n,)
        Strictly increasing Mach samples.
    values : array_like, shape (n, ...)
        One entry per sample; trailing dimensions are interpolated independently.
    mach : float or array_like, shape (m,)
        Evaluation point(s).
    variable : {"pg", "mach"}, optional
        Spline abscissa, see :func:`mach_weights`.

    Returns
    -------
    value, dvalue_dmach : numpy.ndarray
        Shape ``values.shape[1:]`` for scalar ``mach``, else ``(m,) + values.shape[1:]``.
    """
    w, dw = mach_weights(samples, mach, variable)
    vals = np.asarray(values, dtype=float)
    if vals.shape[:1] != w.shape[-1:]:
        raise LatticeInputError(f"values must have {w.shape[-1]} rows, got shape {vals.shape}")
    return np.tensordot(w, vals, axes=(-1, 0)), np.tensordot(dw, vals, axes=(-1, 0))
