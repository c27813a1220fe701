"""The check of what ``coefficients`` reports besides CD: the lift asked for, six finite numbers, repeatably.

The mission flies the lift coefficient it asks for: OpenConcept solves the trajectory for CL and
hands it to the model, so a model that reports another CL (capped at a CLmax, recomputed from
an angle) reports a state the aircraft is not in. The other five are carried for trim and
handling studies; they must be numbers, and as repeatable as the drag.
"""

from __future__ import annotations

import numpy as np

from cdadt.conformance.behaviour_checks import POINTWISE_RTOL
from cdadt.conformance.evaluation import build_wing, coefficients_problem, fail, observe
from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import PanelWing, envelope_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AeroCoefficients, AerodynamicLoads

__all__ = ["LIFT_ATOL", "check_reported_coefficients"]

LIFT_ATOL = 1e-12
"""Absolute slack on the reported CL (relative: ``POINTWISE_RTOL``), for a condition asking CL = 0."""


def _where(wing: PanelWing, index: int) -> str:
    condition = wing.condition
    return (
        f"wing {wing.label}, point {index} (CL {condition.CL[index]:g}, Mach {condition.mach[index]:g}, "
        f"altitude {condition.altitude[index]:g} m)"
    )


def _not_finite(model: type[AerodynamicLoads], wing: PanelWing, store: object, exc: Exception) -> str | None:
    """Return where a coefficient is not finite, when ``exc`` is AeroCoefficients refusing one."""
    if "finite" not in str(exc):
        return None
    built = build_wing(model, wing, store)
    for index in range(len(wing.condition)):
        try:
            built.coefficients(wing.condition[index], wing.planform)
        except Exception as point_exc:  # the point that does it, named
            return f"at {_where(wing, index)}: {type(point_exc).__name__}: {point_exc}"
    return f"on wing {wing.label}: {type(exc).__name__}: {exc}"


def check_reported_coefficients(model: type[AerodynamicLoads]) -> None:
    """Check coefficients().CL is the CL asked for, and all six are finite and repeatable, at every panel point.

    Over the fixed and random panel wings (or a case's flown wings): CL equal to the
    condition's to a relative 1e-10; CL, CD, CY, Cl, Cm and Cn finite (AeroCoefficients refuses a
    NaN, so a model producing one raises; the point is then named); and a second build and
    evaluation, on a warm store, returning the same bits for all six.
    """
    store = run_workspace(model)
    judged = 0
    for wing in envelope_wings(model):
        condition = wing.condition
        try:
            first, _ = observe(model, wing, store)
        except Exception as exc:  # a NaN among the six is refused by AeroCoefficients
            where = _not_finite(model, wing, store, exc)
            if where is None:
                raise
            raise AssertionError(
                f"coefficients() gave a coefficient that is not finite {where}. All six must be numbers at every "
                "point of the envelope: return zero for a moment the model does not compute, or state its ENVELOPE"
            ) from None
        problem = coefficients_problem(first, condition)
        if problem:
            raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
        assert isinstance(first, AeroCoefficients)
        judged += 1
        asked, reported = condition.CL, np.asarray(first.CL, dtype=float)
        wrong = ~np.isclose(reported, asked, rtol=POINTWISE_RTOL, atol=LIFT_ATOL)
        if wrong.any():
            index = int(np.flatnonzero(wrong)[0])
            raise AssertionError(
                f"coefficients().CL is {reported[index]:.10g} where the condition asks for {asked[index]:.10g} "
                f"({_where(wing, index)}; {int(wrong.sum())} of {len(asked)} points differ). The mission flies the "
                "CL it asks for: report condition.CL as given, not a lift capped at a CLmax or recomputed"
            )
        again = build_wing(model, wing, store).coefficients(condition, wing.planform)
        if coefficients_problem(again, condition):
            raise CheckSkipped("coefficients() changed its length between calls (judged by check coefficients_shape)")
        changed = [
            name
            for name, values in first.as_dict().items()
            if np.asarray(values).tobytes() != np.asarray(again.as_dict()[name]).tobytes()
        ]
        if changed:
            fail(
                model,
                f"a second build and evaluation on wing {wing.label} changed the bits of {', '.join(changed)}: every "
                "coefficient must be as repeatable as CD (no randomness, no state carried between calls)",
            )
    if judged == 0:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
