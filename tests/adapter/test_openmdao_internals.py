"""One test per private OpenMDAO name (or message text) cdadt relies on, named after it.

``cdadt.adapter.openmdao_internals`` is the only module that touches these; when an OpenMDAO
release moves or changes one, the test named after it fails, on problems of a few variables
(seconds for the file).
"""

from __future__ import annotations

import warnings

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter import openmdao_internals as internals
from cdadt.adapter.openmdao_internals import AcceptEveryStep, ScipyDriverHooks


def paraboloid(driver: om.Driver, *, constrained: bool = False) -> om.Problem:
    """min (x - 3)² + (y + 1)² over x, y in [-10, 10]; optionally x + y <= 1."""
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("f", om.ExecComp("f = (x - 3)**2 + (y + 1)**2"), promotes=["*"])
    problem.model.add_subsystem("g", om.ExecComp("g = x + y"), promotes=["*"])
    problem.model.add_design_var("x", lower=-10.0, upper=10.0)
    problem.model.add_design_var("y", lower=-10.0, upper=10.0)
    problem.model.add_objective("f")
    if constrained:
        problem.model.add_constraint("g", upper=1.0)
    problem.driver = driver
    problem.setup()
    return problem


class Counting(ScipyDriverHooks):
    """Counts every hook OpenMDAO reaches through the private names."""

    def __init__(self, **kwargs):
        super().__init__(optimizer="SLSQP", tol=1e-9, disp=False, **kwargs)
        self.calls = {"solve_model": 0, "objective": 0, "gradient": 0, "recorder_metadata": 0}

    def solve_model(self):
        self.calls["solve_model"] += 1
        super().solve_model()

    def objective(self, x_new):
        self.calls["objective"] += 1
        return super().objective(x_new)

    def gradient(self, x_new):
        self.calls["gradient"] += 1
        return super().gradient(x_new)

    def recorder_metadata(self, case_name):
        self.calls["recorder_metadata"] += 1
        return super().recorder_metadata(case_name)


@pytest.fixture(scope="module")
def counted():
    driver = Counting()
    problem = paraboloid(driver)
    problem.run_driver()
    return problem, driver


def test_driver_run_solve_nonlinear_is_where_every_evaluation_solves_the_model(counted):
    problem, driver = counted
    # One solve per objective evaluation, plus the driver's run of the start.
    assert driver.calls["solve_model"] >= driver.calls["objective"] > 1
    assert problem.get_val("x").item() == pytest.approx(3.0, abs=1e-5)


def test_scipy_optimize_driver_objfunc_is_scipys_objective_callback(counted):
    _, driver = counted
    assert driver.calls["objective"] == driver.scipy_result.nfev


def test_scipy_optimize_driver_gradfunc_is_scipys_gradient_callback(counted):
    _, driver = counted
    assert driver.calls["gradient"] == driver.scipy_result.njev > 0


def test_scipy_optimize_driver_scipy_optimize_result_holds_the_message_and_iterations(counted):
    _, driver = counted
    assert driver.scipy_result.success and driver.scipy_result.nit >= 1
    assert "terminated successfully" in str(driver.scipy_result.message)


def test_driver_problem_is_the_problem_the_driver_runs(counted):
    problem, driver = counted
    assert internals.driver_problem(driver) is problem and driver.problem() is problem


def test_scipy_optimize_driver_con_cache_is_what_the_constraint_callbacks_read():
    class Infeasible(ScipyDriverHooks):
        def objective(self, x_new):
            value = super().objective(x_new)
            # Scaled values one beyond the limit at every point: SciPy can never satisfy it.
            self.answer_constraints({name: np.array([2.0]) for name in self.get_constraint_values()})
            return value

    told = Infeasible(optimizer="SLSQP", maxiter=20, disp=False)
    paraboloid(told, constrained=True).run_driver()
    honest = ScipyDriverHooks(optimizer="SLSQP", maxiter=20, disp=False)
    paraboloid(honest, constrained=True).run_driver()
    assert honest.scipy_result.success
    assert not told.scipy_result.success


