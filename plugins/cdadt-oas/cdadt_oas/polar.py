r"""The drag polar through OpenAeroStruct's solutions, and the Mach spline between polars.

The mission prescribes CL; the lattice is solved at a few angles of attack instead. The mesh is
flat, so the flow at :math:`-\alpha` is the mirror image of the flow at :math:`\alpha`:
:math:`C_D` is an even function of :math:`C_L`, and zero at :math:`C_L = 0` (no circulation).
The polar is the polynomial in :math:`s = C_L^2` through the origin and the samples,

.. math:: C_D(C_L) = \sum_j C_{D,j}\, L_j(C_L^2), \qquad
   L_j(s) = \prod_{m \ne j} \frac{s - s_m}{s_j - s_m}, \quad s_0 = 0,

in Lagrange form, so that its derivatives with respect to the samples are closed forms (moving a
node :math:`s_j` changes the interpolant by :math:`-p'(s_j) L_j`). OpenAeroStruct's near-field
CD is not exactly a polynomial in CL (its wake turns with the freestream); with three samples
the fit is within 2e-7 relative of the solved drag from 1 to 14 deg (see the tests).

The pitching moment of the flat mesh is an odd function of :math:`C_L`, so :math:`C_m / C_L`
is even; the moment polar is :math:`C_L` times the polynomial in :math:`s` through the samples'
:math:`C_{m,j} / C_{L,j}` (no origin: its value there, the zero-lift limit of the moment arm, is
what the samples fix),

.. math:: C_m(C_L) = C_L \sum_j \frac{C_{m,j}}{C_{L,j}}\, \ell_j(C_L^2),

with :math:`\ell_j` the Lagrange basis on the samples alone. With three samples it is within
4e-7 of the largest solved moment from 2 to 10 deg on the B738 wing (see the tests).

Between Mach samples the polars are combined with a natural cubic spline in the
Prandtl-Glauert factor :math:`1/\sqrt{1 - M^2}`, the variable the compressible lattice depends
on; the weights are linear in the sample values, so values and planform derivatives are
interpolated alike and the Mach derivative reported is the spline's own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "MachSpline",
    "even_polar",
    "even_polar_sensitivity",
    "odd_polar",
    "odd_polar_sensitivity",
    "power_coefficients",
    "powers",
]


def _basis(nodes: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lagrange basis on ``[0, *nodes]`` for the nodes only (the origin's value is zero).

    Returns ``L`` and ``dL/ds``, each of shape ``(len(s), len(nodes))``.
    """
    every = np.concatenate([[0.0], nodes])
    n = len(every)
    basis = np.empty((len(s), n - 1))
    slope = np.empty((len(s), n - 1))
    for j in range(1, n):
        others = np.delete(every, j)
        denominator = np.prod(every[j] - others)
        factors = s[:, None] - others[None, :]  # (points, n - 1)
        basis[:, j - 1] = np.prod(factors, axis=1) / denominator
        # d/ds of a product: the sum over leaving out one factor at a time.
        total = np.zeros(len(s))
        for leave in range(len(others)):
            total += np.prod(np.delete(factors, leave, axis=1), axis=1)
        slope[:, j - 1] = total / denominator
    return basis, slope


