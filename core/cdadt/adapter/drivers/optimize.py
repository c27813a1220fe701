"""Gradient-based design on the full sizing mission: a case's ``[optimize]`` section, flown.

:class:`OptimizationStudy` composes a :class:`~cdadt.adapter.solve.study.Study`: it hands the
study a ``configure`` step that adds to the study's problem the wing span, the design
variables, the objective, the constraints (:mod:`~cdadt.adapter.drivers.optimize_problem`) and
a :class:`~cdadt.adapter.drivers.backoff.BackOffScipyDriver`. The study flies the baseline by
its start strategies; then the driver runs on the same problem. Every gradient the optimizer
sees is an analytic total through the converged mission (the loads model's ``drag_gradients``
and OpenConcept's partials, solved by the mission's direct linear solver), never a finite
difference.

Failed evaluations
    A design where the mission fails is a point the optimizer backs off from, through
    :class:`~cdadt.adapter.drivers.backoff.BackOffScipyDriver`.

Throttle at its bound
    OpenConcept's steady-flight balance holds throttle within [0.01, 1.05]; a design whose
    prescribed climb needs more thrust (or whose prescribed descent needs less than idle) makes
    throttle sit at a bound and Newton stall. The optimizer sees this coming through the
    ``<phase>_throttle`` constraints (one per node, with analytic gradients): the linearized
    constraint keeps SLSQP's steps on the feasible side, and an overshoot beyond the bound is a
    failed evaluation it backs off from. The engine rating can be a design variable
    as well (``"ac|propulsion|engine|rating"`` in ``[optimize.design]``), as in a sizing study.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.drivers.backoff import BackOffScipyDriver, Evaluation, FailedDesignError
from cdadt.adapter.drivers.optimize_problem import (
    ACTIVE_TOL,
    WING,
    WingSpanComp,
    add_optimization,
    check_optimize,
    response_path,
)
from cdadt.adapter.drivers.optimize_result import (
    ConstraintReport,
    DesignReport,
    OptimizationResult,
    critical_value,
    kkt_residual,
)
from cdadt.adapter.drivers.provenance_record import record_provenance
from cdadt.adapter.openmdao_internals import TOP_LEVEL_SOLVER_NOTE
from cdadt.adapter.solve.result import StudyResult
from cdadt.adapter.solve.study import Configure, Progress, Study
from cdadt.cases import Case
from cdadt.cases.optimize import CONSTRAINTS, OBJECTIVES
from cdadt.models import AerodynamicLoads
from cdadt.schema import objective_result

__all__ = [
    "ACTIVE_TOL",
    "BackOffScipyDriver",
    "ConstraintReport",
    "DesignReport",
    "Evaluation",
    "FailedDesignError",
    "OptimizationResult",
    "OptimizationStudy",
    "WingSpanComp",
    "check_optimize",
    "kkt_residual",
]

Iteration = Callable[[Evaluation], None]


class OptimizationStudy:
    """A case's ``[optimize]`` section flown: the baseline by a study, then the driver.

    Parameters
    ----------
    case : Case
        A case with an ``[optimize]`` section.
    model : type[AerodynamicLoads], optional
        As for :class:`~cdadt.adapter.solve.study.Study`: default, the case's model.
    progress : callable, optional
        As for :class:`~cdadt.adapter.solve.study.Study`: one line per stage of the baseline.
    on_evaluation : callable, optional
        Called with each :class:`Evaluation` of the driver.
    record : str or Path, optional
        Write OpenMDAO's ``SqliteRecorder`` of every driver iteration (design variables,
        objective, constraints, and the total derivatives of each major iteration) to this file.
    iprint : int, optional
        As for :class:`~cdadt.adapter.solve.study.Study`.
    provenance : mapping, optional
        Written into the record as metadata (see :mod:`cdadt.adapter.drivers.provenance_record`).
    configure : callable, optional
        ``configure(problem)``, applied after the optimization's own configuration (design
        variables, responses, driver) and before the problem is set up: a further change to
        the problem, such as a benchmark's finite-difference totals.
    study : type[Study], optional
        The study class that builds and flies the problem; a subclass may fly another mission
        (:meth:`~cdadt.adapter.solve.study.Study.build_problem`). Default :class:`Study`.

    Raises
    ------
    CaseError
        From the constructor, before anything is built (see :func:`check_optimize`).

    Attributes
    ----------
    study : Study
        The study that flies the baseline; its problem is the one the driver runs.
    settings : OptimizeSettings
        The case's checked ``[optimize]`` section.
    driver : BackOffScipyDriver or None
        The driver of the study's problem, once it is set up.
    """

    def __init__(
        self,
        case: Case,
        *,
        model: type[AerodynamicLoads] | None = None,
        progress: Progress | None = None,
        on_evaluation: Iteration | None = None,
        record: Any = None,
        iprint: int = -1,
        provenance: Mapping[str, Any] | None = None,
        configure: Configure | None = None,
        study: type[Study] = Study,
    ) -> None:
        self._extra_configure = configure
        self.study = study(case, model=model, configure=self._configure, progress=progress, iprint=iprint)
        self.settings = check_optimize(self.study.case, self.study.model)
        self._on_evaluation = on_evaluation
        self._record = record
        self._provenance = provenance
        self.driver: BackOffScipyDriver | None = None

    @property
    def model(self) -> type[AerodynamicLoads]:
        """The configured model flown."""
        return self.study.model

    @property
    def problem(self) -> om.Problem | None:
        """The study's problem, which the driver runs."""
        return self.study.problem

    @property
    def workspace(self) -> object | None:
        """The study's workspace."""
        return self.study.workspace

    def run(self) -> StudyResult:
        """Fly the baseline only (the study's run), leaving the problem ready for the driver."""
        return self.study.run()

    def _configure(self, problem: om.Problem) -> None:
        """Add the optimization problem, the driver and the recorder (each time the study sets up)."""
        driver_settings = self.settings.driver
        limits, labels = add_optimization(problem, self.settings)
        driver = BackOffScipyDriver(
            optimizer=driver_settings.optimizer, maxiter=driver_settings.maxiter, tol=driver_settings.tol, disp=False
        )
        driver.on_evaluation = self._on_evaluation
        driver.limits, driver.labels = limits, labels
        if self._record is not None:
            driver.add_recorder(om.SqliteRecorder(str(self._record)))
            driver.recording_options["record_derivatives"] = True
            record_provenance(problem, self._provenance)
        problem.driver = driver
        self.driver = driver
        if self._extra_configure is not None:
            self._extra_configure(problem)

    def optimize(self) -> OptimizationResult:
        """Fly the baseline, run the driver and return the :class:`OptimizationResult`.

        When the baseline does not converge, the result carries it and nothing else
        (``success`` false, ``baseline.converged`` false).
        """
        start = time.perf_counter()
        with warnings.catch_warnings():
            # Every Newton solve belongs to the optimization iteration by design; OpenMDAO says so.
            warnings.filterwarnings("ignore", message=TOP_LEVEL_SOLVER_NOTE)
            return self._optimize(start)

    def _optimize(self, start: float) -> OptimizationResult:
        baseline = self.run()
        problem, driver, settings = self.problem, self.driver, self.settings
        assert problem is not None and driver is not None
        initial_planform = self._planform()
        if not baseline.converged:
            return self._result(
                baseline, None, success=False, message=baseline.message or "", start=start, planforms={}
            )
        self.study.progress(
            f"optimizing {settings.objective} over {len(settings.design)} design variables with "
            f"{settings.driver.optimizer} ({len(settings.constraints)} constraints)"
        )
        failed_design = None
        try:
            problem.run_driver()
        except FailedDesignError as exc:
            failed_design, message, success = exc.design, str(exc), False
        else:
            success = bool(driver.scipy_result.success)
            message = str(driver.scipy_result.message)
        optimum = None
        if failed_design is None:
            optimum = StudyResult.from_problem(problem, self.model, wall_time_s=time.perf_counter() - start)
        planforms = {"initial": initial_planform, "final": self._planform()}
        return self._result(
            baseline,
            optimum,
            success=success,
            message=message,
            start=start,
            planforms=planforms,
            failed_design=failed_design,
        )

    # -------------------------------------------------------------- helpers

    def _planform(self) -> dict[str, float]:
        problem = self.problem
        assert problem is not None
        return {key: float(problem.get_val(name, units=units).item()) for key, (name, units) in WING.items()}

    def _result(
        self,
        baseline: StudyResult,
        optimum: StudyResult | None,
        *,
        success: bool,
        message: str,
        start: float,
        planforms: Mapping[str, Mapping[str, float]],
        failed_design: Mapping[str, float] | None = None,
    ) -> OptimizationResult:
        driver, settings, problem = self.driver, self.settings, self.problem
        assert driver is not None and problem is not None
        evaluations = tuple(driver.evaluations)
        ran = bool(evaluations)
        scipy_result = driver.scipy_result if ran else None
        objective_units = OBJECTIVES[settings.objective]
        # The baseline's objective, only if its mission converged: an unconverged iterate is not a number.
        key = objective_result(settings.objective).key
        initial_objective = getattr(baseline, key) if baseline.converged else math.nan
        if ran:
            initial_objective = evaluations[0].objective
        final_objective = math.nan if optimum is None else getattr(optimum, key)
        kkt = kkt_residual(problem) if ran and optimum is not None else (math.nan, math.nan)
        return OptimizationResult(
            model=self.model.model_name,
            optimizer=settings.driver.optimizer,
            success=success and optimum is not None,
            message=message,
            iterations=int(getattr(scipy_result, "nit", driver.gradient_evaluations) or 0),
            mission_evaluations=len(evaluations),
            failed_evaluations=sum(e.failure is not None for e in evaluations),
            gradient_evaluations=driver.gradient_evaluations,
            objective_name=settings.objective,
            objective_units=objective_units,
            objective_initial=initial_objective,
            objective_final=final_objective,
            design=self._design_reports(evaluations) if ran else {},
            constraints=self._constraint_reports() if ran and optimum is not None else {},
            baseline=baseline,
            optimum=optimum,
            kkt_residual=kkt[0],
            kkt_relative=kkt[1],
            wall_time_s=time.perf_counter() - start,
            failed_design=failed_design,
            evaluations=evaluations,
            planforms=planforms,
        )

    def _design_reports(self, evaluations: tuple[Evaluation, ...]) -> dict[str, DesignReport]:
        driver = self.driver
        assert driver is not None
        final = driver.design()
        reports = {}
        for name, band in self.settings.design.items():
            value = final[name]
            width = band.upper - band.lower
            active = None
            if value <= band.lower + ACTIVE_TOL * width:
                active = "lower"
            elif value >= band.upper - ACTIVE_TOL * width:
                active = "upper"
            reports[name] = DesignReport(
                initial=evaluations[0].design[name],
                final=value,
                lower=band.lower,
                upper=band.upper,
                units=band.units,
                active=active,
            )
        return reports

    def _constraint_reports(self) -> dict[str, ConstraintReport]:
        driver = self.driver
        assert driver is not None
        final = driver.get_constraint_values(driver_scaling=False)
        reports = {}
        initial = driver.initial_constraints
        for name, band in self.settings.constraints.items():
            path = response_path(name)
            value = critical_value(np.asarray(final[path], dtype=float), band)
            margin = min(
                abs(value - limit) / max(abs(limit), 1e-12) for limit in (band.lower, band.upper) if limit is not None
            )
            violated = (band.upper is not None and value > band.upper) or (
                band.lower is not None and value < band.lower
            )
            reports[name] = ConstraintReport(
                initial=critical_value(initial[path], band) if path in initial else math.nan,
                final=value,
                lower=band.lower,
                upper=band.upper,
                units=band.units or CONSTRAINTS[name],
                active=bool(violated or margin <= ACTIVE_TOL),
            )
        return reports
