"""``b738_wing`` optimized on the full mission: parity with OpenConcept, gradients, KKT, back-off, CLI.

The shipped problem (block fuel over S_ref, AR, sweep and taper; TOFL, span and throttle
constraints; SLSQP) converges in ~6 iterations with ``parabolic_polar`` at 11 nodes. The same
problem built by hand on OpenConcept's own ``B738SizingMissionAnalysis`` (``PolarDrag``) with
OpenMDAO's plain ``ScipyOptimizeDriver`` must reach the same optimum to 1e-6. The driver's
first gradient is compared with central differences of re-converged missions for both shipped
models, and the back-off from a refused design is shown, on missions of 3 nodes per phase (the
derivatives and the mechanics are those of 11, at a fraction of the cost).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter.drivers.optimize import OptimizationStudy
from cdadt.adapter.mission.analysis import BLOCK_FUEL, TOFL
from cdadt.cases import load_case, optimize_case_path
from cdadt.models import LoadsError
from cdadt.provenance import build_provenance
from cdadt_polar import PolarLoads

pytestmark = pytest.mark.slow

PARITY_RTOL = 1e-6
GRADIENT_RTOL = 1e-5
KKT_RTOL = 1e-2
SMALL = "mission.num_nodes=3"
"""For the derivative and back-off tests: the mission's every derivative, at a fraction of the cost."""


def wing_case(*settings: str, model: str | None = None):
    return load_case(optimize_case_path(), model=model, settings=list(settings))


@pytest.fixture(scope="module")
def record(tmp_path_factory):
    return tmp_path_factory.mktemp("optimize") / "b738_wing.sql"


@pytest.fixture(scope="module")
def polar(record):
    evaluations = []
    case = wing_case()
    provenance = build_provenance(case, command=["optimize", "--record", str(record)])
    study = OptimizationStudy(case, on_evaluation=evaluations.append, record=record, provenance=provenance)
    result = study.optimize()
    return study, result, evaluations


# ------------------------------------------------------------------ OpenConcept's own problem


def openconcept_optimum(case):
    """The same problem on OpenConcept's B738SizingMissionAnalysis, with the plain ScipyOptimizeDriver."""
    from openconcept.examples.B738_sizing import B738SizingMissionAnalysis, set_mission_profile

    from cdadt.adapter.mission.engine_surrogate import install_engine_deck

    install_engine_deck()  # OpenConcept flies cdadt's shipped CFM56 deck too: the same engine

    settings = case.optimize
    previous = os.environ.get("OPENMDAO_REPORTS")
    os.environ["OPENMDAO_REPORTS"] = "0"
    try:
        problem = om.Problem(reports=False)
        problem.model = B738SizingMissionAnalysis(num_nodes=case.mission.num_nodes)
        newton = problem.model.nonlinear_solver = om.NewtonSolver(iprint=-1, solve_subsystems=True)
        newton.options.update({"maxiter": 20, "atol": 1e-9, "rtol": 1e-9})
        newton.linesearch = om.BoundsEnforceLS(print_bound_enforce=False)
        problem.model.linear_solver = om.DirectSolver()
        problem.model.add_subsystem(
            "span",
            om.ExecComp("b = (S * AR)**0.5", S={"units": "m**2"}, b={"units": "m"}),
            promotes_inputs=[("S", "ac|geom|wing|S_ref"), ("AR", "ac|geom|wing|AR")],
        )
        units = {"ac|geom|wing|S_ref": "m**2", "ac|geom|wing|c4sweep": "deg"}
        for name, band in settings.design.items():
            problem.model.add_design_var(
                name, lower=band.lower, upper=band.upper, ref0=band.lower, ref=band.upper, units=units.get(name)
            )
        problem.model.add_objective(BLOCK_FUEL, ref=settings.driver.objective_ref, units="kg")
        paths = {"tofl": (TOFL, "m"), "span": ("span.b", "m")}
        for name, band in settings.constraints.items():
            path, unit = paths.get(name, (f"mission.{name.removesuffix('_throttle')}.throttle", None))
            ref = max(abs(limit) for limit in (band.lower, band.upper) if limit is not None)
            problem.model.add_constraint(path, lower=band.lower, upper=band.upper, ref=ref, units=unit)
        problem.driver = om.ScipyOptimizeDriver(
            optimizer=settings.driver.optimizer, maxiter=settings.driver.maxiter, tol=settings.driver.tol, disp=False
        )
        problem.setup()
        with contextlib.redirect_stdout(io.StringIO()):
            set_mission_profile(problem)
            problem.run_model()  # set_mission_profile changes the descent after its last solve
            outcome = problem.run_driver()
    finally:
        if previous is None:
            del os.environ["OPENMDAO_REPORTS"]
        else:
            os.environ["OPENMDAO_REPORTS"] = previous
    assert outcome.success
    design = {name: float(problem.get_val(name, units=units.get(name)).item()) for name in settings.design}
    return design, float(problem.get_val(BLOCK_FUEL, units="kg").item())


