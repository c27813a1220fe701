"""A study: one case, one loads model, one workspace, flown to a converged sizing result.

:class:`Study` validates everything a case asks for before anything is built (the model by name
and its options, the units of every aircraft value), then sets up
:class:`~cdadt.adapter.analysis.SizingMissionAnalysis` with one workspace from the model's
``new_workspace()`` and flies the staged start to the case's mission. :func:`run_study` is the
one-call form.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.utils.units import convert_units, is_compatible, valid_units

from cdadt.adapter.analysis import (
    BLOCK_FUEL,
    MTOW,
    OEW,
    TOFL,
    TOTAL_FUEL,
    SizingMissionAnalysis,
    convergence_stages,
    set_stage,
    set_takeoff_guesses,
)
from cdadt.adapter.diagnosis import BoundWatch, Diagnosis, diagnose
from cdadt.adapter.linesearch import BacktrackOnAnalysisError
from cdadt.cases import AIRCRAFT_INPUTS, PHASES, Case, CaseError, ModelChoice, Quantity, load_case
from cdadt.cases.limits import AIRCRAFT_LIMITS
from cdadt.models import AerodynamicLoads, CompositeLoads, LoadsError
from cdadt.models.contract import moment_support_problem
from cdadt.models.envelope import outside_envelope
from cdadt.plugins import PluginError, compose_installed

__all__ = ["StageReport", "Study", "StudyResult", "envelope_warnings", "resolve_model", "run_study"]

Progress = Callable[[str], None]


@dataclass(frozen=True)
class StageReport:
    """How one solve of the staged start went."""

    description: str
    converged: bool
    wall_time_s: float
    message: str | None = None
    diagnosis: Diagnosis | None = None


@dataclass(frozen=True)
class StudyResult:
    """The sizing result of a study.

    Attributes
    ----------
    model : str
        The ``model_name`` flown.
    mtow_kg, oew_kg : float
        Maximum takeoff and operating empty weight. This and the four below are the last
        iterate's when ``converged`` is false: not results.
    block_fuel_kg : float
        Fuel from brake release to the end of the descent.
    total_fuel_kg : float
        Fuel including reserves and loiter (what the MTOW closure carries).
    tofl_m : float
        Balanced field length.
    converged : bool
        Whether the final solve converged.
    wall_time_s : float
        Setup and all solves.
    message : str or None
        Why it did not converge, if it did not (the diagnosis's one-line message).
    stages : tuple of StageReport
        One per solve.
    profile : Mapping[str, Mapping[str, numpy.ndarray]]
        Per flight phase: ``range_nmi``, ``altitude_ft``, ``mach``, ``CL`` and ``drag_N``.
    envelope_warnings : tuple of str
        One sentence per quantity for which the flown mission left the model's stated
        :attr:`~cdadt.models.AerodynamicLoads.ENVELOPE` (the wing, or CL, Mach or altitude at
        some node). Empty when it stayed inside, or the model states none.
    diagnosis : Diagnosis or None
        Why the final solve failed and what to change (:func:`~cdadt.adapter.diagnosis.diagnose`).
    """

    model: str
    mtow_kg: float
    oew_kg: float
    block_fuel_kg: float
    total_fuel_kg: float
    tofl_m: float
    converged: bool
    wall_time_s: float
    message: str | None = None
    stages: tuple[StageReport, ...] = ()
    profile: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict, repr=False)
    envelope_warnings: tuple[str, ...] = ()
    diagnosis: Diagnosis | None = None

    RESULT_KEYS = ("mtow_kg", "oew_kg", "block_fuel_kg", "total_fuel_kg", "tofl_m")
    """The numbers that are results only when the mission converged."""

    SUMMARY_KEYS = (
        "model",
        *RESULT_KEYS,
        "converged",
        "wall_time_s",
        "message",
        "diagnosis",
    )

    def as_dict(self) -> dict[str, Any]:
        """Return the summary ``cdadt run --json`` prints: exactly :attr:`SUMMARY_KEYS`.

        An unconverged mission's numbers are not results: they are ``None`` here, and
        ``message`` and ``diagnosis`` (a :meth:`Diagnosis.as_dict`) say why. The attributes keep
        the last iterate for inspection.
        """
        summary = {key: getattr(self, key) for key in self.SUMMARY_KEYS}
        if not self.converged:
            summary.update(dict.fromkeys(self.RESULT_KEYS))
        summary["diagnosis"] = None if self.diagnosis is None else self.diagnosis.as_dict()
        return summary


def resolve_model(choice: ModelChoice, source: str = "<case>") -> type[AerodynamicLoads]:
    """Return the installed model ``choice`` names, configured with its options (a composite for a buildup).

    Raises
    ------
    CaseError
        Naming ``model.name`` when no such model is installed (listing those that are), or
        the option the model refuses.
    """
    try:
        return compose_installed(choice.parts)
    except PluginError as exc:
        raise CaseError(f"{source}: {'model' if choice.add else 'model.name'}: {exc}") from None
    except LoadsError as exc:
        raise CaseError(f"{source}: model: {exc}") from None


def check_units(case: Case) -> None:
    """Raise :class:`CaseError` naming the first aircraft value whose units cannot be used.

    A value in other units than the analysis's is converted and held to its physical range
    (:data:`~cdadt.cases.limits.AIRCRAFT_LIMITS`), which the case could not do without units.
    """
    for section, quantities in (("aircraft", case.aircraft), ("overrides", case.overrides)):
        for name, quantity in quantities.items():
            key = f"{case.source}: {section}.{name}"
            expected = AIRCRAFT_INPUTS[name]
            if expected is None:
                if quantity.units is not None:
                    raise CaseError(f"{key} is dimensionless and takes no units, got {quantity.units!r}")
            elif not valid_units(quantity.units):
                raise CaseError(f"{key}: {quantity.units!r} is not a unit OpenMDAO knows")
            elif not is_compatible(quantity.units, expected):
                raise CaseError(f"{key}: {quantity.units!r} cannot be converted to {expected!r}")
            elif quantity.units != expected:
                # The case checked values stated in the analysis's units; these it could not convert.
                value = float(convert_units(quantity.value, quantity.units, expected))
                problem = AIRCRAFT_LIMITS[name].problem(f"{case.source}: {section}.{name}", value, expected)
                if problem:
                    raise CaseError(f"{problem}, from {quantity.value!r} {quantity.units}")


class Study:
    """One case flown with one loads model.

    Parameters
    ----------
    case : Case, optional
        Default: the shipped B738 case.
    progress : callable, optional
        Called with one line of text as each stage starts and ends.
    iprint : int, optional
        The Newton solver's ``iprint``. Default -1 (silent; ``progress`` reports the stages).
    comm : MPI communicator, optional
        The problem's communicator. Default: OpenMDAO's (the world under MPI); a sweep gives
        each rank's study ``MPI.COMM_SELF``.

    Raises
    ------
    CaseError
        From the constructor, before anything is built: unknown model, bad model option, units
        that do not fit.

    Attributes
    ----------
    model : type[AerodynamicLoads]
        The configured model class.
    problem : openmdao.api.Problem or None
        Set up by :meth:`setup` (or :meth:`run`); kept for derivatives and inspection.
    workspace : object or None
        The one store every phase shares, created by :meth:`setup`.
    """

    def __init__(
        self, case: Case | None = None, *, progress: Progress | None = None, iprint: int = -1, comm: Any = None
    ) -> None:
        self.case = load_case() if case is None else case
        self.model = resolve_model(self.case.model, self.case.source)
        check_units(self.case)
        if self.case.trim is not None:
            refused = moment_support_problem(self.model)
            if refused:
                raise CaseError(f"{self.case.source}: [trim] flies the mission trimmed, but {refused}")
        self.problem: om.Problem | None = None
        self.workspace: object | None = None
        self._progress = progress or (lambda line: None)
        self._iprint = iprint
        self._comm = comm

    def setup(self) -> om.Problem:
        """Build and set up the problem, with a fresh workspace; return it."""
        mission = self.case.mission
        self._progress(f"setting up the mission: model {self.model.model_name}, {mission.num_nodes} nodes per phase")
        self.workspace = self.model.new_workspace()
        self.problem = self._new_problem(self.model, self.workspace)
        return self.problem

    def _new_problem(self, model: type[AerodynamicLoads], workspace: object, *, configure: bool = True) -> om.Problem:
        mission, solver = self.case.mission, self.case.solver
        problem = om.Problem(
            SizingMissionAnalysis(
                num_nodes=mission.num_nodes,
                loads_model=model,
                workspace=workspace,
                aircraft=self.case.aircraft_inputs(),
                trim=self.case.trim,
            ),
            comm=self._comm,
            reports=False,
        )
        newton = problem.model.nonlinear_solver = om.NewtonSolver()
        newton.options["solve_subsystems"] = True
        newton.options["maxiter"] = solver.maxiter
        newton.options["atol"] = solver.atol
        newton.options["rtol"] = solver.rtol
        newton.options["iprint"] = self._iprint
        # Raise on non-convergence so that a study can never report an unconverged number as a result.
        newton.options["err_on_non_converge"] = True
        problem.model.linear_solver = om.DirectSolver()
        # The full bounded step, halved while a loads model refuses it (see adapter.linesearch).
        newton.linesearch = BacktrackOnAnalysisError(iprint=-1)
        newton.linesearch.options["print_bound_enforce"] = False
        if configure:  # the study's own problem; not a buildup's base, flown only to start it
            self.configure(problem)
        problem.setup()
        return problem

    def configure(self, problem: om.Problem) -> None:
        """Add to ``problem`` before it is set up; nothing here (a driver study adds its own)."""

    def run(self) -> StudyResult:
        """Set up, fly the staged start to the case's mission and return the result.

        A stage that fails (no convergence, or a loads model refusing an intermediate state) is
        reported and the next stage is still flown, as the reference example does; the result is
        converged when the last stage is. A drag buildup (:class:`~cdadt.models.CompositeLoads`)
        is started from its base model's solution: see :meth:`_start_from_base`.

        If the warm-up itself fails and the case's aircraft is not the shipped B738, the cold
        start may simply be too far from a solution (a 110 m² wing: the first Newton steps send
        the rejected-takeoff roll to a negative airspeed). The study is then set up again and
        flown by continuation: the warm-up with the shipped aircraft, the warm-up with the
        case's, then the remaining stages. A case the cold start converges is never flown twice.
        """
        start = time.perf_counter()
        problem = self.setup()
        mission = self.case.mission
        set_takeoff_guesses(problem, mission)
        stages = convergence_stages(mission)
        reports = []
        if issubclass(self.model, CompositeLoads):
            reports = self._start_from_base(problem, stages)
            stages = stages[-1:]
        for number, stage in enumerate(stages, start=1):
            reports.append(self._fly_stage(problem, stage, f"stage {number}/{len(stages)} ({stage.description})"))
        shipped = _shipped_aircraft()
        cold_start_failed = not reports[0].converged and not reports[-1].converged
        if cold_start_failed and not issubclass(self.model, CompositeLoads) and self.case.aircraft_inputs() != shipped:
            self._progress("the warm-up failed from the cold start: flying it with the shipped aircraft first")
            problem = self.setup()
            set_takeoff_guesses(problem, mission)
            _set_aircraft(problem, shipped)
            warm_up = stages[0]
            shipped_warm_up = replace(warm_up, description="warm-up, shipped aircraft")
            retry = [self._fly_stage(problem, shipped_warm_up, f"retry 1/4 ({shipped_warm_up.description})")]
            if retry[0].converged:
                _set_aircraft(problem, self.case.aircraft_inputs())
                case_warm_up = replace(warm_up, description="warm-up, the case's aircraft")
                retry.append(self._fly_stage(problem, case_warm_up, f"retry 2/4 ({case_warm_up.description})"))
                retry += [
                    self._fly_stage(problem, stage, f"retry {n}/4 ({stage.description})")
                    for n, stage in enumerate(stages[1:], 3)
                ]
            reports += retry
        final = reports[-1]
        left = envelope_warnings(self.model, problem)
        for line in left:
            self._progress(f"warning: outside {self.model.model_name}'s envelope: {line}")
        return StudyResult(
            model=self.model.model_name,
            mtow_kg=_scalar(problem, MTOW, "kg"),
            oew_kg=_scalar(problem, OEW, "kg"),
            block_fuel_kg=_scalar(problem, BLOCK_FUEL, "kg"),
            total_fuel_kg=_scalar(problem, TOTAL_FUEL, "kg"),
            tofl_m=_scalar(problem, TOFL, "m"),
            converged=final.converged,
            wall_time_s=time.perf_counter() - start,
            message=None if final.converged else f"the mission did not converge: {final.diagnosis.message}",
            stages=tuple(reports),
            diagnosis=final.diagnosis,
            profile=_profile(problem),
            envelope_warnings=tuple(left),
        )

    def _fly_stage(self, problem: om.Problem, stage: Any, label: str) -> StageReport:
        """Solve one stage of the staged start and report it; a failure is reported, not raised."""
        self._progress(f"{label}: {stage.range_nmi:g} nmi at {stage.cruise_altitude_ft:g} ft ...")
        set_stage(problem, self.case.mission, stage)
        stage_start = time.perf_counter()
        try:
            with BoundWatch(problem) as watch:
                problem.run_model()
        except om.AnalysisError as exc:
            # Diagnose now: the next stage starts from, and overwrites, the state this one left.
            try:
                diagnosis = diagnose(problem, exc, pushed=watch.pushed)
            except Exception as failure:  # a study must still report its stages if this breaks
                diagnosis = Diagnosis("unknown", str(exc), f"no diagnosis ({type(failure).__name__}: {failure})")
            self._progress(f"{label} did not converge: {diagnosis.message}")
            return StageReport(stage.description, False, time.perf_counter() - stage_start, str(exc), diagnosis)
        report = StageReport(stage.description, True, time.perf_counter() - stage_start)
        self._progress(f"{label} converged in {report.wall_time_s:.1f} s")
        return report

    def _start_from_base(self, problem: om.Problem, stages: tuple[Any, ...]) -> list[StageReport]:
        """Fly the buildup's base model through the staged start; start ``problem`` from its solution.

        A buildup's increments can move the takeoff far from the cold start's guesses (profile
        drag due to lift at rotation, CL ~2.5), and Newton from there steps a takeoff speed
        negative. The base's converged mission is a start it reaches in one solve (a
        continuation in the increments). The base shares its part of the buildup's workspace.
        """
        base = self.model.BASE  # type: ignore[attr-defined]
        base_problem = self._new_problem(base, self.workspace.parts[0], configure=False)  # type: ignore[attr-defined]
        set_takeoff_guesses(base_problem, self.case.mission)
        reports = [
            self._fly_stage(
                base_problem, stage, f"base {base.model_name}, stage {n}/{len(stages)} ({stage.description})"
            )
            for n, stage in enumerate(stages, start=1)
        ]
        set_stage(problem, self.case.mission, stages[-1])
        problem.final_setup()
        solution = base_problem.model.list_outputs(out_stream=None, prom_name=False, return_format="dict")
        for name, meta in solution.items():
            problem.set_val(name, meta["val"])
        return reports


def _shipped_aircraft() -> dict[str, Quantity]:
    return load_case().aircraft_inputs()


def _set_aircraft(problem: om.Problem, aircraft: Mapping[str, Quantity]) -> None:
    for name, quantity in aircraft.items():
        problem.set_val(name, quantity.value, units=quantity.units)


def run_study(case: Case | None = None, *, progress: Progress | None = None, iprint: int = -1) -> StudyResult:
    """Fly ``case`` (default: the shipped B738 case) and return its :class:`StudyResult`."""
    return Study(case, progress=progress, iprint=iprint).run()


def _scalar(problem: om.Problem, name: str, units: str) -> float:
    return float(problem.get_val(name, units=units).item())


def _profile(problem: om.Problem) -> Mapping[str, Mapping[str, np.ndarray]]:
    quantities = {
        "range_nmi": ("range", "nmi"),
        "altitude_ft": ("fltcond|h", "ft"),
        "mach": ("fltcond|M", None),
        "CL": ("fltcond|CL", None),
        "drag_N": ("drag", "N"),
    }
    return MappingProxyType(
        {
            phase: MappingProxyType(
                {
                    key: np.array(problem.get_val(f"mission.{phase}.{name}", units=units))
                    for key, (name, units) in quantities.items()
                }
            )
            for phase in PHASES
        }
    )


# Where the quantities an envelope bounds live in the mission, and their units there.
_ENVELOPE_WING = {"area": ("ac|geom|wing|S_ref", "m**2"), "AR": ("ac|geom|wing|AR", None)}
_ENVELOPE_WING.update(sweep=("ac|geom|wing|c4sweep", "deg"), taper=("ac|geom|wing|taper", None))
_ENVELOPE_NODES = {"CL": ("fltcond|CL", None), "mach": ("fltcond|M", None), "altitude": ("fltcond|h", "m")}


def envelope_warnings(model: type[AerodynamicLoads], problem: om.Problem) -> list[str]:
    """Return where the mission in ``problem`` left ``model``'s ENVELOPE, one sentence per quantity."""
    envelope = dict(getattr(model, "ENVELOPE", {}) or {})
    if not envelope:
        return []
    values: dict[str, np.ndarray] = {}
    for name, (variable, units) in _ENVELOPE_WING.items():
        if name in envelope:
            values[name] = np.atleast_1d(problem.get_val(variable, units=units))
    for name, (variable, units) in _ENVELOPE_NODES.items():
        if name in envelope:
            values[name] = np.concatenate(
                [np.atleast_1d(problem.get_val(f"mission.{phase}.{variable}", units=units)) for phase in PHASES]
            )
    return outside_envelope(envelope, values)
