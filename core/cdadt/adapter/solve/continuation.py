"""How a study starts its mission: an ordered list of strategies, each from something that converged.

Newton converges the sizing mission only from near a solution, so every way of flying a case is
a continuation from something that converged. Each :class:`StartStrategy` is one such way:

- :class:`StagedProfile`: OpenConcept's own: from the cold start's guesses, a short, low warm-up
  mission, then the case's with a gentle descent, then the case's
  (:func:`~cdadt.adapter.solve.stages.convergence_stages`).
- :class:`FromShippedAircraft`: the warm-up flown with the shipped B738, then with the case's
  aircraft from that solution, then the remaining stages: for a case whose cold start is too
  far from a solution (a 110 m² wing: the first Newton steps send the rejected-takeoff roll to
  a negative airspeed). It declines unless the strategy before it failed at its warm-up and the
  case's aircraft is not the shipped one.
- :class:`BaseModelFirst`: for a drag buildup, another strategy flown with the buildup's base
  model alone; the buildup's mission is then solved once from the base's solution (its
  increments can move the takeoff far from the cold start's guesses).
- :class:`FromSolution`: the case's mission solved once from a given converged
  :data:`MissionState`, such as a neighbouring sweep point's: the extension point for
  warm-started studies.

A :class:`~cdadt.adapter.solve.study.Study` tries its strategies in order, each on a fresh
problem, until one converges, and records which one did
(:attr:`~cdadt.adapter.solve.result.StudyResult.start`). A case that the first strategy
converges is flown exactly once. :func:`capture_state` and :func:`restore_state` are the one
way a solution is carried to another problem, or back to the same one (the back-off driver's
restore of the last converged design).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
import openmdao.api as om

from cdadt.adapter.solve.result import StageReport
from cdadt.adapter.solve.stages import Stage, convergence_stages, set_stage, set_takeoff_guesses
from cdadt.cases import Case, Quantity, load_case
from cdadt.models import AerodynamicLoads, CompositeLoads

__all__ = [
    "Attempt",
    "BaseModelFirst",
    "Flight",
    "FromShippedAircraft",
    "FromSolution",
    "MissionState",
    "StagedProfile",
    "StartStrategy",
    "StudyLike",
    "capture_state",
    "default_starts",
    "restore_state",
]

MissionState = Mapping[str, np.ndarray]
"""Every output of a solved problem by absolute name: what one problem's solution carries to another."""


def capture_state(problem: om.Problem) -> dict[str, np.ndarray]:
    """Return a copy of every output of ``problem`` (after its solve), by absolute name."""
    outputs = problem.model.list_outputs(out_stream=None, prom_name=False, return_format="dict")
    return {name: np.array(meta["val"], copy=True) for name, meta in outputs.items()}


def restore_state(problem: om.Problem, state: MissionState) -> None:
    """Set every output ``state`` holds on ``problem`` (set up; same structure as where it came from)."""
    for name, value in state.items():
        problem.set_val(name, value)


class StudyLike(Protocol):
    """What a start strategy uses of the study it starts (:class:`cdadt.adapter.Study` is one)."""

    case: Case
    model: type[AerodynamicLoads]

    def progress(self, line: str) -> None:
        """Report one line of progress."""

    def new_problem(self, model: type[AerodynamicLoads], workspace: object, *, own: bool) -> om.Problem:
        """Return a set-up mission problem of ``model`` sharing ``workspace``."""

    def fly_stage(self, problem: om.Problem, stage: Stage, label: str) -> StageReport:
        """Solve one stage on ``problem`` and report it, never raising for a failed solve."""


@dataclass(frozen=True)
class Flight:
    """What a strategy flies: a model, how to make a fresh problem of it, and how to label its stages.

    Attributes
    ----------
    model : type[AerodynamicLoads]
        The configured model the problems carry.
    new_problem : callable
        ``new_problem() -> (problem, workspace)``: a fresh problem, set up, with its workspace.
    label : str
        Put before every stage's progress line (``"base parabolic_polar, "``; empty for the
        study's own model).
    """

    model: type[AerodynamicLoads]
    new_problem: Callable[[], tuple[om.Problem, object]]
    label: str = ""


