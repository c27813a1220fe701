"""Why a solve failed: the line search and the diagnosis on tiny problems.

The mission-length checks (the B738 at e = 0.55 and with a 110 m² wing) are at the end, marked
slow, at 3 nodes per phase: they check diagnoses and a start strategy, not published numbers.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter.solve.diagnosis import BoundWatch, diagnose
from cdadt.adapter.solve.linesearch import BacktrackOnAnalysisError

THREE_NODES = "mission.num_nodes=3"


@pytest.fixture(autouse=True)
def _working_directory(tmp_path, monkeypatch):
    """Run each test in its own directory: OpenMDAO writes the ExecComps' colorings to ``<problem>_out`` there."""
    monkeypatch.chdir(tmp_path)


class Arctan(om.ImplicitComponent):
    """R(x) = atan(x - 3): Newton from 0 overshoots to 12.5, where the guard refuses."""

    def setup(self):
        self.add_output("x", val=0.0)
        self.declare_partials("x", "x")

    def apply_nonlinear(self, inputs, outputs, residuals):
        residuals["x"] = np.arctan(outputs["x"] - 3.0)

    def linearize(self, inputs, outputs, partials):
        partials["x", "x"] = 1.0 / (1.0 + (outputs["x"] - 3.0) ** 2)


class Guard(om.ExplicitComponent):
    """Refuses x > 5, as a loads model refuses a state outside its range."""

    def setup(self):
        self.add_input("x", val=0.0)
        self.add_output("y", val=0.0)
        self.declare_partials("y", "x", val=1.0)

    def compute(self, inputs, outputs):
        if inputs["x"][0] > 5.0:
            raise om.AnalysisError(f"guard: x = {inputs['x'][0]:.3g} is outside [.., 5]")
        outputs["y"] = inputs["x"]


def guarded_problem(linesearch, maxiter=20):
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("root", Arctan(), promotes=["*"])
    problem.model.add_subsystem("guard", Guard(), promotes=["*"])
    newton = problem.model.nonlinear_solver = om.NewtonSolver(
        solve_subsystems=False, maxiter=maxiter, iprint=-1, err_on_non_converge=True
    )
    newton.linesearch = linesearch
    problem.model.linear_solver = om.DirectSolver()
    problem.setup()
    return problem


def test_line_search_backs_off_from_an_analysis_error():
    # Fails before the fix: BoundsEnforceLS lets the guard's refusal end the solve.
    with pytest.raises(om.AnalysisError, match="guard: x = 12.5"):
        guarded_problem(om.BoundsEnforceLS()).run_model()
    problem = guarded_problem(BacktrackOnAnalysisError())
    problem.run_model()
    assert problem.get_val("x")[0] == pytest.approx(3.0, abs=1e-9)


def test_line_search_gives_up_after_its_retries():
    problem = guarded_problem(BacktrackOnAnalysisError(maxiter=1))
    with pytest.raises(om.AnalysisError, match="guard"):
        problem.run_model()


class Wobbly(om.ImplicitComponent):
    """Newton on R = x^3 - 2x + 2 from 0 cycles 0 -> 1 -> 0: every other step raises the residual."""

    def setup(self):
        self.add_output("x", val=0.0, lower=-10.0, upper=10.0)
        self.declare_partials("x", "x")

    def apply_nonlinear(self, inputs, outputs, residuals):
        residuals["x"] = outputs["x"] ** 3 - 2.0 * outputs["x"] + 2.0

    def linearize(self, inputs, outputs, partials):
        partials["x", "x"] = 3.0 * outputs["x"] ** 2 - 2.0


@pytest.mark.parametrize("iterations", [1, 2, 3, 4])
def test_accepted_steps_are_those_of_bounds_enforce(iterations):
    # Where the residual grows, Armijo backtracking would change the path; this line search must not.
    values = []
    for linesearch in (om.BoundsEnforceLS(), BacktrackOnAnalysisError()):
        problem = om.Problem(reports=False)
        problem.model.add_subsystem("wobbly", Wobbly(), promotes=["*"])
        newton = problem.model.nonlinear_solver = om.NewtonSolver(solve_subsystems=False, maxiter=iterations)
        newton.options["iprint"] = -1
        newton.linesearch = linesearch
        problem.model.linear_solver = om.DirectSolver()
        problem.setup()
        problem.run_model()
        values.append(problem.get_val("x")[0])
    assert values[0] == values[1]


