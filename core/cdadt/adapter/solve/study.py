"""A study: one case, one loads model, one workspace, flown to a converged sizing result.

:class:`Study` validates everything a case asks for before anything is built (the model by name
and its options, the units of every aircraft value), then tries its start strategies
(:mod:`~cdadt.adapter.solve.continuation`) in order, each on a fresh
:class:`~cdadt.adapter.mission.analysis.SizingMissionAnalysis` with one workspace from the
model's ``new_workspace()``, until one converges. :func:`run_study` is the one-call form. An
optimization or a sweep composes a study: it hands the study a ``configure`` step for its own
problem and reads the problem once the study has flown it.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import openmdao.api as om
from openmdao.utils.units import convert_units, is_compatible, valid_units

from cdadt.adapter.mission.analysis import SizingMissionAnalysis
from cdadt.adapter.solve.continuation import Attempt, Flight, StartStrategy, default_starts
from cdadt.adapter.solve.diagnosis import BoundWatch, Diagnosis, diagnose
from cdadt.adapter.solve.linesearch import BacktrackOnAnalysisError
from cdadt.adapter.solve.result import StageReport, StudyResult, envelope_warnings
from cdadt.adapter.solve.stages import Stage, set_stage
from cdadt.cases import Case, CaseError, ModelChoice, load_case
from cdadt.cases.origins import Origins
from cdadt.cases.validation import check_case_units
from cdadt.models import AerodynamicLoads, LoadsError
from cdadt.models.contract import moment_support_problem
from cdadt.plugins import PluginError, compose_installed

__all__ = [
    "OpenMDAOUnits",
    "StageReport",
    "Study",
    "StudyResult",
    "check_units",
    "envelope_warnings",
    "resolve_model",
    "run_study",
]

Progress = Callable[[str], None]
Configure = Callable[[om.Problem], None]

OBJECT_OPTIONS = ("loads_model", "model", "workspace", "aircraft_model", "aircraft")
"""Options that hold code (a model class, its workspace, the aircraft factory), not data.

A record that pickled them could only be read where that code is importable: every system of a
study's problem leaves them out of what a recorder attached to it stores.
"""


def resolve_model(choice: ModelChoice, source: str | Origins = "<case>") -> type[AerodynamicLoads]:
    """Return the installed model ``choice`` names, configured with its options (a composite for a buildup).

    Parameters
    ----------
    choice : ModelChoice
        The case's model.
    source : str or Origins
        Where the model and its options came from, for messages: the case file, or the case's
        :attr:`~cdadt.cases.Case.origins` (its lines, ``--model`` and ``--set``).

    Raises
    ------
    CaseError
        Naming ``model.name`` when no such model is installed (listing those that are), or
        the option the model refuses.
    """
    origins = source if isinstance(source, Origins) else Origins(source)
    try:
        return compose_installed(choice.parts)
    except PluginError as exc:
        key = "model" if choice.add else "model.name"
        raise CaseError(f"{origins.where(key)}: {key}: {exc}") from None
    except LoadsError as exc:
        raise CaseError(origins.blame(f"model: {exc}")) from None


class OpenMDAOUnits:
    """OpenMDAO's unit tools in the form :func:`cdadt.cases.validation.check_units` asks for."""

    name = "OpenMDAO"
    valid = staticmethod(valid_units)
    compatible = staticmethod(is_compatible)

    @staticmethod
    def convert(value: float, units: str, expected: str) -> float:
        """Return ``value`` in ``units`` converted to ``expected``."""
        return float(convert_units(value, units, expected))


def check_units(case: Case) -> None:
    """Raise :class:`CaseError` naming the first aircraft value whose units cannot be used.

    A value in other units than the analysis's is converted and held to its physical range
    (:data:`~cdadt.cases.limits.AIRCRAFT_LIMITS`), which the case could not do without units
    (see :func:`cdadt.cases.validation.check_case_units`).
    """
    check_case_units(case, OpenMDAOUnits)


