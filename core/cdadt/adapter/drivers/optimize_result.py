"""What an optimization found: the reports of its design variables and constraints, and the KKT residual.

:class:`OptimizationResult` is what ``cdadt optimize --json`` prints; :func:`kkt_residual`
measures first-order optimality at the driver's design from the analytic totals, through
OpenMDAO's public metadata and ``compute_totals``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.drivers.backoff import Evaluation
from cdadt.adapter.drivers.optimize_problem import ACTIVE_TOL
from cdadt.adapter.openmdao_internals import INF_BOUND
from cdadt.adapter.solve.result import StudyResult
from cdadt.cases import Band

__all__ = ["ConstraintReport", "DesignReport", "OptimizationResult", "critical_value", "kkt_residual"]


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


def critical_value(values: np.ndarray, band: Band) -> float:
    """Return the value at the node closest to (or furthest beyond) a limit, on the constraint's scale."""
    limits = [limit for limit in (band.lower, band.upper) if limit is not None]
    scale = max(max(abs(limit) for limit in limits), 1e-12)  # the constraint's ref, as the optimizer sees it
    margins = []
    for limit, sign in ((band.upper, 1.0), (band.lower, -1.0)):
        if limit is not None:
            margins.append(sign * (values - limit) / scale)
    worst = np.max(np.vstack(margins), axis=0)
    return float(values[int(np.argmax(worst))])


def kkt_residual(problem: om.Problem) -> tuple[float, float]:
    """First-order optimality residual at ``problem``'s current design, in its driver's scaled units.

    The objective gradient and the normals of the active constraints and design bounds (within
    :data:`ACTIVE_TOL`), from the analytic totals; multipliers μ ≥ 0 minimizing
    ``||∇f + Σ μ_i n_i||₂`` (``scipy.optimize.nnls``), with ``n_i`` pointing out of the
    feasible side. Returns that residual's infinity norm, absolute and over ``||∇f||∞``.
    """
    from scipy.optimize import nnls

    driver, model = problem.driver, problem.model
    objective_meta, constraint_meta = model.get_objectives(), model.get_constraints()
    designvar_meta = model.get_design_vars()
    objectives, constraints, design_vars = list(objective_meta), list(constraint_meta), list(designvar_meta)
    jacobian = problem.compute_totals(
        of=objectives + constraints, wrt=design_vars, return_format="array", driver_scaling=True
    )
    values = driver.get_constraint_values()
    x = driver.get_design_var_values()
    rows_of, start = {}, 0
    for name in objectives + constraints:
        meta = objective_meta[name] if name in objective_meta else constraint_meta[name]
        rows_of[name] = slice(start, start + meta["size"])
        start += meta["size"]

    def row(of: str) -> np.ndarray:
        return np.atleast_2d(jacobian[rows_of[of]])

    gradient = row(objectives[0])[0]
    normals = []
    for name in constraints:
        meta, value, rows = constraint_meta[name], np.asarray(values[name]).ravel(), row(name)
        for index in range(rows.shape[0]):
            upper = _element(meta["upper"], index)
            lower = _element(meta["lower"], index)
            if upper < INF_BOUND and value[index] >= upper - ACTIVE_TOL:
                normals.append(rows[index])
            if lower > -INF_BOUND and value[index] <= lower + ACTIVE_TOL:
                normals.append(-rows[index])
    offset = 0
    for name in design_vars:
        meta, value = designvar_meta[name], np.asarray(x[name]).ravel()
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