def mission_like(thrust_per_throttle=100.0, drag=200.0, maxiter=10):
    """A 'mission.climb.steadyflt.throttle' balance whose solution (throttle 2) is past its 1.05 bound."""
    problem = om.Problem(reports=False)
    climb = problem.model.add_subsystem("mission", om.Group()).add_subsystem("climb", om.Group())
    climb.add_subsystem(
        "engine", om.ExecComp("thrust = k * throttle**2", k=thrust_per_throttle, shape=3), promotes=["*"]
    )
    climb.add_subsystem("airframe", om.ExecComp("drag = d + 0 * thrust", d=drag, shape=3), promotes=["*"])
    balance = om.BalanceComp()
    balance.add_balance("throttle", val=np.full(3, 0.5), lower=0.01, upper=1.05, lhs_name="thrust", rhs_name="drag")
    climb.add_subsystem("steadyflt", balance, promotes=["*"])
    newton = problem.model.nonlinear_solver = om.NewtonSolver(
        solve_subsystems=False, maxiter=maxiter, iprint=-1, err_on_non_converge=True
    )
    newton.linesearch = BacktrackOnAnalysisError()
    problem.model.linear_solver = om.DirectSolver()
    problem.setup()
    return problem


def test_a_bound_the_solver_keeps_pushing_against_is_named_with_phase_and_nodes():
    problem = mission_like()
    with pytest.raises(om.AnalysisError) as raised, BoundWatch(problem) as watch:
        problem.run_model()
    diagnosis = diagnose(problem, raised.value, pushed=watch.pushed)
    assert diagnosis.kind == "bound"
    (hit,) = diagnosis.bounds
    assert (hit.variable, hit.phase, hit.side, hit.bound, hit.nodes) == (
        "mission.climb.steadyflt.throttle",
        "climb",
        "upper",
        1.05,
        (0, 1, 2),
    )
    assert diagnosis.message.startswith("mission.climb.steadyflt.throttle at its upper bound 1.05 at nodes 0-2 of 3")
    assert "the engines cannot give the thrust the prescribed climb needs" in diagnosis.message
    assert (
        "ac|propulsion|engine|rating" in diagnosis.advice and "mission.climb.vertical_speed_ft_min" in diagnosis.advice
    )
    json.dumps(diagnosis.as_dict(), allow_nan=False)


def test_without_a_watch_every_variable_on_a_bound_is_listed():
    problem = mission_like()
    with pytest.raises(om.AnalysisError) as raised:
        problem.run_model()
    diagnosis = diagnose(problem, raised.value)
    assert diagnosis.kind == "bound" and diagnosis.bounds[0].variable == "mission.climb.steadyflt.throttle"


def test_a_bound_crossed_once_on_the_way_is_not_blamed():
    # The solution (throttle 1.0) is inside the bounds; the first, rough step overshoots to the
    # bound, and the iteration limit stops the solve there.
    problem = mission_like(thrust_per_throttle=200.0, maxiter=1)
    problem.set_val("mission.climb.throttle", np.full(3, 0.02))
    with pytest.raises(om.AnalysisError) as raised, BoundWatch(problem) as watch:
        problem.run_model()
    diagnosis = diagnose(problem, raised.value, pushed=watch.pushed)
    assert diagnosis.kind in ("iteration_limit", "diverged") and not diagnosis.bounds


class Friction(om.ExplicitComponent):
    """Cf = 0.5 / log(U): NaN at a negative speed, as OpenConcept's skin-friction fit is."""

    def setup(self):
        self.add_input("U", val=np.ones(2), units="m/s")
        self.add_output("Cf", val=np.ones(2))

    def compute(self, inputs, outputs):
        outputs["Cf"] = 0.5 / np.log(inputs["U"])


class Refuser(om.ExplicitComponent):
    """Stands in for the loads model: refuses a NaN it is handed."""

    def setup(self):
        self.add_input("CD0", val=0.02, shape=2)
        self.add_output("drag", val=0.0, shape=2)

    def compute(self, inputs, outputs):
        if not np.all(np.isfinite(inputs["CD0"])):
            raise om.AnalysisError("'mission.v1v0.acmodel.aero_loads': zero_lift_drag must be finite, got nan")
        outputs["drag"] = inputs["CD0"]