def test_polar_optimum_converges_with_the_expected_active_set(polar):
    _, result, evaluations = polar
    assert result.success, result.message
    assert result.failed_evaluations == 0
    assert result.mission_evaluations == len(evaluations) == len(result.evaluations)
    assert result.gradient_evaluations >= result.iterations > 1
    assert result.objective_change < -0.05  # a better wing for the same mission burns less
    # Span is the binding limit: AR at its upper bound, S_ref sized by the 36 m span.
    assert result.design["ac|geom|wing|AR"].active == "upper"
    assert result.constraints["span"].active
    assert result.constraints["span"].final == pytest.approx(36.0, rel=1e-5)
    assert result.optimum.block_fuel_kg == pytest.approx(result.objective_final)
    for name, report in result.constraints.items():
        assert report.upper is None or report.final <= report.upper * (1.0 + 1e-6), name
        assert report.lower is None or report.final >= report.lower * (1.0 - 1e-6), name


def test_parity_with_the_same_problem_on_openconcepts_own_b738_model(polar):
    _, result, _ = polar
    design, objective = openconcept_optimum(wing_case())
    assert result.objective_final == pytest.approx(objective, rel=PARITY_RTOL, abs=0.0)
    for name, value in design.items():
        assert result.design[name].final == pytest.approx(value, rel=PARITY_RTOL, abs=0.0), name


def test_kkt_residual_at_the_optimum_is_small(polar):
    _, result, _ = polar
    assert result.kkt_relative < KKT_RTOL


def test_kkt_residual_is_large_away_from_the_optimum(polar):
    # The measure can fail: at the start nothing is active and the gradient is far from zero.
    from cdadt.adapter.drivers.optimize import kkt_residual

    study, _, _ = polar
    study.problem.set_val("ac|geom|wing|AR", 9.45)
    study.problem.set_val("ac|geom|wing|S_ref", 124.6, units="m**2")
    study.problem.set_val("ac|geom|wing|c4sweep", 25.0, units="deg")
    study.problem.run_model()
    _, relative = kkt_residual(study.problem)
    assert relative > 0.5


def test_record_holds_every_iterate_readable_with_case_reader(polar, record):
    _, result, _ = polar
    reader = om.CaseReader(str(record))
    cases = reader.get_cases("driver")
    assert len(cases) == result.mission_evaluations
    final = cases[-1]
    assert final.success
    assert final.get_design_vars(scaled=False)["ac|geom|wing|AR"] == pytest.approx(12.0)
    assert final.get_objectives(scaled=False)[BLOCK_FUEL] == pytest.approx(result.objective_final)
    assert "wing_span.span" in final.get_constraints()
    provenance = reader.list_model_options(out_stream=None)["root"]["provenance"]
    assert provenance["command"] == f"cdadt optimize --record {record}" and provenance["case_hash"].startswith("sha")


def test_plot_draws_history_and_planforms(polar, tmp_path):
    from cdadt.adapter.plots.optimization import planform_outline, plot_optimization

    _, result, _ = polar
    path = plot_optimization(result, tmp_path / "optimum.png")
    assert path.stat().st_size > 20_000
    y, _ = planform_outline(result.planforms["final"])
    assert np.ptp(y) == pytest.approx(36.0, rel=1e-5)  # to scale: the outline spans the wing


# ------------------------------------------------------------------ derivatives


@pytest.mark.parametrize("model", ["parabolic_polar", "vortex_lattice"])
def test_first_gradient_matches_central_differences_of_the_converged_mission(model, fd_error):
    study = OptimizationStudy(wing_case(SMALL, model=model))
    assert study.run().converged
    data = study.problem.check_totals(method="fd", form="central", step=1e-5, step_calc="rel", out_stream=None)
    assert {wrt for _, wrt in data} == set(study.settings.design)
    worst = {}
    for (of, wrt), entry in data.items():
        analytic, fd = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"], entry["J_fd"]
        if np.max(np.abs(fd)) < 1e-10:  # no dependence (span on sweep): the analytic one must be zero too
            assert np.max(np.abs(analytic)) < 1e-10, (of, wrt)
            continue
        step = 1e-5 * float(np.max(np.abs(study.problem.get_val(wrt))))
        # The entry's largest derivative sets the scale (a throttle vector holds near-zero entries).
        worst[of, wrt] = fd_error(
            analytic, fd, study.problem.get_val(of), step, GRADIENT_RTOL, scale=np.max(np.abs(fd))
        )
    assert max(worst.values()) <= GRADIENT_RTOL, max(worst.items(), key=lambda item: item[1])
    if hasattr(study.workspace, "close"):
        study.workspace.close()


