r"""Finite differences of a model's drag coefficient, and how far a derivative may be from one.

The error of an analytic derivative :math:`g` against a finite difference :math:`d` of input
:math:`x` is

.. math:: \varepsilon = \frac{|g - d|}{\max\left(|g|,\ |d|,\ C_{D,\text{floor}} / x_\text{ref}\right)},
   \qquad x_\text{ref} = \max(|x|, s_x),

with :data:`~cdadt.conformance.panel.CD_FLOOR` one drag count and :math:`s_x` the input's
scale (:data:`~cdadt.conformance.panel.NAME_SCALES`). A derivative is judged relative to its own
size unless it is so small that changing :math:`x` by its own magnitude moves CD by less than a
drag count; then it is judged against that drag count. So an exact zero compared with a
finite difference of 1e-15 is a pass, not a division by zero, while a derivative that is wrong
by a fraction of itself fails however small it is in absolute terms.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from cdadt.conformance.evaluation import build_wing, coefficients_on
from cdadt.conformance.panel import CD_FLOOR, LOWER_BOUNDS, NAME_SCALES, PanelWing, evaluable_envelope
from cdadt.models import AerodynamicLoads, TrapezoidalPlanform
from cdadt.schema import PLANFORM_FIELDS

__all__ = [
    "EFFECT_STEP",
    "GRADIENT_RTOL",
    "RELATIVE_STEPS",
    "Quantity",
    "domain",
    "error_beyond_spread",
    "finite_difference",
    "input_value",
    "negligible",
    "reference_magnitude",
    "relative_error",
    "with_input",
]

GRADIENT_RTOL = 1e-5
"""Largest error (as defined above) an analytic derivative may have at its best step."""

RELATIVE_STEPS = (1e-2, 1e-4, 1e-6)
"""The step study: each step is this times the input's reference magnitude; the best one counts.

Large enough at the top to rise above a model's solver noise, small enough at the bottom that
the truncation error of a central difference (step squared) is far below the tolerance.
"""

EFFECT_STEP = 1e-3
"""Step used to ask whether an input moves CD at all (the sparsity check)."""

_ENVELOPED = ("CL", "mach", "altitude", "area", "AR", "sweep", "taper")


def input_value(name: str, wing: PanelWing) -> np.ndarray:
    """Return the wing's value of ``name``: one per point for CL, Mach, altitude and a per-point CD0, else a scalar."""
    condition = wing.condition
    if name in ("CL", "mach", "altitude"):
        return np.array(getattr(condition, name), dtype=float)
    if name == "e":
        return np.array(wing.span_efficiency, dtype=float)
    if name == "CD0":
        return np.array(wing.zero_lift_drag, dtype=float)
    return np.array(getattr(wing.planform, PLANFORM_FIELDS[name]), dtype=float)


def reference_magnitude(name: str, value: np.ndarray, points: int) -> np.ndarray:
    """Return ``max(|x|, scale)`` for ``name`` at each of ``points`` points."""
    return np.broadcast_to(np.maximum(np.abs(value), NAME_SCALES[name]), (points,))


def with_input(wing: PanelWing, name: str, value: np.ndarray | float) -> PanelWing:
    """Return ``wing`` with input ``name`` set to ``value`` (per point for the condition's and CD0)."""
    if name in ("CL", "mach", "altitude"):
        return replace(wing, condition=wing.condition.replace(**{name: value}))
    if name == "e":
        return replace(wing, span_efficiency=float(value))
    if name == "CD0":
        array = np.asarray(value, dtype=float)
        return replace(wing, zero_lift_drag=float(array) if array.ndim == 0 else array)
    numbers = {field: getattr(wing.planform, field) for field in PLANFORM_FIELDS.values()}
    numbers[PLANFORM_FIELDS[name]] = float(value)
    return replace(wing, planform=TrapezoidalPlanform(**numbers))


def drag_coefficient_with(
    model: type[AerodynamicLoads],
    wing: PanelWing,
    name: str,
    value: np.ndarray,
    workspace: object,
    coefficient: str = "CD",
) -> np.ndarray:
    """Return ``coefficient`` (CD by default) at every point of ``wing`` with input ``name`` set to ``value``.

    The model is rebuilt on the changed wing; its coefficients are remembered for the run
    (:func:`~cdadt.conformance.evaluation.coefficients_on`), so the drag's and the moment's
    differences share each perturbed wing's evaluation.
    """
    changed = with_input(wing, name, value)
    return np.array(getattr(coefficients_on(model, changed, workspace), coefficient), dtype=float)


Quantity = Callable[[AerodynamicLoads, PanelWing], np.ndarray]
"""What a difference may be taken of besides a coefficient: a value of the built model on a wing."""


def _quantity_with(
    model: type[AerodynamicLoads], wing: PanelWing, name: str, value: np.ndarray, workspace: object, quantity: Quantity
) -> np.ndarray:
    changed = with_input(wing, name, value)
    return np.array(quantity(build_wing(model, changed, workspace), changed), dtype=float)