def test_a_nan_is_traced_to_the_component_that_made_it_not_the_one_that_refused_it():
    problem = om.Problem(reports=False)
    phase = problem.model.add_subsystem("mission", om.Group()).add_subsystem("v1v0", om.Group())
    phase.add_subsystem("speed", om.IndepVarComp("fltcond|Utrue", val=np.array([30.0, -14.0]), units="m/s"))
    phase.add_subsystem("friction", Friction())
    phase.add_subsystem("passthrough", om.ExecComp("CD0 = 2 * Cf", CD0=np.ones(2), Cf=np.ones(2)))
    phase.add_subsystem("aero_loads", Refuser())
    phase.connect("speed.fltcond|Utrue", "friction.U")
    phase.connect("friction.Cf", "passthrough.Cf")
    phase.connect("passthrough.CD0", "aero_loads.CD0")
    problem.setup()
    with warnings.catch_warnings(), pytest.raises(om.AnalysisError) as raised:
        warnings.simplefilter("ignore", RuntimeWarning)
        problem.run_model()
    diagnosis = diagnose(problem, raised.value)
    assert diagnosis.kind == "nan"
    origin = diagnosis.nan_origin
    assert origin.component == "mission.v1v0.friction" and origin.outputs == ("Cf",) and origin.nodes == (1,)
    assert origin.suspect_inputs == {"U": -14.0} and origin.suspect_units == {"U": "m/s"}
    assert "NaN first appears in Friction at mission.v1v0.friction (Cf at node 1)" in diagnosis.message
    assert "U = -14 m/s" in diagnosis.message
    assert "the loads model only refused the NaN it was handed" in diagnosis.message
    json.dumps(diagnosis.as_dict(), allow_nan=False)


def test_a_model_refusal_without_nan_is_a_model_error():
    problem = guarded_problem(om.BoundsEnforceLS())
    with pytest.raises(om.AnalysisError) as raised:
        problem.run_model()
    diagnosis = diagnose(problem, raised.value)
    assert diagnosis.kind == "model_error" and "guard: x = 12.5" in diagnosis.message


def test_too_few_iterations_is_an_iteration_limit_with_the_residuals():
    problem = guarded_problem(BacktrackOnAnalysisError(), maxiter=1)
    with pytest.raises(om.AnalysisError) as raised:
        problem.run_model()
    diagnosis = diagnose(problem, raised.value)
    assert diagnosis.kind in ("iteration_limit", "diverged")
    assert "in 1 iterations" in diagnosis.message and diagnosis.residual_norm > 0.0


@pytest.mark.slow
def test_b738_nan_at_low_span_efficiency_is_traced_to_openconcepts_parasite_drag():
    # At e = 0.55 a Newton iterate reaches a negative airspeed in the rejected-takeoff roll; the
    # skin-friction fit takes the log of a negative Reynolds number and the loads model is handed
    # CD0 = NaN. The diagnosis must name the origin, not the model that refused the NaN.
    from cdadt.adapter import Study
    from cdadt.cases import load_case

    result = Study(load_case(settings=["overrides.ac|aero|polar|e=0.55", THREE_NODES])).run()
    assert not result.converged
    diagnosis = result.diagnosis
    assert diagnosis.kind == "nan"
    origin = diagnosis.nan_origin
    assert origin.component_type == "SkinFrictionCoefficient_JetTransport"
    assert origin.component.startswith("mission.") and ".zero_lift_drag." in origin.component
    assert origin.suspect_inputs["fltcond|Utrue"] < 0.0
    assert "NaN first appears in OpenConcept's SkinFrictionCoefficient_JetTransport" in result.message
    assert "the loads model only refused the NaN it was handed" in result.message
    assert not diagnosis.message.startswith("'mission") and "parabolic_polar" not in diagnosis.message


@pytest.mark.slow
def test_a_cold_start_that_fails_numerically_is_flown_by_continuation():
    # A 110 m² wing fails from the cold start (the first Newton steps send the
    # rejected-takeoff roll to a negative airspeed) but is an ordinary aircraft: flown from the
    # shipped aircraft's warm-up, it converges.
    from cdadt.adapter import Study
    from cdadt.cases import load_case

    result = Study(load_case(settings=["overrides.ac|geom|wing|S_ref=110", THREE_NODES])).run()
    assert result.converged, result.message
    descriptions = [stage.description for stage in result.stages]
    assert descriptions[-4:] == [
        "warm-up, shipped aircraft",
        "warm-up, the case's aircraft",
        "full mission, gentle descent",
        "full mission",
    ]
    assert not result.stages[0].converged and result.stages[0].diagnosis.kind == "nan"
    assert result.start == "from the shipped aircraft"
    assert result.mtow_kg == pytest.approx(77366.08879498357, rel=1e-10)
