"""Every private OpenMDAO name cdadt relies on, and every OpenMDAO message text it reads, in one place.

Public API is used wherever it serves (problem and driver values, the design-variable and
response metadata, total derivatives, the mission's outputs). What it does not offer is here,
each with a test of its own in ``tests/adapter/test_openmdao_internals.py`` named after it, so
that an OpenMDAO release that moves or changes one fails that test by name:

========================================  ===================================================
private name or text                      what cdadt needs it for
========================================  ===================================================
``Driver._run_solve_nonlinear``           the one place a driver solves the model: the
                                          back-off driver turns a failed solve into a flag
``ScipyOptimizeDriver._objfunc``          SciPy's objective callback: answer a failed point
``ScipyOptimizeDriver._gradfunc``         SciPy's gradient callback: stop at an accepted
                                          failed point
``ScipyOptimizeDriver._con_cache``        the constraint values SciPy's constraint callbacks
                                          read after the objective's
``ScipyOptimizeDriver._exc_info``         the error the driver re-raises once SciPy stops
``_scipy_optimize_result``                ``ScipyOptimizeDriver``'s copy of SciPy's
                                          ``OptimizeResult``: its message and iteration
                                          count (``run_driver()``'s result has neither)
``Driver._get_recorder_metadata``         mark a failed iterate in the record
``Driver._problem``                       the problem a driver runs (a weak reference)
``NewtonSolver._norm0``                   the residual norm a failed solve started from
``ArmijoGoldsteinLS._stopping_criteria``  accept every step that evaluates
``ArmijoGoldsteinLS._iter_initialize``    a search's start, which first evaluates the
and ``_run_apply``                        residuals where Newton has just evaluated them:
                                          that evaluation is skipped
bound-enforcement warning text            which variable a line search pulled back to a bound
Newton's non-convergence text             how many iterations a failed solve took
``DirectSolver``'s failure texts          a singular or NaN mission Jacobian
the "top level group has a nonlinear      a note every optimization of a Newton-solved model
solver" warning text                      would print
========================================  ===================================================

To try a new OpenMDAO release: install it in a fresh environment, run
``pytest tests/adapter/test_openmdao_internals.py`` (seconds) and then the slow tests of the
optimization and the diagnosis; widen the bound in ``pyproject.toml`` when they pass.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.core.constants import INF_BOUND

__all__ = [
    "BOUND_WARNING",
    "INF_BOUND",
    "LINEAR_SOLVER_FAILURES",
    "NEWTON_LIMIT",
    "TOP_LEVEL_SOLVER_NOTE",
    "AcceptEveryStep",
    "ScipyDriverHooks",
    "driver_problem",
    "initial_residual_norm",
]

BOUND_WARNING = re.compile(r"^'(?P<name>[^']+)' exceeds (?P<side>upper|lower) bounds")
"""A line search's ``print_bound_enforce`` warning: the variable it pulled back, and the side."""

NEWTON_LIMIT = re.compile(r"failed to converge in (?P<iterations>\d+) iterations")
"""The ``AnalysisError`` of a Newton solve that ran out of iterations, and how many it took."""

LINEAR_SOLVER_FAILURES = ("Singular entry found", "is not full rank", "NaN entries found")
"""What ``DirectSolver``'s errors say when the Jacobian cannot be factorized."""

TOP_LEVEL_SOLVER_NOTE = "The top level group has a nonlinear solver"
"""The start of the warning OpenMDAO issues when a driver runs a model with its own nonlinear solver."""


def driver_problem(driver: om.Driver) -> om.Problem:
    """Return the problem ``driver`` runs (``Driver._problem``, a weak reference)."""
    return driver._problem()


def initial_residual_norm(solver: Any) -> float | None:
    """Return the residual norm the last solve of ``solver`` started from, if it is a finite number.

    ``NewtonSolver._norm0``; ``None`` when the solver keeps none (another solver, or no solve yet).
    """
    norm = getattr(solver, "_norm0", None)
    return float(norm) if isinstance(norm, int | float | np.floating) and np.isfinite(norm) else None


