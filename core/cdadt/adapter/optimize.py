"""Gradient-based design on the full sizing mission: a case's ``[optimize]`` section, flown.

:class:`OptimizationStudy` is a :class:`~cdadt.adapter.study.Study` whose problem also carries
the wing span, the design variables, the objective, the constraints and a
:class:`~cdadt.adapter.backoff.BackOffScipyDriver`. It flies the staged start to the baseline and then runs the driver;
every gradient the optimizer sees is an analytic total through the converged mission (the loads
model's ``drag_gradients`` and OpenConcept's partials, solved by the mission's direct linear
solver), never a finite difference.

Failed evaluations
    A design where the mission fails is a point the optimizer backs off from, through
    :class:`~cdadt.adapter.backoff.BackOffScipyDriver` (see :mod:`cdadt.adapter.backoff`).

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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.core.constants import INF_BOUND
from openmdao.utils.units import convert_units

from cdadt.adapter.analysis import BLOCK_FUEL, MTOW, OEW, TOFL, TOTAL_FUEL
from cdadt.adapter.backoff import BackOffScipyDriver, Evaluation, FailedDesignError
from cdadt.adapter.study import OpenMDAOUnits, Progress, Study, StudyResult, _profile, _scalar, envelope_warnings
from cdadt.cases import AIRCRAFT_INPUTS, Band, Case, CaseError, OptimizeSettings
from cdadt.cases.optimize import CONSTRAINTS, OBJECTIVES
from cdadt.cases.validation import check_band, check_units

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

SPAN = "wing_span.span"
"""The wing span output the ``span`` constraint reads."""

WING = {
    "area": ("ac|geom|wing|S_ref", "m**2"),
    "aspect_ratio": ("ac|geom|wing|AR", None),
    "sweep": ("ac|geom|wing|c4sweep", "deg"),
    "taper": ("ac|geom|wing|taper", None),
}
"""Planform argument -> (aircraft input, units): the wing drawn before and after."""

OBJECTIVE_PATHS = {"block_fuel": BLOCK_FUEL, "total_fuel": TOTAL_FUEL, "mtow": MTOW, "oew": OEW}


def response_path(name: str) -> str:
    """Return the model path of an objective or constraint name of :mod:`cdadt.cases.optimize`."""
    if name in OBJECTIVE_PATHS:
        return OBJECTIVE_PATHS[name]
    if name == "tofl":
        return TOFL
    if name == "span":
        return SPAN
    if name.endswith("_throttle"):
        return f"mission.{name.removesuffix('_throttle')}.throttle"
    raise KeyError(name)


ACTIVE_TOL = 1e-4
"""A bound or limit is active when the scaled value is within this of it (scaled: 1e-4 of the
band for a design variable, of the limit for a constraint)."""

Iteration = Callable[[Evaluation], None]


class WingSpanComp(om.ExplicitComponent):
    """Wing span b = √(S·AR), with its analytic partials (the ``span`` constraint)."""

    def setup(self) -> None:
        """Declare S_ref, AR and span."""
        self.add_input("S_ref", val=124.6, units="m**2")
        self.add_input("AR", val=9.45)
        self.add_output("span", val=34.3, units="m")
        self.declare_partials("span", ["S_ref", "AR"])

    def compute(self, inputs: Any, outputs: Any) -> None:
        """Compute b = √(S·AR)."""
        outputs["span"] = np.sqrt(inputs["S_ref"] * inputs["AR"])

    def compute_partials(self, inputs: Any, partials: Any) -> None:
        """db/dS = AR/(2b), db/dAR = S/(2b)."""
        span = np.sqrt(inputs["S_ref"] * inputs["AR"])
        partials["span", "S_ref"] = inputs["AR"] / (2.0 * span)
        partials["span", "AR"] = inputs["S_ref"] / (2.0 * span)


# ------------------------------------------------------------------ validation


def check_optimize(case: Case) -> OptimizeSettings:
    """Return the case's ``[optimize]`` section, its units and starting design checked.

    Raises
    ------
    CaseError
        If the case has no ``[optimize]`` section, a band's units cannot be converted to its
        quantity's, a design variable's start lies outside its band, or the objective is also
        constrained.
    """
    settings = case.optimize
    if settings is None:
        raise CaseError(f"{case.source}: the case has no [optimize] section; see `cdadt optimize --help`")
    aircraft = case.aircraft_inputs()
    for name, band in settings.design.items():
        key = f"{case.source}: optimize.design.{name}"
        check_band(key, name, (band.lower, band.upper), band.units, OpenMDAOUnits)
        start = aircraft[name]
        value = start.value
        if start.units != band.units and start.units is not None and band.units is not None:
            value = float(convert_units(value, start.units, band.units))
        if not band.contains(value):
            raise CaseError(
                f"{key}: the start {value:g}{_unit_text(band.units)} (the case's value) lies outside "
                f"the band [{band.lower:g}, {band.upper:g}]"
            )
    for name, band in settings.constraints.items():
        key = f"{case.source}: optimize.constraints.{name}"
        if name == settings.objective:
            raise CaseError(f"{key}: {name} is the objective; it cannot also be constrained")
        check_units(key, band.units, CONSTRAINTS[name], OpenMDAOUnits)
    return settings


def _unit_text(units: str | None) -> str:
    return f" {units}" if units else ""


# ------------------------------------------------------------------ results


@dataclass(frozen=True)
class DesignReport:
    """A design variable, initial and optimum, in its band's units."""

    initial: float
    final: float
    lower: float
    upper: float
    units: str | None
    active: str | None
    """``"lower"`` or ``"upper"`` when the optimum sits on that bound, else ``None``."""