def finite_difference(
    model: type[AerodynamicLoads],
    wing: PanelWing,
    name: str,
    relative_step: float,
    base_cd: np.ndarray,
    workspace: object = None,
    coefficient: str = "CD",
    quantity: Quantity | None = None,
) -> np.ndarray:
    """Return dCD/d``name`` (or d``coefficient``, or of ``quantity``) at every point of ``wing``, second-order.

    ``base_cd`` is the differenced value at the wing itself.

    Central where the step stays inside the input's domain (:func:`domain`); the one-sided
    second-order formula ``(-3 f0 + 4 f1 - f2) / 2h``, stepping inward, where it would not (Mach
    0 cannot step to a negative Mach, nor Mach 0.9 beyond a lattice's last Mach sample).
    Perturbing all points of a vectorised condition at once is valid because the points are
    independent, which check ``points_independent`` verifies.
    """
    x = input_value(name, wing)
    step = relative_step * np.maximum(np.abs(x), NAME_SCALES[name])
    low_bound, high_bound = domain(model, name)
    forward = x - step <= low_bound
    backward = ~forward & (x + step >= high_bound)
    central = ~forward & ~backward
    # Central: x -/+ h. Forward (at a lower bound): x + h, x + 2h. Backward (at an upper one): x - h, x - 2h.
    near = np.where(central, x - step, np.where(forward, x + step, x - step))
    far = np.where(central, x + step, np.where(forward, x + 2.0 * step, x - 2.0 * step))
    if quantity is None:
        f_near = drag_coefficient_with(model, wing, name, near, workspace, coefficient)
        f_far = drag_coefficient_with(model, wing, name, far, workspace, coefficient)
    else:
        f_near = _quantity_with(model, wing, name, near, workspace, quantity)
        f_far = _quantity_with(model, wing, name, far, workspace, quantity)
    # Divide by the steps actually represented in floating point, not the ones intended.
    centred = (f_far - f_near) / (far - near)
    one_sided = (-3.0 * base_cd + 4.0 * f_near - f_far) / (far - x)
    return np.where(central, centred, one_sided)


def domain(model: type[AerodynamicLoads], name: str) -> tuple[float, float]:
    """Return where a difference of ``name`` may step: its physical lower bound and the model's ENVELOPE.

    A model may refuse outside its envelope (a lattice solved at Mach samples up to 0.9 refuses
    Mach 0.909), so a difference at the envelope's edge steps inward, one-sided; a buildup's
    is where all its parts may be evaluated (:func:`~cdadt.conformance.panel.evaluable_envelope`).
    """
    low, high = LOWER_BOUNDS.get(name, -np.inf), np.inf
    if name in _ENVELOPED:
        bounds = evaluable_envelope(model).get(name)
        if bounds is not None:
            low, high = max(low, bounds[0]), bounds[1]
    return low, high


def relative_error(
    analytic: np.ndarray, estimate: np.ndarray, reference: np.ndarray, floor: float = CD_FLOOR
) -> np.ndarray:
    """Return the error of ``analytic`` against ``estimate`` as the module defines it, per point.

    ``floor`` is the smallest meaningful change of the differenced quantity (a drag count for CD).
    """
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(estimate)), floor / reference)
    return np.abs(analytic - estimate) / scale


def error_beyond_spread(
    analytic: np.ndarray,
    estimates: np.ndarray,
    best_step: np.ndarray,
    reference: np.ndarray,
    floor: float = CD_FLOOR,
) -> np.ndarray:
    """Return, per point, the error at the best step less the differences' own spread there.

    ``estimates`` is ``[step, point]`` from a step study ordered by size; the spread at a point is
    how far the best step's estimate moves to the nearer of its neighbouring steps' estimates.
    A quantity assembled from several solves (an extrapolation over meshes, say) carries their
    rounding, amplified by the combination's weights, into the differences of a small
    derivative, so that no step resolves it better than that spread; a wrong derivative leaves
    converged differences that disagree with it whatever the step. Relative as
    :func:`relative_error`.
    """
    columns = np.arange(estimates.shape[1])
    best = estimates[best_step, columns]
    spread = np.full(best.shape, np.inf)
    for neighbour in (best_step - 1, best_step + 1):
        inside = (neighbour >= 0) & (neighbour < estimates.shape[0])
        moved = np.abs(estimates[np.clip(neighbour, 0, estimates.shape[0] - 1), columns] - best)
        spread = np.where(inside, np.minimum(spread, moved), spread)
    spread = np.where(np.isfinite(spread), spread, 0.0)
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(best)), floor / reference)
    return np.maximum(np.abs(analytic - best) - spread, 0.0) / scale


def negligible(derivative: np.ndarray, reference: np.ndarray, value: np.ndarray, floor: float = CD_FLOOR) -> np.ndarray:
    """Return, per point, whether ``derivative`` is indistinguishable from an exact zero.

    Changing ``x`` by its own magnitude moves the quantity (CD, of ``value`` at each point) by at
    most ``GRADIENT_RTOL`` of itself, or of ``floor`` where it is smaller. Relative to the
    quantity, because its rounding is: a drag of 0.6 at CL 2.2, assembled from several solves,
    carries rounding near 1e-12 of itself, far above a fixed fraction of a drag count and far
    below any physical dependence an undeclared input could hide.
    """
    return np.abs(derivative) * reference <= GRADIENT_RTOL * np.maximum(floor, np.abs(value))