def test_scipy_optimize_driver_exc_info_is_raised_once_scipy_stops():
    class Stopping(ScipyDriverHooks):
        def gradient(self, x_new):
            if not self.stopping:
                self.stop_after_scipy(RuntimeError("stopped by the gradient hook"))
            return np.zeros(len(x_new))

    with pytest.raises(RuntimeError, match="stopped by the gradient hook"):
        paraboloid(Stopping(optimizer="SLSQP", disp=False)).run_driver()


def test_driver_get_recorder_metadata_is_what_a_recorder_stores(tmp_path):
    class Marking(ScipyDriverHooks):
        def recorder_metadata(self, case_name):
            metadata = super().recorder_metadata(case_name)
            metadata["success"], metadata["msg"] = 0, "marked"
            return metadata

    driver = Marking(optimizer="SLSQP", disp=False)
    driver.add_recorder(om.SqliteRecorder(str(tmp_path / "marked.sql")))
    problem = paraboloid(driver)
    problem.run_driver()
    problem.cleanup()
    cases = om.CaseReader(str(tmp_path / "marked.sql")).get_cases("driver")
    assert cases and all(not case.success and case.msg == "marked" for case in cases)


class Arctan(om.ImplicitComponent):
    """R(x) = atan(x - 3): Newton converges from within about 1.4 of the root, diverges from further."""

    def setup(self):
        self.add_output("x", val=0.0, lower=-100.0, upper=100.0)
        self.declare_partials("x", "x")

    def apply_nonlinear(self, inputs, outputs, residuals):
        residuals["x"] = np.arctan(outputs["x"] - 3.0)

    def linearize(self, inputs, outputs, partials):
        partials["x", "x"] = 1.0 / (1.0 + (outputs["x"] - 3.0) ** 2)


def newton_problem(linesearch=None, maxiter=20) -> om.Problem:
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("root", Arctan(), promotes=["*"])
    newton = problem.model.nonlinear_solver = om.NewtonSolver(
        solve_subsystems=False, maxiter=maxiter, iprint=-1, err_on_non_converge=True
    )
    if linesearch is not None:
        newton.linesearch = linesearch
    problem.model.linear_solver = om.DirectSolver()
    problem.setup()
    return problem


def test_newton_solver_norm0_is_the_residual_norm_the_solve_started_from():
    problem = newton_problem(om.BoundsEnforceLS())
    problem.set_val("x", 2.0)  # within Newton's reach of the root, 3
    problem.run_model()
    assert internals.initial_residual_norm(problem.model.nonlinear_solver) == pytest.approx(np.pi / 4.0)
    assert internals.initial_residual_norm(object()) is None


class Wobbly(om.ImplicitComponent):
    """Newton on R = x^3 - 2x + 2 from 0 cycles 0 -> 1 -> 0: every other step raises the residual."""

    def setup(self):
        self.add_output("x", val=0.0, lower=-10.0, upper=10.0)
        self.declare_partials("x", "x")

    def apply_nonlinear(self, inputs, outputs, residuals):
        residuals["x"] = outputs["x"] ** 3 - 2.0 * outputs["x"] + 2.0

    def linearize(self, inputs, outputs, partials):
        partials["x", "x"] = 3.0 * outputs["x"] ** 2 - 2.0


def wobbly_problem(linesearch, maxiter: int, component: type[Wobbly] = Wobbly) -> om.Problem:
    """Newton with ``linesearch`` on ``component``, from x = 0, set up."""
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("wobbly", component(), promotes=["*"])
    newton = problem.model.nonlinear_solver = om.NewtonSolver(solve_subsystems=False, maxiter=maxiter, iprint=-1)
    newton.linesearch = linesearch
    problem.model.linear_solver = om.DirectSolver()
    problem.setup()
    return problem


def after_two_newton_steps(linesearch) -> float:
    problem = wobbly_problem(linesearch, maxiter=2)
    problem.run_model()
    return float(problem.get_val("x")[0])


def test_armijo_goldstein_ls_stopping_criteria_decides_which_steps_are_backtracked():
    # Armijo backtracks the step that raises the residual; with the test always passing, the
    # steps are BoundsEnforceLS's.
    accepted = after_two_newton_steps(AcceptEveryStep())
    assert accepted == after_two_newton_steps(om.BoundsEnforceLS())
    assert accepted != after_two_newton_steps(om.ArmijoGoldsteinLS())