@dataclass(frozen=True)
class ConstraintReport:
    """A constraint at the start and the optimum: its most critical node for a per-node quantity."""

    initial: float
    final: float
    lower: float | None
    upper: float | None
    units: str | None
    active: bool


@dataclass(frozen=True)
class OptimizationResult:
    """What an optimization of a case found.

    Attributes
    ----------
    success : bool
        The optimizer reported convergence and the optimum is a converged mission.
    message : str
        The optimizer's message, or why the run stopped.
    baseline : StudyResult
        The starting design flown; when it did not converge nothing else was run.
    optimum : StudyResult or None
        The sizing result at the final design (``None`` if the run stopped at a failed design).
    failed_design : dict or None
        Where the run stopped, if it stopped at a design whose mission fails.
    kkt_residual : float
        ``||∇f + Σ μ ∇g||∞`` at the final design over the active constraints and bounds, μ ≥ 0 by
        non-negative least squares, in the optimizer's scaled units.
    kkt_relative : float
        The same over ``||∇f||∞``.
    """

    model: str
    optimizer: str
    success: bool
    message: str
    iterations: int
    mission_evaluations: int
    failed_evaluations: int
    gradient_evaluations: int
    objective_name: str
    objective_units: str
    objective_initial: float
    objective_final: float
    design: Mapping[str, DesignReport]
    constraints: Mapping[str, ConstraintReport]
    baseline: StudyResult
    optimum: StudyResult | None
    kkt_residual: float
    kkt_relative: float
    wall_time_s: float
    failed_design: Mapping[str, float] | None = None
    evaluations: tuple[Evaluation, ...] = field(default=(), repr=False)
    planforms: Mapping[str, Mapping[str, float]] = field(default_factory=dict, repr=False)

    @property
    def objective_change(self) -> float:
        """Relative change of the objective, final over initial minus one."""
        return self.objective_final / self.objective_initial - 1.0

    def as_dict(self) -> dict[str, Any]:
        """Return the object ``cdadt optimize --json`` prints."""
        return {
            "model": self.model,
            "optimizer": self.optimizer,
            "success": self.success,
            "message": self.message,
            "iterations": self.iterations,
            "mission_evaluations": self.mission_evaluations,
            "failed_evaluations": self.failed_evaluations,
            "gradient_evaluations": self.gradient_evaluations,
            "objective": {
                "name": self.objective_name,
                "units": self.objective_units,
                "initial": self.objective_initial,
                "final": self.objective_final,
                "change": self.objective_change,
            },
            "design": {name: vars(report) for name, report in self.design.items()},
            "constraints": {name: vars(report) for name, report in self.constraints.items()},
            "kkt_residual": self.kkt_residual,
            "kkt_relative": self.kkt_relative,
            "failed_design": None if self.failed_design is None else dict(self.failed_design),
            "baseline": self.baseline.as_dict(),
            "optimum": None if self.optimum is None else self.optimum.as_dict(),
            "wall_time_s": self.wall_time_s,
        }


# ------------------------------------------------------------------ the study


