"""A SciPy driver that backs off from designs where the mission fails.

OpenMDAO's ``ScipyOptimizeDriver`` stores an exception raised inside an evaluation, returns 0
to SciPy and re-raises it once SciPy stops, so SciPy never learns that the point failed and
cannot back off. :class:`BackOffScipyDriver` catches the failures a design can cause — the
mission's Newton solver not converging (``AnalysisError``, including a loads model refusing the
geometry, which the loads component raises as one) and a singular or NaN mission Jacobian — and
answers SciPy with the last converged point made worse: the objective one objective reference
higher and every constraint one reference beyond its limit. SLSQP's line search then shrinks its
step (by up to ten times per failure) and tries again; trust-constr shrinks its trust region.
Before the next evaluation the mission's state is restored to the last converged one, so Newton
starts from a solution and not from the diverged iterate. If SciPy nevertheless accepts a failed
point (asks for its gradient), the run stops with :class:`FailedDesignError` naming that design.
The record marks failed iterates (``case.success`` 0, ``case.msg`` the reason).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.openmdao_internals import INF_BOUND, LINEAR_SOLVER_FAILURES, ScipyDriverHooks
from cdadt.adapter.solve.continuation import MissionState, capture_state, restore_state

__all__ = ["FAILURE_MARGIN", "BackOffScipyDriver", "Evaluation", "FailedDesignError"]

FAILURE_MARGIN = 1.0
"""How much worse than the last converged point a failed evaluation is reported, in scaled units."""


class FailedDesignError(RuntimeError):
    """The optimizer could not recover from a design where the mission fails.

    Attributes
    ----------
    design : dict
        Design variable -> value (in its band's units) where it failed.
    reason : str
        Why the evaluation failed.
    """

    def __init__(self, design: Mapping[str, float], reason: str) -> None:
        self.design = dict(design)
        self.reason = reason
        where = ", ".join(f"{name} = {value:.6g}" for name, value in self.design.items())
        super().__init__(f"the optimizer could not back off from a failed design ({where}): {reason}")


@dataclass(frozen=True)
class Evaluation:
    """One evaluation of the mission by the driver (what OpenMDAO records as a driver iteration).

    Attributes
    ----------
    number : int
        0 for the start, then 1, 2, ...
    iteration : int
        Gradient evaluations so far: the optimizer's major iteration.
    design : Mapping[str, float]
        Design variable -> value, in its band's units.
    objective : float
        In the objective's units; NaN when the evaluation failed.
    worst_violation : float
        Largest constraint violation relative to its limit (0 when feasible); NaN when failed.
    worst_constraint : str or None
        Which constraint that is.
    failure : str or None
        Why the evaluation failed, if it did.
    """

    number: int
    iteration: int
    design: Mapping[str, float]
    objective: float
    worst_violation: float
    worst_constraint: str | None
    failure: str | None = None


class BackOffScipyDriver(ScipyDriverHooks):
    """OpenMDAO's ``ScipyOptimizeDriver`` that lets SciPy back off from a failed evaluation.

    See the module docstring for what a failed evaluation is and what SciPy is told. The driver
    also keeps every evaluation (:attr:`evaluations`) and counts gradient evaluations.

    Attributes
    ----------
    evaluations : list of Evaluation
        Every mission evaluation, the start first.
    gradient_evaluations : int
        Total-derivative evaluations (one per major iteration).
    on_evaluation : callable or None
        Called with each :class:`Evaluation` as it completes.
    limits : dict
        Constraint path -> (lower, upper) in the constraint's declared units, for the
        violations :class:`Evaluation` reports; set by whoever adds the constraints.
    initial_constraints : dict
        Constraint path -> its values at the start, in the declared units.
    labels : dict
        Constraint path -> the name progress reports it by (default: the path).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.evaluations: list[Evaluation] = []
        self.gradient_evaluations = 0
        self.on_evaluation: Callable[[Evaluation], None] | None = None
        self.limits: dict[str, tuple[float | None, float | None]] = {}
        self.initial_constraints: dict[str, np.ndarray] = {}
        self.labels: dict[str, str] = {}
        self._failure: str | None = None
        self._good: tuple[MissionState, float] | None = None

    def run(self) -> bool:
        """Run the optimization; return True if it failed (as the base class does)."""
        self.evaluations = []
        self.gradient_evaluations = 0
        self._failure = None
        self._good = None
        return super().run()

    def solve_model(self) -> None:
        """Solve the mission; turn the failures a design can cause into a flag, not an error."""
        self._failure = None
        try:
            super().solve_model()
        except om.AnalysisError as exc:
            self._failure = f"the mission did not converge: {exc}"
        except RuntimeError as exc:
            if not any(text in str(exc) for text in LINEAR_SOLVER_FAILURES):
                raise
            self._failure = f"the mission's Jacobian cannot be solved: {exc}"
        if self._failure is None:
            values = [*self.get_objective_values().values(), *self.get_constraint_values().values()]
            if not all(np.all(np.isfinite(value)) for value in values):
                self._failure = "the mission converged to non-finite values"
        if self._failure is not None and self._good is None:
            raise FailedDesignError(self.design(), f"the starting design fails: {self._failure}")
        if self._failure is None:
            objective = float(next(iter(self.get_objective_values().values())).item())
            self._good = (capture_state(self.problem()), objective)
        self._report()

    def objective(self, x_new: np.ndarray) -> float:
        """Evaluate the design; answer a failed one as worse than the last converged point."""
        if self._failure is not None and self._good is not None:
            # Newton starts from the last converged mission, not from the diverged iterate; the
            # design variables restored with it are set to x_new next.
            restore_state(self.problem(), self._good[0])
        value = super().objective(x_new)
        if self._failure is None or self.stopping or self._good is None:
            return value
        self.answer_constraints(self._infeasible_constraints())
        good = self._good[1]
        return good + FAILURE_MARGIN * max(1.0, abs(good))

    def gradient(self, x_new: np.ndarray) -> np.ndarray:
        """Return the gradient; at a failed point SciPy accepted, stop the run naming the design."""
        if self._failure is not None:
            # SciPy accepted a point it was told is worse and infeasible: it cannot recover.
            self.stop_after_scipy(FailedDesignError(self.design(), self._failure))
            return np.zeros(len(x_new))
        self.gradient_evaluations += 1
        return super().gradient(x_new)

    def recorder_metadata(self, case_name: str) -> dict[str, Any]:
        """Mark a failed iterate in the record: ``success`` 0 and why, as ``msg``."""
        metadata = super().recorder_metadata(case_name)
        if self._failure is not None:
            metadata["success"] = 0
            metadata["msg"] = self._failure
        return metadata

    def _infeasible_constraints(self) -> dict[str, np.ndarray]:
        """Scaled constraint values one reference beyond every limit."""
        values = {}
        for name, meta in self.problem().model.get_constraints().items():
            upper, lower = np.asarray(meta["upper"], dtype=float), np.asarray(meta["lower"], dtype=float)
            if meta["equals"] is not None:
                value = np.asarray(meta["equals"], dtype=float) + FAILURE_MARGIN
            elif np.all(upper < INF_BOUND):
                value = upper + FAILURE_MARGIN
            else:
                value = lower - FAILURE_MARGIN
            values[name] = np.array(np.broadcast_to(value, (meta["size"],)), dtype=float)
        return values

    def design(self) -> dict[str, float]:
        """Return the current design: design variable -> value, in its band's units."""
        values = self.get_design_var_values(driver_scaling=False)
        return {name: float(np.asarray(value).item()) for name, value in values.items()}

    def _report(self) -> None:
        if self._failure is None:
            objective = float(next(iter(self.get_objective_values(driver_scaling=False).values())).item())
            constraints = self.get_constraint_values(driver_scaling=False)
            worst, which = _worst_violation(constraints, self.limits)
            which = self.labels.get(which, which) if which is not None else None
            if not self.evaluations:
                self.initial_constraints = {name: np.array(value) for name, value in constraints.items()}
        else:
            objective, worst, which = math.nan, math.nan, None
        evaluation = Evaluation(
            number=len(self.evaluations),
            iteration=self.gradient_evaluations,
            design=self.design(),
            objective=objective,
            worst_violation=worst,
            worst_constraint=which,
            failure=self._failure,
        )
        self.evaluations.append(evaluation)
        if self.on_evaluation is not None:
            self.on_evaluation(evaluation)


def _worst_violation(
    values: Mapping[str, np.ndarray], limits: Mapping[str, tuple[float | None, float | None]]
) -> tuple[float, str | None]:
    worst, which = 0.0, None
    for name, (lower, upper) in limits.items():
        value = np.asarray(values[name], dtype=float)
        for limit, excess in ((upper, value - (upper or 0.0)), (lower, (lower or 0.0) - value)):
            if limit is None:
                continue
            violation = float(np.max(excess)) / max(abs(limit), 1e-12)
            if violation > worst:
                worst, which = violation, name
    return worst, which