@dataclass(frozen=True)
class Attempt:
    """What one strategy's solves left: the problem, its workspace and one report per solve."""

    start: str
    problem: om.Problem
    workspace: object
    stages: tuple[StageReport, ...]

    @property
    def converged(self) -> bool:
        """Whether the last solve converged."""
        return bool(self.stages) and self.stages[-1].converged


class StartStrategy(ABC):
    """One way of starting a study's mission; subclass it to add one.

    Attributes
    ----------
    name : str
        What :attr:`~cdadt.adapter.solve.result.StudyResult.start` records when it converges.
    """

    name: str = ""

    def applies(self, study: StudyLike, earlier: Sequence[Attempt]) -> bool:
        """Return whether to try this strategy, given the attempts already made (all failed).

        Default: always.
        """
        return True

    @abstractmethod
    def fly(self, study: StudyLike, flight: Flight) -> Attempt:
        """Fly ``flight`` through this strategy's solves on a fresh problem; never raise for a failed solve."""


class StagedProfile(StartStrategy):
    """From the cold start's guesses through :func:`~cdadt.adapter.solve.stages.convergence_stages`."""

    name = "staged profile"

    def fly(self, study: StudyLike, flight: Flight) -> Attempt:
        """Fly the warm-up, the gentle descent and the case's mission, each from the last."""
        problem, workspace = flight.new_problem()
        set_takeoff_guesses(problem, study.case.mission)
        stages = convergence_stages(study.case.mission)
        reports = tuple(
            study.fly_stage(problem, stage, f"{flight.label}stage {number}/{len(stages)} ({stage.description})")
            for number, stage in enumerate(stages, start=1)
        )
        return Attempt(self.name, problem, workspace, reports)


class FromShippedAircraft(StartStrategy):
    """The warm-up with the shipped aircraft, then the case's aircraft from there, then the rest.

    Applies only when the attempt before it failed at its warm-up (the cold start) and the
    case's aircraft differs from the shipped one: a case the cold start converges, or whose
    mission fails later, is not flown again.
    """

    name = "from the shipped aircraft"

    def applies(self, study: StudyLike, earlier: Sequence[Attempt]) -> bool:
        """Whether the last attempt failed at its warm-up, for another aircraft than the shipped one."""
        if not earlier or not earlier[-1].stages or earlier[-1].stages[0].converged:
            return False
        return study.case.aircraft_inputs() != shipped_aircraft()

    def fly(self, study: StudyLike, flight: Flight) -> Attempt:
        """Fly the warm-up shipped, the warm-up the case's, then the remaining stages."""
        study.progress(
            f"{flight.label}the warm-up failed from the cold start: flying it with the shipped aircraft first"
        )
        problem, workspace = flight.new_problem()
        mission = study.case.mission
        set_takeoff_guesses(problem, mission)
        set_aircraft(problem, shipped_aircraft())
        warm_up, *rest = convergence_stages(mission)
        total = 2 + len(rest)
        shipped = replace(warm_up, description="warm-up, shipped aircraft")
        reports = [study.fly_stage(problem, shipped, f"{flight.label}retry 1/{total} ({shipped.description})")]
        if reports[0].converged:
            set_aircraft(problem, study.case.aircraft_inputs())
            own = replace(warm_up, description="warm-up, the case's aircraft")
            reports.append(study.fly_stage(problem, own, f"{flight.label}retry 2/{total} ({own.description})"))
            reports += [
                study.fly_stage(problem, stage, f"{flight.label}retry {number}/{total} ({stage.description})")
                for number, stage in enumerate(rest, start=3)
            ]
        return Attempt(self.name, problem, workspace, tuple(reports))


