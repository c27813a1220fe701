"""Calling a model the way every check does, and refusing to judge what another check owns.

Each check judges one contract. When a model breaks a contract a different check owns (it
returns the wrong number of points, say), the helpers here raise :class:`CheckSkipped` naming
that check, so one mistake is reported once and by the check it belongs to.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import PANEL_SPAN_EFFICIENCY, PANEL_ZERO_LIFT_DRAG
from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, Planform

__all__ = [
    "build",
    "coefficients_of",
    "coefficients_problem",
    "gradients_of",
    "gradients_problem",
    "required_gradient_names",
]


def build(
    model: type[AerodynamicLoads],
    planform: Planform,
    *,
    span_efficiency: float = PANEL_SPAN_EFFICIENCY,
    zero_lift_drag: object = PANEL_ZERO_LIFT_DRAG,
    workspace: object = None,
) -> AerodynamicLoads:
    """Build ``model`` on ``planform`` with the panel's span efficiency and zero-lift drag."""
    return model.build(
        planform=planform, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace
    )


def coefficients_problem(result: object, condition: FlightCondition) -> str | None:
    """Say what is wrong with what ``coefficients()`` returned for ``condition``, if anything."""
    if not isinstance(result, AeroCoefficients):
        return f"coefficients() returned {type(result).__name__}, not AeroCoefficients"
    if len(result) != len(condition):
        return f"coefficients() returned {len(result)} points for a condition of {len(condition)}"
    return None


def coefficients_of(built: AerodynamicLoads, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
    """Return ``built.coefficients(condition, planform)``; skip when its type or length is wrong."""
    result = built.coefficients(condition, planform)
    problem = coefficients_problem(result, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
    return result


def required_gradient_names(model: type[AerodynamicLoads]) -> tuple[str, ...]:
    """Return the keys ``drag_gradients`` must return: the seven, plus each optional name declared."""
    declared = tuple(getattr(model, "DRAG_DEPENDS_ON", ()))
    optional = tuple(n for n in AerodynamicLoads.OPTIONAL_GRADIENT_NAMES if n in declared)
    return AerodynamicLoads.GRADIENT_NAMES + optional


def gradients_problem(result: object, model: type[AerodynamicLoads], condition: FlightCondition) -> str | None:
    """Say what is wrong with what ``drag_gradients()`` returned, if anything."""
    if not isinstance(result, Mapping):
        return f"drag_gradients() returned {type(result).__name__}, not a dict"
    allowed = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES
    missing = [name for name in required_gradient_names(model) if name not in result]
    if missing:
        return f"drag_gradients() has no {', '.join(map(repr, missing))}"
    unknown = sorted(str(name) for name in result if name not in allowed)
    if unknown:
        return f"drag_gradients() returns unknown names {unknown}; allowed are {allowed}"
    for name, value in result.items():
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return f"drag_gradients()[{name!r}] is not numeric: {value!r}"
        if array.shape != condition.CL.shape:
            return f"drag_gradients()[{name!r}] has shape {array.shape}; CL has {condition.CL.shape}"
        if not np.all(np.isfinite(array)):
            return f"drag_gradients()[{name!r}] is not finite: {array!r}"
    return None


def gradients_of(
    built: AerodynamicLoads, model: type[AerodynamicLoads], condition: FlightCondition, planform: Planform
) -> dict[str, np.ndarray]:
    """Return ``built.drag_gradients(...)`` as float arrays; skip when keys, shapes or values are wrong."""
    result = built.drag_gradients(condition, planform)
    problem = gradients_problem(result, model, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check gradient_keys)")
    return {name: np.asarray(value, dtype=float) for name, value in result.items()}
