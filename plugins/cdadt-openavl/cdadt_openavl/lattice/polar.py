# SPDX-License-Identifier: GPL-3.0-or-later
"""The result of a lattice solve: the drag and moment polar of one wing at one Mach number.

The three samples of a solve are fitted here (an exact quadratic CD(CL), a least-squares line
Cm(CL), and the exact near-field moment polar of :mod:`~cdadt_openavl.lattice.moment`), and the
samples' adjoint gradients are chained through the fits in closed form.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from .errors import LatticeError
from .inputs import INPUT_NAMES
from .moment import MOMENT_TERMS, moment_at_lift

__all__ = ["OUTPUT_NAMES", "Polar"]

#: Polar coefficients that carry derivatives.
OUTPUT_NAMES = ("CDmin", "k", "CLminD", "Cm0", "dCm_dCL", *MOMENT_TERMS)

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
    lift_slope, lift_cubic, moment_sine, moment_square : float
        The near-field moment polar (:mod:`~cdadt_openavl.lattice.moment`): ``CLff = b s``,
        ``CL = b s + d s**3``, ``Cm = P s c + Q s**2`` in ``s, c = sin, cos(alpha)``. Exact
        for a planar wing (``zles`` all equal), whatever ``XYZref``.
    alphas_deg : tuple of float
        Angles of attack of the samples.
    CL, CD, Cm : numpy.ndarray, shape (3,)
        Raw samples (CLff, CDff, Cm) at ``alphas_deg``.
    CL_near : numpy.ndarray, shape (3,)
        Raw near-field lift at ``alphas_deg``.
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
    lift_slope: float
    lift_cubic: float
    moment_sine: float
    moment_square: float
    alphas_deg: tuple[float, ...]
    CL: np.ndarray
    CD: np.ndarray
    Cm: np.ndarray
    CL_near: np.ndarray
    nchord: int
    nspan: int
    partials: Mapping[str, Mapping[str, Any]] | None = None

    def drag(self, cl: Any) -> np.ndarray:
        """Induced drag coefficient at lift coefficient(s) ``cl``."""
        return self.CDmin + self.k * (np.asarray(cl, dtype=float) - self.CLminD) ** 2

    def moment(self, cl: Any) -> np.ndarray:
        """Pitching-moment coefficient about ``XYZref`` at lift coefficient(s) ``cl``, by the line."""
        return self.Cm0 + self.dCm_dCL * np.asarray(cl, dtype=float)

    def near_field_moment(self, cl: Any) -> tuple[np.ndarray, np.ndarray]:
        """Return Cm about ``XYZref`` and dCm/dCL at near-field lift coefficient(s) ``cl``, exactly."""
        terms = {name: getattr(self, name) for name in MOMENT_TERMS}
        cm, slope, _ = moment_at_lift(np.atleast_1d(np.asarray(cl, dtype=float)), terms)
        return cm, slope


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
