"""The physics sanity check: no drag below the zero-lift drag, no negative induced drag.

Not a contract (a model may know better), so a warning, which ``--strict`` makes a failure. It
catches what no derivative check can: a correlation used where it gives a negative span
efficiency is smooth, exactly differentiated and wrong.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np

from cdadt.conformance.bad_input_checks import bad_inputs
from cdadt.conformance.evaluation import build, coefficients_of
from cdadt.conformance.mutation_checks import write_attempt
from cdadt.conformance.outcomes import CheckSkipped, ConformanceWarning
from cdadt.conformance.panel import (
    CD_FLOOR,
    PANEL_ZERO_LIFT_DRAG,
    PanelWing,
    checked_envelope,
    envelope_wings,
    panel_wings,
)
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, TrapezoidalPlanform
from cdadt.models.envelope import inside_envelope

__all__ = ["PHYSICS_SLACK", "check_physical_drag"]

PHYSICS_SLACK = 1e-3 * CD_FLOOR
"""How far below CD0 (or zero) a drag may round before it counts: a thousandth of a drag count."""


def _extreme_wings(model: type[AerodynamicLoads]) -> Iterator[PanelWing]:
    """Yield the bad-input check's extreme but valid wings and Mach numbers that lie in the envelope.

    A model may refuse them; one that answers is held to the same physics.
    """
    first = next(panel_wings())  # the B738 wing, as check bad_input uses it
    numbers = {"area": first.planform.area, "aspect_ratio": first.planform.aspect_ratio}
    numbers.update(sweep=first.planform.sweep, taper=first.planform.taper)
    envelope = checked_envelope(model)
    for case in bad_inputs():
        if case.depends_on is not None or case.build_changes:
            continue
        planform = TrapezoidalPlanform(**{**numbers, **case.planform})
        condition = first.condition.replace(**case.condition) if case.condition else first.condition
        shape = {"area": planform.area, "AR": planform.aspect_ratio, "sweep": planform.sweep, "taper": planform.taper}
        points = {"CL": condition.CL, "mach": condition.mach, "altitude": condition.altitude}
        if inside_envelope(envelope, shape).all() and inside_envelope(envelope, points).all():
            yield PanelWing(case.description, planform, condition)


def check_physical_drag(model: type[AerodynamicLoads]) -> None:
    """CD is not below CD0, nor the drag with CD0 = 0 negative, at any panel point (a warning).

    Over the fixed and random panel wings, and the bad-input check's extreme wings (aspect ratio
    200, ...) where the model answers rather than refuses.
    """
    store = run_workspace(model)
    cases = [(PANEL_ZERO_LIFT_DRAG, "below CD0"), (0.0, "negative with CD0 = 0 (a negative induced drag)")]
    if "CD0" not in tuple(getattr(model, "DRAG_DEPENDS_ON", ())):
        # A model that ignores the CD0 offered has its own zero-lift drag: only a negative drag is wrong.
        cases = [(0.0, "negative")]
    found: list[str] = []
    judged = 0
    for wing in [*envelope_wings(model), *_extreme_wings(model)]:
        condition = wing.condition
        for cd0, what in cases:
            try:
                built = build(model, wing.planform, zero_lift_drag=cd0, workspace=store)
                cd = np.asarray(coefficients_of(built, condition, wing.planform).CD, dtype=float)
            except CheckSkipped:
                raise
            except Exception as exc:  # a refusal, or a failure check bad_input or another judges
                if write_attempt(exc):
                    raise  # the runner reports it as check input_mutation's
                continue
            judged += 1
            low = np.flatnonzero(cd < cd0 - PHYSICS_SLACK)
            if low.size == 0:
                continue
            index = int(low[np.argmin(cd[low] - cd0)])
            cl, lift_part = condition.CL[index], cd[index] - cd0
            implied = ""
            if cl != 0.0:
                span_efficiency = cl**2 / (np.pi * wing.planform.aspect_ratio * lift_part)
                implied = f", an implied span efficiency of {span_efficiency:.3g}"
            found.append(
                f"CD {cd[index]:.6g} is {what} on wing {wing.label}, point {index} (CL {cl:g}, "
                f"Mach {condition.mach[index]:g}){implied}"
            )
            break
        if len(found) >= 3:
            break
    if judged == 0:
        raise CheckSkipped("the model answered at no panel point (judged by checks build and bad_input)")
    if found:
        warnings.warn(
            ConformanceWarning(
                "unphysical drag: " + "; ".join(found) + ". If this is outside where the model is valid, "
                "state its ENVELOPE (or refuse the input with LoadsError)"
            ),
            stacklevel=2,
        )