class AcceptEveryStep(om.ArmijoGoldsteinLS):
    """``ArmijoGoldsteinLS`` whose sufficient-decrease test always passes.

    Only a failed evaluation (the ``AnalysisError`` retry of the base class) then continues the
    search: every step that evaluates is accepted, as ``BoundsEnforceLS`` would accept it.

    A search of the base class starts by evaluating the model's residuals at the current point,
    for the decrease test's reference norm. As a ``NewtonSolver``'s line search (its only use
    here), Newton evaluated them there just before, and its linearization and linear solve in
    between change neither the outputs nor the residuals, so that evaluation is skipped (on the
    B738 mission it was one of the three whole-model evaluations of every Newton iteration): the
    norm is read from the residuals as they are.
    """

    _residuals_current = False

    def _iter_initialize(self) -> float:
        self._residuals_current = True
        try:
            return super()._iter_initialize()
        finally:
            self._residuals_current = False

    def _run_apply(self) -> None:
        if self._residuals_current:
            self._residuals_current = False  # only the first: the step's point is evaluated
            return
        super()._run_apply()

    def _stopping_criteria(self, fval: float, method: str) -> bool:
        return True


class ScipyDriverHooks(om.ScipyOptimizeDriver):
    """``ScipyOptimizeDriver`` with the private steps of an evaluation as public hooks.

    Override :meth:`solve_model`, :meth:`objective`, :meth:`gradient` and
    :meth:`recorder_metadata` (each calls OpenMDAO's own by default), and answer SciPy through
    :meth:`answer_constraints` and :meth:`stop_after_scipy`.
    """

    # The private methods OpenMDAO calls, each handed to its hook.
    def _run_solve_nonlinear(self) -> None:
        self.solve_model()

    def _objfunc(self, x_new: np.ndarray) -> float:
        return self.objective(x_new)

    def _gradfunc(self, x_new: np.ndarray) -> np.ndarray:
        return self.gradient(x_new)

    def _get_recorder_metadata(self, case_name: str) -> dict[str, Any]:
        return self.recorder_metadata(case_name)

    # The hooks.
    def solve_model(self) -> None:
        """Solve the model once for the current design (OpenMDAO's own, by default)."""
        super()._run_solve_nonlinear()

    def objective(self, x_new: np.ndarray) -> float:
        """SciPy's objective callback: set the design, solve, return the objective."""
        return super()._objfunc(x_new)

    def gradient(self, x_new: np.ndarray) -> np.ndarray:
        """SciPy's gradient callback: return the objective's gradient at ``x_new``."""
        return super()._gradfunc(x_new)

    def recorder_metadata(self, case_name: str) -> dict[str, Any]:
        """Return the metadata a recorder stores with the current iteration."""
        return super()._get_recorder_metadata(case_name)

    # What SciPy is told.
    def answer_constraints(self, values: dict[str, np.ndarray]) -> None:
        """Make ``values`` (scaled) what SciPy's constraint callbacks read for this evaluation."""
        self._con_cache = values

    @property
    def stopping(self) -> bool:
        """Whether an error is held to be raised once SciPy stops."""
        return self._exc_info is not None

    def stop_after_scipy(self, error: BaseException) -> None:
        """Hold ``error`` to be raised once SciPy stops (SciPy cannot be stopped from a callback)."""
        try:
            raise error
        except BaseException:
            self._exc_info = sys.exc_info()

    @property
    def scipy_result(self) -> Any:
        """SciPy's ``OptimizeResult`` of the last run, or ``None`` before one finished."""
        return getattr(self, "_scipy_optimize_result", None)

    def problem(self) -> om.Problem:
        """Return the problem this driver runs."""
        return driver_problem(self)