class Study:
    """One case flown with one loads model.

    Parameters
    ----------
    case : Case, optional
        Default: the shipped B738 case.
    model : type[AerodynamicLoads], optional
        The configured model to fly. Default: the one the case names, resolved among the
        installed models with its options (:func:`resolve_model`).
    starts : sequence of StartStrategy, optional
        The start strategies to try, in order, until one converges. Default:
        :func:`~cdadt.adapter.solve.continuation.default_starts` of the model.
    configure : callable, optional
        ``configure(problem)``, called on the study's own problem before it is set up (every
        attempt's): where an optimization adds its design variables, responses and driver.
        Helper problems (a buildup's base) never see it.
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
    starts : tuple of StartStrategy
        The strategies :meth:`run` tries.
    problem : openmdao.api.Problem or None
        The study's own problem: set up by :meth:`setup`; after :meth:`run`, the one the last
        strategy tried flew. Kept for derivatives and inspection.
    workspace : object or None
        The one store every phase of :attr:`problem` shares.
    """

    def __init__(
        self,
        case: Case | None = None,
        *,
        model: type[AerodynamicLoads] | None = None,
        starts: Sequence[StartStrategy] | None = None,
        configure: Configure | None = None,
        progress: Progress | None = None,
        iprint: int = -1,
        comm: Any = None,
    ) -> None:
        self.case = load_case() if case is None else case
        self.model = resolve_model(self.case.model, self.case.origins or self.case.source) if model is None else model
        check_units(self.case)
        if self.case.trim is not None:
            refused = moment_support_problem(self.model)
            if refused:
                raise CaseError(f"{self.case.source}: [trim] flies the mission trimmed, but {refused}")
        self.starts = tuple(default_starts(self.model) if starts is None else starts)
        self.problem: om.Problem | None = None
        self.workspace: object | None = None
        self._configure = configure
        self._progress = progress or (lambda line: None)
        self._iprint = iprint
        self._comm = comm

    def progress(self, line: str) -> None:
        """Report one line of progress (to the ``progress`` the study was given)."""
        self._progress(line)

    def setup(self) -> om.Problem:
        """Build and set up the study's own problem, with a fresh workspace; return it."""
        mission = self.case.mission
        self._progress(f"setting up the mission: model {self.model.model_name}, {mission.num_nodes} nodes per phase")
        self.workspace = self.model.new_workspace()
        self.problem = self.new_problem(self.model, self.workspace, own=True)
        return self.problem

    def new_problem(self, model: type[AerodynamicLoads], workspace: object, *, own: bool) -> om.Problem:
        """Return a set-up mission problem of ``model`` sharing ``workspace``.

        ``own`` marks the study's own problem, which ``configure`` is applied to; a helper
        problem (flown only to start the study's) gets the mission and its solvers alone.
        """
        problem = self.build_problem(model, workspace)
        if own and self._configure is not None:
            self._configure(problem)
        problem.setup()
        for system in problem.model.system_iter(recurse=True, include_self=True):
            system.recording_options["options_excludes"] = list(OBJECT_OPTIONS)
        return problem

    def build_problem(self, model: type[AerodynamicLoads], workspace: object) -> om.Problem:
        """Return the mission problem of ``model`` with its solvers, not yet set up.

        The case's B738 sizing mission (:class:`~cdadt.adapter.mission.analysis.SizingMissionAnalysis`),
        Newton with the case's tolerances and a direct linear solver. A subclass may fly another
        mission (a benchmark flies OpenConcept's own drag model in it); ``configure`` and the
        setup are applied to what it returns.
        """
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
        # The full bounded step, halved while a loads model refuses it (see solve.linesearch).
        newton.linesearch = BacktrackOnAnalysisError(iprint=-1)
        newton.linesearch.options["print_bound_enforce"] = False
        return problem

    def run(self) -> StudyResult:
        """Try the start strategies in order until one converges; return the result.

        Each strategy flies a fresh problem; a stage that fails (no convergence, or a loads
        model refusing an intermediate state) is reported and the strategy's next stage is still
        flown, as the reference example does. The result is the last strategy tried: converged
        when its last stage is, with every strategy's stages and the name of the one that
        converged (:attr:`StudyResult.start`).
        """
        start = time.perf_counter()
        flight = Flight(self.model, self._own_problem)
        attempts: list[Attempt] = []
        for strategy in self.starts:
            if attempts and attempts[-1].converged:
                break
            if not strategy.applies(self, attempts):
                continue
            attempts.append(strategy.fly(self, flight))
        if not attempts:
            names = ", ".join(strategy.name for strategy in self.starts) or "none"
            raise ValueError(f"no start strategy of this study applies to {self.model.model_name}: {names}")
        final = attempts[-1]
        self.problem, self.workspace = final.problem, final.workspace
        result = StudyResult.from_problem(
            final.problem,
            self.model,
            wall_time_s=time.perf_counter() - start,
            stages=[report for attempt in attempts for report in attempt.stages],
            start=final.start,
        )
        for line in result.envelope_warnings:
            self._progress(f"warning: outside {self.model.model_name}'s envelope: {line}")
        return result

    def _own_problem(self) -> tuple[om.Problem, object]:
        problem = self.setup()
        return problem, self.workspace

    def fly_stage(self, problem: om.Problem, stage: Stage, label: str) -> StageReport:
        """Solve one stage on ``problem`` and report it; a failure is reported (and diagnosed), not raised."""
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


def run_study(case: Case | None = None, *, progress: Progress | None = None, iprint: int = -1) -> StudyResult:
    """Fly ``case`` (default: the shipped B738 case) and return its :class:`StudyResult`."""
    return Study(case, progress=progress, iprint=iprint).run()