class OptimizationStudy(Study):
    """A case's ``[optimize]`` section flown: baseline mission, then the driver.

    Parameters
    ----------
    case : Case
        A case with an ``[optimize]`` section.
    progress : callable, optional
        As for :class:`Study`: one line per stage of the baseline's staged start.
    on_evaluation : callable, optional
        Called with each :class:`Evaluation` of the driver.
    record : str or Path, optional
        Write OpenMDAO's ``SqliteRecorder`` of every driver iteration (design variables,
        objective, constraints, and the total derivatives of each major iteration) to this file.
    iprint : int, optional
        As for :class:`Study`.

    Raises
    ------
    CaseError
        From the constructor, before anything is built (see :func:`check_optimize`).
    """

    def __init__(
        self,
        case: Case,
        *,
        progress: Progress | None = None,
        on_evaluation: Iteration | None = None,
        record: Any = None,
        iprint: int = -1,
    ) -> None:
        super().__init__(case, progress=progress, iprint=iprint)
        self.settings = check_optimize(self.case)
        self._on_evaluation = on_evaluation
        self._record = record
        self.driver: BackOffScipyDriver | None = None

    def configure(self, problem: om.Problem) -> None:
        """Add the span, the design variables, objective, constraints, driver and recorder."""
        settings, driver_settings = self.settings, self.settings.driver
        model = problem.model
        model.add_subsystem(
            "wing_span",
            WingSpanComp(),
            promotes_inputs=[("S_ref", "ac|geom|wing|S_ref"), ("AR", "ac|geom|wing|AR")],
        )
        for name, band in settings.design.items():
            scaling = {"ref0": band.lower, "ref": band.upper} if driver_settings.design_scaling == "band" else {}
            model.add_design_var(name, lower=band.lower, upper=band.upper, units=_units(band, name), **scaling)
        limits, labels = {}, {}
        objective_units = OBJECTIVES[settings.objective]
        model.add_objective(response_path(settings.objective), ref=driver_settings.objective_ref, units=objective_units)
        for name, band in settings.constraints.items():
            magnitude = max(abs(limit) for limit in (band.lower, band.upper) if limit is not None)
            ref = magnitude if magnitude > 0.0 else 1.0
            path = response_path(name)
            model.add_constraint(
                path, lower=band.lower, upper=band.upper, ref=ref, units=band.units or CONSTRAINTS[name]
            )
            limits[path] = (band.lower, band.upper)
            labels[path] = name
        driver = BackOffScipyDriver(
            optimizer=driver_settings.optimizer, maxiter=driver_settings.maxiter, tol=driver_settings.tol, disp=False
        )
        driver.on_evaluation = self._on_evaluation
        driver.limits, driver.labels = limits, labels
        if self._record is not None:
            driver.add_recorder(om.SqliteRecorder(str(self._record)))
            driver.recording_options["record_derivatives"] = True
        problem.driver = driver
        self.driver = driver

    def setup(self) -> om.Problem:
        """Set up as :class:`Study` does; the record leaves out options that hold Python objects."""
        problem = super().setup()
        if self._record is not None:
            # The model class, its workspace and the aircraft factory are code, not data: a
            # record that pickled them could only be read where that code is importable.
            for system in problem.model.system_iter(recurse=True, include_self=True):
                system.recording_options["options_excludes"] = list(_OBJECT_OPTIONS)
        return problem

    def optimize(self) -> OptimizationResult:
        """Fly the baseline, run the driver and return the :class:`OptimizationResult`.

        When the baseline does not converge, the result carries it and nothing else
        (``success`` false, ``baseline.converged`` false).
        """
        start = time.perf_counter()
        with warnings.catch_warnings():
            # Every Newton solve belongs to the optimization iteration by design; OpenMDAO says so.
            warnings.filterwarnings("ignore", message="The top level group has a nonlinear solver")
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
        self._progress(
            f"optimizing {settings.objective} over {len(settings.design)} design variables with "
            f"{settings.driver.optimizer} ({len(settings.constraints)} constraints)"
        )
        failed_design = None
        try:
            problem.run_driver()
        except FailedDesignError as exc:
            failed_design, message, success = exc.design, str(exc), False
        else:
            scipy_result = driver._scipy_optimize_result
            success = bool(scipy_result.success)
            message = str(scipy_result.message)
        optimum = None
        if failed_design is None:
            optimum = self._study_result(start)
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

    def _study_result(self, start: float) -> StudyResult:
        problem = self.problem
        assert problem is not None
        return StudyResult(
            model=self.model.model_name,
            mtow_kg=_scalar(problem, MTOW, "kg"),
            oew_kg=_scalar(problem, OEW, "kg"),
            block_fuel_kg=_scalar(problem, BLOCK_FUEL, "kg"),
            total_fuel_kg=_scalar(problem, TOTAL_FUEL, "kg"),
            tofl_m=_scalar(problem, TOFL, "m"),
            converged=True,
            wall_time_s=time.perf_counter() - start,
            profile=_profile(problem),
            envelope_warnings=tuple(envelope_warnings(self.model, problem)),
        )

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
        driver, settings = self.driver, self.settings
        assert driver is not None and self.problem is not None
        evaluations = tuple(driver.evaluations)
        ran = bool(evaluations)
        scipy_result = getattr(driver, "_scipy_optimize_result", None) if ran else None
        objective_units = OBJECTIVES[settings.objective]
        # The baseline's objective, only if its mission converged: an unconverged iterate is not a number.
        initial_objective = getattr(baseline, _SUMMARY[settings.objective]) if baseline.converged else math.nan
        if ran:
            initial_objective = evaluations[0].objective
        final_objective = math.nan if optimum is None else getattr(optimum, _SUMMARY[settings.objective])
        kkt = kkt_residual(driver) if ran and optimum is not None else (math.nan, math.nan)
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
        final = driver._design()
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
            value = _critical(np.asarray(final[path], dtype=float), band)
            margin = min(
                abs(value - limit) / max(abs(limit), 1e-12) for limit in (band.lower, band.upper) if limit is not None
            )
            violated = (band.upper is not None and value > band.upper) or (
                band.lower is not None and value < band.lower
            )
            reports[name] = ConstraintReport(
                initial=_critical(initial[path], band) if path in initial else math.nan,
                final=value,
                lower=band.lower,
                upper=band.upper,
                units=band.units or CONSTRAINTS[name],
                active=bool(violated or margin <= ACTIVE_TOL),
            )
        return reports