class CountedWobbly(Wobbly):
    """:class:`Wobbly`, counting its residual evaluations."""

    evaluations = 0

    def apply_nonlinear(self, inputs, outputs, residuals):
        type(self).evaluations += 1
        super().apply_nonlinear(inputs, outputs, residuals)


def evaluations_in_search(linesearch) -> tuple[int, float]:
    """Residual evaluations inside the search of one Newton step by ``linesearch``, and x after it."""
    problem = wobbly_problem(linesearch, maxiter=1, component=CountedWobbly)
    search, counted = linesearch.solve, []

    def counted_search():
        before = CountedWobbly.evaluations
        search()
        counted.append(CountedWobbly.evaluations - before)

    linesearch.solve = counted_search
    problem.run_model()
    (evaluations,) = counted
    return evaluations, float(problem.get_val("x")[0])


def test_armijo_goldstein_ls_iter_initialize_evaluates_the_current_point_then_the_step():
    # OpenMDAO's searches evaluate where Newton has just evaluated, then at the step;
    # AcceptEveryStep only at the step, and it ends where BoundsEnforceLS does.
    assert evaluations_in_search(om.ArmijoGoldsteinLS())[0] == 2
    assert evaluations_in_search(om.BoundsEnforceLS()) == (2, 1.0)
    assert evaluations_in_search(AcceptEveryStep()) == (1, 1.0)


def test_bound_enforcement_warning_text_names_the_variable_and_side():
    problem = newton_problem(om.BoundsEnforceLS(print_bound_enforce=True))
    problem.set_val("x", 99.0)  # Newton's first step from here leaves [-100, 100]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(om.AnalysisError):
            problem.run_model()
    matches = [internals.BOUND_WARNING.match(str(w.message)) for w in caught]
    assert any(match and (match["name"], match["side"]) == ("root.x", "lower") for match in matches), [
        str(w.message) for w in caught
    ]


def test_newton_non_convergence_text_says_how_many_iterations():
    problem = newton_problem(om.BoundsEnforceLS(), maxiter=1)
    with pytest.raises(om.AnalysisError) as raised:
        problem.run_model()
    match = internals.NEWTON_LIMIT.search(str(raised.value))
    assert match is not None and match["iterations"] == "1"


def test_direct_solver_failure_text_of_a_singular_jacobian():
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("flat", om.ExecComp("y = 0 * x"), promotes=["*"])
    problem.model.add_subsystem("balance", om.BalanceComp("x", lhs_name="y", rhs_val=1.0), promotes=["*"])
    problem.model.nonlinear_solver = om.NewtonSolver(solve_subsystems=False, maxiter=2, iprint=-1)
    problem.model.linear_solver = om.DirectSolver()
    problem.setup()
    with pytest.raises(RuntimeError) as raised:
        problem.run_model()
    assert any(text in str(raised.value) for text in internals.LINEAR_SOLVER_FAILURES), str(raised.value)


def test_top_level_solver_note_is_the_warning_a_driver_issues_for_a_newton_model():
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("root", Arctan(), promotes=["*"])
    problem.model.add_subsystem("f", om.ExecComp("f = x**2"), promotes=["*"])
    problem.model.nonlinear_solver = om.NewtonSolver(solve_subsystems=False, iprint=-1)
    problem.model.linear_solver = om.DirectSolver()
    problem.model.add_design_var("x", lower=-10.0, upper=10.0)
    problem.model.add_objective("f")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        problem.setup()
        problem.final_setup()
    assert any(str(w.message).startswith(internals.TOP_LEVEL_SOLVER_NOTE) for w in caught)


def test_inf_bound_is_what_an_unbounded_constraint_side_holds():
    problem = paraboloid(om.ScipyOptimizeDriver(disp=False), constrained=True)
    problem.final_setup()
    (meta,) = problem.model.get_constraints().values()
    assert meta["lower"] <= -internals.INF_BOUND and meta["upper"] < internals.INF_BOUND
