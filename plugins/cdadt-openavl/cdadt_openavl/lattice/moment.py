# SPDX-License-Identifier: GPL-3.0-or-later
r"""The near-field moment polar of a planar lattice, exact, and the pitching moment at a lift coefficient.

On a flat wing in its own plane the circulation is proportional to :math:`\sin\alpha`, the induced
velocity is normal to the plane, and AVL's near-field forces (Kutta-Joukowski on the bound legs
with the total velocity) are therefore, with :math:`s = \sin\alpha`, :math:`c = \cos\alpha`,

.. math:: C_{L_{ff}} = b\,s, \qquad C_L = b\,s + d\,s^3, \qquad C_m = P\,s\,c + Q\,s^2

exactly: the Trefftz-plane lift is linear in the circulation, the near-field lift carries the
freestream's turn with :math:`\alpha` and the induced drag's tilt (the :math:`s^3` term), and
the moment about a reference point in the wing's plane has no other term (:math:`Q` is the
moment of the in-plane force about a reference above or below it; zero for the loads model's).
Measured on the B738 wing: a fourth angle lies on these forms to 1e-16.

Four numbers per wing and Mach number therefore give the whole near-field moment polar: ``b``
and ``d`` from the lift at one angle, ``P`` and ``Q`` from the moment at two. At a lift
coefficient the angle follows from the near-field lift (the moment and the lift that carries
it belong together: AVL's neutral point is :math:`x_\text{ref} - \bar c\, C_{m_\alpha} /
C_{L_\alpha}` with the same near-field pair), by Newton's method on the cubic. Beyond
:data:`SINE_EDGE` (60°), or sooner where the near-field lift would flatten, where no flight
point lies but a solver's iterate may, the moment is held at its edge value, so that an
evaluation never refuses.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import LatticeError

__all__ = [
    "MOMENT_TERMS",
    "SINE_EDGE",
    "lift_sine",
    "moment_at_lift",
    "moment_slope_at_lift",
    "moment_term_partials",
    "moment_terms",
]

MOMENT_TERMS = ("lift_slope", "lift_cubic", "moment_sine", "moment_square")
"""``b``, ``d``, ``P`` and ``Q`` of the forms above, in that order."""

SINE_EDGE = math.sin(math.radians(60.0))
"""Sine of the largest angle of attack the moment polar is followed to."""

_NEWTON_STEPS = 8  # from CL/b the cubic's root is met to rounding in 5 at the edge
_ROUNDING = 4.0 * np.finfo(float).eps  # a Newton step this small (relative) is the root's rounding


def _moment_samples(alphas_deg: tuple[float, ...]) -> tuple[int, int]:
    """Return the indices of the two samples of largest angle (the largest first): best conditioned."""
    order = sorted(range(len(alphas_deg)), key=lambda i: -abs(alphas_deg[i]))
    return order[0], order[1]


def moment_terms(alphas_deg: tuple[float, ...], cl_near: np.ndarray, cl_far: np.ndarray, cm: np.ndarray) -> np.ndarray:
    """Return ``(b, d, P, Q)`` from the samples (near-field and Trefftz lift, moment) at ``alphas_deg``."""
    j, i = _moment_samples(alphas_deg)
    s = np.sin(np.radians(alphas_deg))
    c = np.cos(np.radians(alphas_deg))
    b = cl_far[j] / s[j]
    d = (cl_near[j] - b * s[j]) / s[j] ** 3
    determinant = s[i] * c[i] * s[j] ** 2 - s[i] ** 2 * s[j] * c[j]
    p = (cm[i] * s[j] ** 2 - cm[j] * s[i] ** 2) / determinant
    q = (s[i] * c[i] * cm[j] - s[j] * c[j] * cm[i]) / determinant
    return np.array([b, d, p, q])


def moment_term_partials(
    alphas_deg: tuple[float, ...], g_cl_near: np.ndarray, g_cl_far: np.ndarray, g_cm: np.ndarray
) -> np.ndarray:
    """Chain the samples' gradients (``[sample, input]`` each) through :func:`moment_terms`: ``(4, inputs)``.

    Only the rows of the samples :func:`moment_terms` reads are used: the lift adjoints at the
    largest angle, the moment's at the two largest.
    """
    j, i = _moment_samples(alphas_deg)
    s = np.sin(np.radians(alphas_deg))
    c = np.cos(np.radians(alphas_deg))
    d_b = g_cl_far[j] / s[j]
    d_d = (g_cl_near[j] - s[j] * d_b) / s[j] ** 3
    determinant = s[i] * c[i] * s[j] ** 2 - s[i] ** 2 * s[j] * c[j]
    d_p = (g_cm[i] * s[j] ** 2 - g_cm[j] * s[i] ** 2) / determinant
    d_q = (s[i] * c[i] * g_cm[j] - s[j] * c[j] * g_cm[i]) / determinant
    return np.vstack([d_b, d_d, d_p, d_q])


def _edge(b: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the sine the moment polar is followed to, and its derivatives in ``b`` and ``d``.

    :data:`SINE_EDGE`, or sooner where the near-field lift's slope ``b + 3 d s^2`` would fall
    below half its value at zero lift: there the cubic still rises steeply enough for Newton's
    method from ``CL / b``.
    """
    # divisions only where they are taken (no floating-point warnings to silence: a cheap call)
    turn = np.sqrt(np.divide(b, -6.0 * d, out=np.full_like(b, np.inf), where=(d < 0.0) & (b > 0.0)))
    sooner = turn < SINE_EDGE
    edge = np.where(sooner, turn, SINE_EDGE)
    per_b = np.divide(edge, 2.0 * b, out=np.zeros_like(edge), where=sooner)
    per_d = np.divide(-edge, 2.0 * d, out=np.zeros_like(edge), where=sooner)
    return edge, per_b, per_d