class BaseModelFirst(StartStrategy):
    """A buildup's base model flown by ``inner``; the buildup solved once from the base's solution.

    Parameters
    ----------
    inner : StartStrategy
        How the base model's mission is flown (default :class:`StagedProfile`).

    Applies to a drag buildup (:class:`~cdadt.models.CompositeLoads`) when ``inner`` applies.
    The base shares its part of the buildup's workspace, and its problem is a helper: it gets no
    driver, design variables or recorder of the study's own.
    """

    def __init__(self, inner: StartStrategy | None = None) -> None:
        self.inner = StagedProfile() if inner is None else inner
        self.name = f"base model first, {self.inner.name}"

    def applies(self, study: StudyLike, earlier: Sequence[Attempt]) -> bool:
        """Whether the study's model is a buildup and the inner strategy applies."""
        return issubclass(study.model, CompositeLoads) and self.inner.applies(study, earlier)

    def fly(self, study: StudyLike, flight: Flight) -> Attempt:
        """Fly the base by the inner strategy, then the buildup's mission once from its solution."""
        problem, workspace = flight.new_problem()
        set_takeoff_guesses(problem, study.case.mission)
        base: type[AerodynamicLoads] = flight.model.BASE  # type: ignore[attr-defined]
        base_workspace = workspace.parts[0]  # type: ignore[attr-defined]
        helper = Flight(
            base,
            lambda: (study.new_problem(base, base_workspace, own=False), base_workspace),
            f"{flight.label}base {base.model_name}, ",
        )
        inner = self.inner.fly(study, helper)
        final = convergence_stages(study.case.mission)[-1]
        report = fly_from_state(study, problem, capture_state(inner.problem), final, "stage 1/1")
        return Attempt(self.name, problem, workspace, (*inner.stages, report))


class FromSolution(StartStrategy):
    """The case's mission solved once from a converged :data:`MissionState` of the same structure.

    Parameters
    ----------
    state : MissionState
        A solution of the same mission (same model, same number of nodes): a neighbouring
        sweep point's, from :func:`capture_state`. The case's own aircraft values replace the
        state's before the solve.
    name : str, optional
        What the result records when it converges.
    """

    def __init__(self, state: MissionState, name: str = "from a converged solution") -> None:
        self.state = state
        self.name = name

    def fly(self, study: StudyLike, flight: Flight) -> Attempt:
        """Set the state and the case's aircraft, then solve the case's mission."""
        problem, workspace = flight.new_problem()
        final = convergence_stages(study.case.mission)[-1]
        report = fly_from_state(
            study, problem, self.state, final, f"{flight.label}{self.name}", aircraft=study.case.aircraft_inputs()
        )
        return Attempt(self.name, problem, workspace, (report,))


def fly_from_state(
    study: StudyLike,
    problem: om.Problem,
    state: MissionState,
    stage: Stage,
    label: str,
    *,
    aircraft: Mapping[str, Quantity] | None = None,
) -> StageReport:
    """Solve ``stage`` on ``problem`` started from ``state`` (then ``aircraft``'s values, if given)."""
    set_stage(problem, study.case.mission, stage)
    problem.final_setup()
    restore_state(problem, state)
    if aircraft is not None:
        set_aircraft(problem, aircraft)
    return study.fly_stage(problem, stage, f"{label} ({stage.description})")


def default_starts(model: type[AerodynamicLoads]) -> tuple[StartStrategy, ...]:
    """Return the strategies a study of ``model`` tries by default, in order.

    The staged profile, then from the shipped aircraft; for a drag buildup each of them with
    the base model first.
    """
    if issubclass(model, CompositeLoads):
        return (BaseModelFirst(StagedProfile()), BaseModelFirst(FromShippedAircraft()))
    return (StagedProfile(), FromShippedAircraft())


def shipped_aircraft() -> dict[str, Quantity]:
    """Return the aircraft of the shipped case (OpenConcept's B738)."""
    return load_case().aircraft_inputs()


def set_aircraft(problem: om.Problem, aircraft: Mapping[str, Quantity]) -> None:
    """Set every aircraft input of ``problem`` to ``aircraft``'s values."""
    for name, quantity in aircraft.items():
        problem.set_val(name, quantity.value, units=quantity.units)
