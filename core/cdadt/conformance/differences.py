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

import numpy as np

from cdadt.conformance.evaluation import build, coefficients_of
from cdadt.conformance.panel import (
    CD_FLOOR,
    LOWER_BOUNDS,
    NAME_SCALES,
    PANEL_SPAN_EFFICIENCY,
    PANEL_ZERO_LIFT_DRAG,
)
from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform
from cdadt.schema import PLANFORM_FIELDS

__all__ = [
    "EFFECT_STEP",
    "GRADIENT_RTOL",
    "RELATIVE_STEPS",
    "finite_difference",
    "input_value",
    "negligible",
    "reference_magnitude",
    "relative_error",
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


def input_value(name: str, planform: TrapezoidalPlanform, condition: FlightCondition) -> np.ndarray:
    """Return the panel's value of ``name``: one per point for CL, Mach and altitude, else a scalar."""
    if name in ("CL", "mach", "altitude"):
        return np.array(getattr(condition, name), dtype=float)
    if name == "e":
        return np.array(PANEL_SPAN_EFFICIENCY)
    if name == "CD0":
        return np.array(PANEL_ZERO_LIFT_DRAG)
    return np.array(getattr(planform, PLANFORM_FIELDS[name]), dtype=float)


def reference_magnitude(name: str, value: np.ndarray, points: int) -> np.ndarray:
    """Return ``max(|x|, scale)`` for ``name`` at each of ``points`` points."""
    return np.broadcast_to(np.maximum(np.abs(value), NAME_SCALES[name]), (points,))


def drag_coefficient_with(
    model: type[AerodynamicLoads],
    planform: TrapezoidalPlanform,
    condition: FlightCondition,
    name: str,
    value: np.ndarray,
    workspace: object,
) -> np.ndarray:
    """Return CD at every point with input ``name`` set to ``value``; the model is rebuilt."""
    span_efficiency, zero_lift_drag = PANEL_SPAN_EFFICIENCY, PANEL_ZERO_LIFT_DRAG
    if name in ("CL", "mach", "altitude"):
        condition = condition.replace(**{name: value})
    elif name == "e":
        span_efficiency = float(value)
    elif name == "CD0":
        zero_lift_drag = float(value)
    else:
        numbers = {field: getattr(planform, field) for field in PLANFORM_FIELDS.values()}
        numbers[PLANFORM_FIELDS[name]] = float(value)
        planform = TrapezoidalPlanform(**numbers)
    built = build(model, planform, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace)
    return np.array(coefficients_of(built, condition, planform).CD, dtype=float)


def finite_difference(
    model: type[AerodynamicLoads],
    planform: TrapezoidalPlanform,
    condition: FlightCondition,
    name: str,
    relative_step: float,
    base_cd: np.ndarray,
    workspace: object = None,
) -> np.ndarray:
    """Return dCD/d``name`` at every point by a second-order finite difference.

    Central where the step stays inside the input's domain; the one-sided second-order formula
    ``(-3 f0 + 4 f1 - f2) / 2h`` where it would not (Mach 0 cannot step to a negative Mach).
    Perturbing all points of a vectorised condition at once is valid because the points are
    independent, which check ``points_independent`` verifies.
    """
    x = input_value(name, planform, condition)
    step = relative_step * np.maximum(np.abs(x), NAME_SCALES[name])
    bound = LOWER_BOUNDS.get(name)
    central = np.ones(x.shape, dtype=bool) if bound is None else (x - step > bound)
    low = np.where(central, x - step, x + step)
    high = np.where(central, x + step, x + 2.0 * step)
    f_low = drag_coefficient_with(model, planform, condition, name, low, workspace)
    f_high = drag_coefficient_with(model, planform, condition, name, high, workspace)
    # Divide by the steps actually represented in floating point, not the ones intended.
    centred = (f_high - f_low) / (high - low)
    one_sided = (-3.0 * base_cd + 4.0 * f_low - f_high) / (high - x)
    return np.where(central, centred, one_sided)


def relative_error(analytic: np.ndarray, estimate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Return the error of ``analytic`` against ``estimate`` as the module defines it, per point."""
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(estimate)), CD_FLOOR / reference)
    return np.abs(analytic - estimate) / scale


def negligible(derivative: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Return, per point, whether ``derivative`` is indistinguishable from an exact zero.

    The same criterion as :func:`relative_error` against zero: a change of ``x`` by its own
    magnitude moves CD by at most ``GRADIENT_RTOL`` drag counts.
    """
    return np.abs(derivative) * reference <= GRADIENT_RTOL * CD_FLOOR