def lift_sine(
    cl: np.ndarray, b: np.ndarray, d: np.ndarray, edge: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``sin(alpha)`` at which the near-field lift is ``cl``, and where ``|cl|`` lies beyond the edge.

    The root of ``b s + d s^3 = cl`` within the edge (:func:`_edge`), by Newton steps from
    ``cl / b`` until a step moves it by rounding only (Newton's convergence is quadratic: the
    root is then met to rounding), at most eight; beyond the edge's lift, the edge.

    Raises
    ------
    LatticeError
        If the lift does not rise with the angle (``b`` not positive), or the root is not met to
        rounding (which a cubic rising as steeply as the edge ensures never happens).
    """
    cl, b, d = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (cl, b, d)))
    if not np.all(b > 0.0):
        raise LatticeError(f"the lift does not rise with the angle of attack (dCLff/dsin(alpha) = {b.min()!r})")
    if edge is None:
        edge, _, _ = _edge(b, d)
    beyond = np.abs(cl) >= b * edge + d * edge**3
    # minimum and maximum rather than clip, and products rather than powers: this runs at every
    # evaluation of the moment, where numpy's per-call overhead is most of the cost
    low = -edge
    s = np.minimum(np.maximum(cl / b, low), edge)
    moving = np.ones(s.shape, dtype=bool)  # each point stops at its own step, whatever the others do
    for _ in range(_NEWTON_STEPS):
        square = s * s
        stepped = np.minimum(np.maximum(s - (b * s + d * square * s - cl) / (b + 3.0 * d * square), low), edge)
        step = np.abs(stepped - s)
        s = np.where(moving, stepped, s)
        moving &= step > _ROUNDING * np.abs(stepped)
        if not moving.any():
            break
    s = np.where(beyond, np.copysign(edge, cl), s)
    residual = np.where(beyond, 0.0, b * s + d * s**3 - cl)
    if np.any(np.abs(residual) > 1e-13 * np.maximum(1.0, np.abs(cl))):
        worst = int(np.argmax(np.abs(residual)))
        raise LatticeError(f"the angle of attack for CL = {cl[worst]!r} was not found (residual {residual[worst]:.3g})")
    return s, beyond


def moment_at_lift(
    cl: np.ndarray, terms: dict[str, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Return Cm at lift coefficients ``cl``, dCm/dCL and dCm/d(term) for each of :data:`MOMENT_TERMS`.

    ``terms`` maps each of :data:`MOMENT_TERMS` to its value at every point (or one value).
    """
    b, d, p, q = np.broadcast_arrays(*(np.asarray(terms[name], dtype=float) for name in MOMENT_TERMS))
    edge, edge_per_b, edge_per_d = _edge(b, d)
    s, beyond = lift_sine(cl, b, d, edge)
    c = np.sqrt(1.0 - s * s)
    cm = p * s * c + q * s * s
    along = p * (1.0 - 2.0 * s * s) / c + 2.0 * q * s  # dCm/ds
    # ds/d(CL, b, d): the root of the cubic inside the edge, the edge itself beyond it
    slope = b + 3.0 * d * s * s
    sign = np.sign(s)
    per_cl = np.where(beyond, 0.0, 1.0 / slope)
    per_b = np.where(beyond, sign * edge_per_b, -s / slope)
    per_d = np.where(beyond, sign * edge_per_d, -(s**3) / slope)
    per_term = {
        "lift_slope": along * per_b,
        "lift_cubic": along * per_d,
        "moment_sine": s * c,
        "moment_square": s * s,
    }
    return cm, along * per_cl, per_term


def moment_slope_at_lift(
    cl: np.ndarray, terms: dict[str, np.ndarray]
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    r"""Return the moment slope dCm/dCL at ``cl``, its derivative in CL and in each of :data:`MOMENT_TERMS`.

    The slope is :math:`g = A/B` with :math:`A = dC_m/ds = P (1 - 2s^2)/c + 2 Q s` and
    :math:`B = dC_L/ds = b + 3 d s^2` at the root :math:`s` of the near-field lift; its
    derivatives follow at fixed :math:`s` and through :math:`s` (:math:`ds/dC_L = 1/B`,
    :math:`ds/db = -s/B`, :math:`ds/dd = -s^3/B`). Beyond the edge the moment is held, so the
    slope and its derivatives are zero there, as :func:`moment_at_lift`'s.
    """
    b, d, p, q = np.broadcast_arrays(*(np.asarray(terms[name], dtype=float) for name in MOMENT_TERMS))
    s, beyond = lift_sine(cl, b, d)
    c = np.sqrt(1.0 - s * s)
    shape = (1.0 - 2.0 * s * s) / c  # d(s c)/ds
    along = p * shape + 2.0 * q * s
    slope = b + 3.0 * d * s * s
    slope_of_moment = along / slope
    bend = p * (-4.0 * s / c + (1.0 - 2.0 * s * s) * s / c**3) + 2.0 * q  # dA/ds
    per_sine = (bend * slope - along * 6.0 * d * s) / slope**2
    inside = ~beyond
    per_cl = np.where(inside, per_sine / slope, 0.0)
    per_term = {
        "lift_slope": np.where(inside, -along / slope**2 - per_sine * s / slope, 0.0),
        "lift_cubic": np.where(inside, -3.0 * along * s * s / slope**2 - per_sine * s**3 / slope, 0.0),
        "moment_sine": np.where(inside, shape / slope, 0.0),
        "moment_square": np.where(inside, 2.0 * s / slope, 0.0),
    }
    return np.where(inside, slope_of_moment, 0.0), per_cl, per_term