_OBJECT_OPTIONS = ("loads_model", "model", "workspace", "aircraft_model", "aircraft")

_SUMMARY = {"block_fuel": "block_fuel_kg", "total_fuel": "total_fuel_kg", "mtow": "mtow_kg", "oew": "oew_kg"}


def _units(band: Band, name: str) -> str | None:
    return band.units or AIRCRAFT_INPUTS[name]


def _critical(values: np.ndarray, band: Band) -> float:
    """Return the value at the node closest to (or furthest beyond) a limit, on the constraint's scale."""
    limits = [limit for limit in (band.lower, band.upper) if limit is not None]
    scale = max(max(abs(limit) for limit in limits), 1e-12)  # the constraint's ref, as the optimizer sees it
    margins = []
    for limit, sign in ((band.upper, 1.0), (band.lower, -1.0)):
        if limit is not None:
            margins.append(sign * (values - limit) / scale)
    worst = np.max(np.vstack(margins), axis=0)
    return float(values[int(np.argmax(worst))])


def kkt_residual(driver: om.ScipyOptimizeDriver) -> tuple[float, float]:
    """First-order optimality residual at the driver's current design, in its scaled units.

    The objective gradient and the normals of the active constraints and design bounds (within
    :data:`ACTIVE_TOL`), from the analytic totals; multipliers μ ≥ 0 minimizing
    ``||∇f + Σ μ_i n_i||₂`` (``scipy.optimize.nnls``), with ``n_i`` pointing out of the
    feasible side. Returns that residual's infinity norm, absolute and over ``||∇f||∞``.
    """
    from scipy.optimize import nnls

    objectives, constraints = list(driver._objs), list(driver._cons)
    design_vars = list(driver._designvars)
    jacobian = driver._compute_totals(of=objectives + constraints, wrt=design_vars, return_format="array")
    values = driver.get_constraint_values()
    x = driver.get_design_var_values()
    rows_of, start = {}, 0
    for name in objectives + constraints:
        meta = driver._objs[name] if name in driver._objs else driver._cons[name]
        rows_of[name] = slice(start, start + meta["size"])
        start += meta["size"]

    def row(of: str) -> np.ndarray:
        return np.atleast_2d(jacobian[rows_of[of]])

    gradient = row(objectives[0])[0]
    normals = []
    for name in constraints:
        meta, value, rows = driver._cons[name], np.asarray(values[name]).ravel(), row(name)
        for index in range(rows.shape[0]):
            upper = _element(meta["upper"], index)
            lower = _element(meta["lower"], index)
            if upper < INF_BOUND and value[index] >= upper - ACTIVE_TOL:
                normals.append(rows[index])
            if lower > -INF_BOUND and value[index] <= lower + ACTIVE_TOL:
                normals.append(-rows[index])
    offset = 0
    for name in design_vars:
        meta, value = driver._designvars[name], np.asarray(x[name]).ravel()
        for index in range(value.size):
            unit = np.zeros(gradient.size)
            unit[offset + index] = 1.0
            if value[index] >= _element(meta["upper"], index) - ACTIVE_TOL:
                normals.append(unit)
            if value[index] <= _element(meta["lower"], index) + ACTIVE_TOL:
                normals.append(-unit)
        offset += value.size
    if normals:
        matrix = np.array(normals).T
        multipliers, _ = nnls(matrix, -gradient)
        residual = gradient + matrix @ multipliers
    else:
        residual = gradient
    absolute = float(np.max(np.abs(residual)))
    return absolute, absolute / max(float(np.max(np.abs(gradient))), 1e-300)


def _element(bound: Any, index: int) -> float:
    return float(bound[index]) if np.ndim(bound) else float(bound)
