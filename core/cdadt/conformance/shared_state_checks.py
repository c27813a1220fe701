"""The shared-state check: the phases of a mission share one workspace, and must not share anything else.

A mission builds one model per phase, all on the study's one workspace, and evaluates them
interleaved: every phase's ``coefficients`` as the solver computes its residuals, then every
phase's ``drag_gradients`` as it linearizes, each with the model built for that phase. A model
that keeps the last build's zero-lift drag in the workspace, or caches the drag of a wing
whatever the condition, gives each phase another phase's answer; every check that evaluates one
model at a time passes it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from cdadt.conformance.behaviour_checks import _differences
from cdadt.conformance.evaluation import build_wing, coefficients_problem, fail, gradients_problem
from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import PanelWing, panel_wings
from cdadt.models import AerodynamicLoads

__all__ = ["PHASE_BUILDS", "check_shared_state", "phases"]

PHASE_BUILDS = ((0.95, 0.03), (1.05, 0.018))
"""(span efficiency factor, zero-lift drag) of the phases made from one panel wing's points.

Different build arguments per phase, as the mission's (the takeoff's CD0 has flaps and gear in
it), so that a phase that reads another's shows.
"""


@dataclass(frozen=True)
class _Call:
    phase: int
    kind: str  # "build", "coefficients" or "drag_gradients"
    round: int


def phases(model: type[AerodynamicLoads]) -> list[PanelWing]:
    """Return the phases: the first panel wing's points split in two, on one wing as in a mission.

    A case's flown wings are its phases (the first two: its takeoff rolls).
    """
    wings = list(panel_wings(model))
    if not wings:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
    first = wings[0]
    if np.ndim(first.zero_lift_drag) != 0:  # a case's flown phases, with the mission's own arguments
        return wings[:2]
    made = []
    for number, chunk in enumerate(np.array_split(np.arange(len(first.condition)), len(PHASE_BUILDS))):
        if chunk.size:
            factor, cd0 = PHASE_BUILDS[number]
            phase = first.with_points(chunk, label=f"{first.label}, points {chunk[0]}-{chunk[-1]}")
            made.append(replace(phase, span_efficiency=first.span_efficiency * factor, zero_lift_drag=cd0))
    return made


def _schedule(count: int) -> Iterator[_Call]:
    """Yield the mission's order of calls for two rounds (a Newton iteration and the next).

    Each round builds and evaluates every phase, then asks every phase's gradients of the model
    built for it; the second round, at moved conditions, takes the phases in reverse order.
    """
    for number, order in enumerate((list(range(count)), list(reversed(range(count))))):
        for phase in order:
            yield _Call(phase, "build", number)
            yield _Call(phase, "coefficients", number)
        for phase in reversed(order):
            yield _Call(phase, "drag_gradients", number)


def _moved(wing: PanelWing) -> PanelWing:
    """Return the phase at the next iterate: every CL moved by 0.01 (a Newton step)."""
    return replace(wing, condition=wing.condition.replace(CL=wing.condition.CL + 0.01))


def _run(model: type[AerodynamicLoads], calls: list[_Call], wings: list[PanelWing], stores: dict[int, object]):
    """Make ``calls`` in order, phase ``p`` on ``stores[p]``; return every result by (phase, kind, round)."""
    built: dict[int, object] = {}
    results: dict[tuple[int, str, int], dict[str, np.ndarray]] = {}
    for call in calls:
        wing = wings[call.phase] if call.round == 0 else _moved(wings[call.phase])
        if call.kind == "build":
            built[call.phase] = build_wing(model, wing, stores[call.phase])
            continue
        result = getattr(built[call.phase], call.kind)(wing.condition, wing.planform)
        if call.kind == "coefficients":
            problem = coefficients_problem(result, wing.condition)
            if problem:
                raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
            values = {f"coefficient {name}": np.asarray(v) for name, v in result.as_dict().items()}
        else:
            problem = gradients_problem(result, model, wing.condition)
            if problem:
                raise CheckSkipped(f"{problem} (judged by check gradient_keys)")
            values = {f"gradient {name}": np.asarray(v, dtype=float) for name, v in result.items()}
        results[(call.phase, call.kind, call.round)] = values
    return results


def check_shared_state(model: type[AerodynamicLoads]) -> None:
    """Check phases built on one workspace and evaluated interleaved give, bit for bit, what each gives alone.

    Two phases sharing a wing, with different zero-lift drags and span efficiencies, two
    rounds in the order a Newton solver calls them; each phase's calls are then repeated in the
    same order for that phase alone, on a workspace of its own.
    """
    wings = phases(model)
    calls = list(_schedule(len(wings)))
    shared_store = model.new_workspace()
    together = _run(model, calls, wings, dict.fromkeys(range(len(wings)), shared_store))
    for phase, wing in enumerate(wings):
        alone = _run(model, [c for c in calls if c.phase == phase], wings, {phase: model.new_workspace()})
        for key, expected in alone.items():
            differences = _differences(expected, together[key], 0.0)
            if differences:
                _, kind, round_ = key
                fail(
                    model,
                    f"phase {wing.label} (round {round_}, {kind}) gives other bits when its workspace is shared with "
                    f"the other phases, evaluated interleaved as a mission does: {'; '.join(differences)}. The "
                    "workspace is shared by every phase: keep nothing in it that belongs to one build (its "
                    "zero-lift drag, its condition), and key every entry by everything the result depends on",
                )