# ------------------------------------------------------------------ failed evaluations


class RefusingPolar(PolarLoads):
    """The polar, refusing the wing SLSQP's first step reaches (as a model refuses a geometry)."""

    model_name = "refusing_polar"

    @classmethod
    def build(cls, *, planform, **kwargs):
        if planform.aspect_ratio > 10.6 and planform.area > 119.0:
            raise LoadsError(f"refuses AR {planform.aspect_ratio:g} at S {planform.area:g} m**2")
        return super().build(planform=planform, **kwargs)


@pytest.fixture(scope="module")
def small_polar():
    return OptimizationStudy(wing_case(SMALL)).optimize()


def test_a_failed_evaluation_is_backed_off_from_and_recorded(small_polar, tmp_path):
    # OpenMDAO's own ScipyOptimizeDriver re-raises the model's refusal after SciPy stops (the run
    # dies); the back-off driver turns it into a point SLSQP retreats from, and still converges
    # to the optimum of the polar it stands for.
    reference = small_polar
    assert reference.success and reference.failed_evaluations == 0
    path = tmp_path / "refusing.sql"
    study = OptimizationStudy(wing_case(SMALL), model=RefusingPolar, record=path)
    result = study.optimize()
    assert result.failed_evaluations >= 1
    failed = [e for e in result.evaluations if e.failure is not None]
    assert "refuses AR" in failed[0].failure
    assert result.success, result.message
    assert result.objective_final == pytest.approx(reference.objective_final, rel=1e-6)
    cases = om.CaseReader(str(path)).get_cases("driver")
    assert len(cases) == result.mission_evaluations
    assert [case.success for case in cases].count(0) == result.failed_evaluations
    assert "refuses AR" in next(case.msg for case in cases if not case.success)


# ------------------------------------------------------------------ the command


def cdadt(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "cdadt", "optimize", *args], capture_output=True, text=True, cwd=cwd, timeout=900
    )


def test_cli_exits_4_when_the_optimizer_stops_short_and_json_is_one_object(tmp_path):
    completed = cdadt("--json", "--set", "optimize.driver.maxiter=1", "--set", SMALL, cwd=tmp_path)
    assert completed.returncode == 4, completed.stderr
    result = json.loads(completed.stdout)
    assert result["success"] is False and "Iteration limit" in result["message"]
    for key in ("model", "iterations", "mission_evaluations", "gradient_evaluations", "objective", "design"):
        assert key in result
    assert set(result["objective"]) >= {"name", "units", "initial", "final"}
    assert set(result["design"]["ac|geom|wing|AR"]) == {"initial", "final", "lower", "upper", "units", "active"}
    assert result["optimum"]["model"] == "parabolic_polar"
    assert "cdadt: evaluation   1  iteration   0  block_fuel" in completed.stderr
    assert "the optimizer did not converge" in completed.stderr
    assert not (tmp_path / "reports").exists()


def test_cli_exits_3_when_the_baseline_does_not_converge(cdadt_main):
    completed = cdadt_main("optimize", "--set", "solver.maxiter=2")
    assert completed.returncode == 3
    assert "cdadt: the starting design: the mission did not converge" in completed.stderr
    assert "evaluation" not in completed.stderr


def test_a_buildup_is_optimized_by_the_driver_of_its_own_problem(tmp_path):
    # The base model flown to start a buildup is a problem of its own: it must get no driver,
    # design variables or recorder, else the study holds the driver of a problem that never runs.
    record = tmp_path / "buildup.db"
    study = OptimizationStudy(
        wing_case(SMALL, "optimize.driver.maxiter=2", model="parabolic_polar+viscous_lift"), record=record
    )
    result = study.optimize()
    assert study.driver is study.problem.driver
    assert result.iterations >= 1 and result.mission_evaluations >= 2
    cases = om.CaseReader(str(record)).get_cases("driver", recurse=False)
    assert len(cases) == result.mission_evaluations


def test_a_further_configure_step_and_another_study_class_reach_the_problem_the_driver_runs():
    from cdadt.adapter.solve.study import Study

    built, configured = [], []

    class CountingStudy(Study):
        def build_problem(self, model, workspace):
            built.append(model.model_name)
            return super().build_problem(model, workspace)

    def finite_difference_totals(problem):
        configured.append(problem.driver)  # the optimization's own configuration is in place
        problem.model.approx_totals(method="fd")

    case = load_case(optimize_case_path(), model="parabolic_polar", settings=["mission.num_nodes=3"])
    optimization = OptimizationStudy(case, configure=finite_difference_totals, study=CountingStudy)
    problem = optimization.study.setup()
    assert isinstance(optimization.study, CountingStudy) and built == ["parabolic_polar"]
    assert configured == [optimization.driver] and problem.driver is optimization.driver