def even_polar(cl_samples: np.ndarray, cd_samples: np.ndarray, cl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return CD and dCD/dCL at ``cl`` from the even polar through the samples.

    Parameters
    ----------
    cl_samples, cd_samples : numpy.ndarray, shape (n,)
        The solved coefficients, CL strictly increasing and positive.
    cl : numpy.ndarray, shape (points,)
        Where to evaluate.
    """
    s = cl * cl
    basis, slope = _basis(cl_samples**2, s)
    return basis @ cd_samples, (slope @ cd_samples) * 2.0 * cl


def even_polar_sensitivity(cl_samples: np.ndarray, cd_samples: np.ndarray, cl: np.ndarray) -> tuple:
    """Return the linear maps from sample changes to CD changes at ``cl``.

    ``dCD(cl) = basis @ (dCD_j - node_slope_j * dCL_j)`` with ``node_slope_j = p'(s_j) 2 CL_j``:
    returns ``(basis, node_slope)``, shapes ``(points, n)`` and ``(n,)``.
    """
    nodes = cl_samples**2
    basis, _ = _basis(nodes, cl * cl)
    _, node_basis_slope = _basis(nodes, nodes)
    node_slope = (node_basis_slope @ cd_samples) * 2.0 * cl_samples
    return basis, node_slope


def _lagrange(nodes: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lagrange basis on ``nodes`` alone, and its slope: each of shape ``(len(s), len(nodes))``."""
    n = len(nodes)
    basis = np.empty((len(s), n))
    slope = np.empty((len(s), n))
    for j in range(n):
        others = np.delete(nodes, j)
        denominator = np.prod(nodes[j] - others)
        factors = s[:, None] - others[None, :]
        basis[:, j] = np.prod(factors, axis=1) / denominator
        total = np.zeros(len(s))
        for leave in range(len(others)):
            total += np.prod(np.delete(factors, leave, axis=1), axis=1)
        slope[:, j] = total / denominator
    return basis, slope


def odd_polar(cl_samples: np.ndarray, cm_samples: np.ndarray, cl: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return Cm and dCm/dCL at ``cl`` from the odd moment polar through the samples."""
    ratio = cm_samples / cl_samples
    basis, slope = _lagrange(cl_samples**2, cl * cl)
    arm = basis @ ratio
    return cl * arm, arm + 2.0 * cl * cl * (slope @ ratio)


def odd_polar_sensitivity(
    cl_samples: np.ndarray, cm_samples: np.ndarray, cl: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Return the linear maps from sample changes to Cm changes at ``cl``.

    ``dCm(cl) = basis @ (per_moment * dCm_j - per_lift * dCL_j)``: returns ``(basis,
    per_moment, per_lift)``, shapes ``(points, n)``, ``(n,)`` and ``(n,)``. Moving a node
    :math:`s_j` moves the interpolant by :math:`-p'(s_j)\,\ell_j`, as for the drag.
    """
    nodes = cl_samples**2
    ratio = cm_samples / cl_samples
    basis, _ = _lagrange(nodes, cl * cl)
    _, node_slope = _lagrange(nodes, nodes)
    per_moment = 1.0 / cl_samples
    per_lift = cm_samples / cl_samples**2 + 2.0 * cl_samples * (node_slope @ ratio)
    return cl[:, None] * basis, per_moment, per_lift


def power_coefficients(cl_samples: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Return the coefficients in powers of ``s = CL**2`` of the even polar through the samples.

    The same polynomial as :func:`even_polar`'s Lagrange form, ``sum_d c_d s^d`` for ``d = 1..n``
    (no constant: it passes through the origin), solved for once per geometry so that evaluating
    it at the many points of a mission costs a few products. ``values`` of shape ``(n, ...)``
    (drags, or their derivatives: the map is linear) give coefficients of the same shape.
    """
    nodes = np.asarray(cl_samples, dtype=float) ** 2
    vandermonde = nodes[:, None] ** np.arange(1, len(nodes) + 1)[None, :]
    return np.linalg.solve(vandermonde, np.asarray(values, dtype=float))


def powers(cl: np.ndarray, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Return ``s^d`` and its CL derivative ``2 d CL s^(d-1)`` for ``d = 1..degree``, each ``(points, degree)``."""
    s = cl * cl
    exponents = np.arange(1, degree + 1)
    return s[:, None] ** exponents[None, :], (2.0 * exponents)[None, :] * cl[:, None] * s[:, None] ** (exponents - 1)


@dataclass(frozen=True)
class MachSpline:
    """Natural cubic spline weights over fixed Mach samples, in the Prandtl-Glauert factor.

    Built once per set of samples (the tridiagonal elimination runs here, not per evaluation);
    :meth:`weights` then costs a search and a few products per flight point.
    """

    samples: tuple[float, ...]

    def __post_init__(self) -> None:
        x = 1.0 / np.sqrt(1.0 - np.asarray(self.samples, dtype=float) ** 2)
        n = len(x)
        h = np.diff(x)
        # s''(x_j) = curvature @ y, natural ends (zero curvature); interior rows by elimination.
        curvature = np.zeros((n, n))
        if n > 2:
            diagonal = (h[:-1] + h[1:]) / 3.0
            upper = h[1:-1] / 6.0
            rhs = np.zeros((n - 2, n))
            for row in range(n - 2):
                rhs[row, row] = 1.0 / h[row]
                rhs[row, row + 1] = -1.0 / h[row] - 1.0 / h[row + 1]
                rhs[row, row + 2] = 1.0 / h[row + 1]
            pivot = diagonal.copy()
            for row in range(1, n - 2):  # forward sweep of the symmetric tridiagonal system
                factor = upper[row - 1] / pivot[row - 1]
                pivot[row] -= factor * upper[row - 1]
                rhs[row] -= factor * rhs[row - 1]
            rhs[-1] /= pivot[-1]
            for row in range(n - 4, -1, -1):
                rhs[row] = (rhs[row] - upper[row] * rhs[row + 1]) / pivot[row]
            curvature[1:-1] = rhs
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_h", h)
        object.__setattr__(self, "_curvature", curvature)

    def weights(self, mach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``w`` and ``dw/dMach``, shape ``(points, samples)``, for Mach within the samples."""
        x_all, h, curvature = self._x, self._h, self._curvature
        n = len(x_all)
        x = 1.0 / np.sqrt(1.0 - mach**2)
        dx_dmach = mach * x**3
        interval = np.clip(np.searchsorted(x_all, x, side="right") - 1, 0, n - 2)
        width = h[interval]
        b = (x - x_all[interval]) / width
        a = 1.0 - b
        identity = np.eye(n)
        left, right = identity[interval], identity[interval + 1]
        c_left, c_right = curvature[interval], curvature[interval + 1]
        w = a[:, None] * left + b[:, None] * right
        w += ((a**3 - a) * width**2 / 6.0)[:, None] * c_left + ((b**3 - b) * width**2 / 6.0)[:, None] * c_right
        dw = (right - left) / width[:, None]
        dw += ((1.0 - 3.0 * a**2) * width / 6.0)[:, None] * c_left
        dw += ((3.0 * b**2 - 1.0) * width / 6.0)[:, None] * c_right
        return w, dw * dx_dmach[:, None]
