"""The B738 sizing mission flown with openaerostruct: convergence, results, block-fuel totals, workspaces.

One converged mission (11 nodes per phase) is shared by the module. Its block-fuel totals with
respect to the four planform inputs are checked against central finite differences (relative
step 1e-5, every point a re-converged mission): they must agree to 1e-5 relative. Then a
vortex_lattice study is flown in the same process, to show the two stores never mix.
"""

import numpy as np
import pytest

from cdadt.adapter import AerodynamicLoadsComp, Study
from cdadt.cases import load_case
from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt_oas import OASWorkspace, OpenAeroStructLoads

pytestmark = pytest.mark.slow

NUM_NODES = 11
PLANFORM = ["ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper"]
TOTALS_RTOL = 1e-5
B738 = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
# parabolic_polar's B738 at 11 nodes, rounded (B738_PUBLISHED in tests/conftest.py).
POLAR = {"mtow_kg": 78345.246, "oew_kg": 41748.241, "block_fuel_kg": 15976.705, "tofl_m": 1599.504}
MESHES = ((2, 6, True), (3, 9, True), (4, 12, True))
"""The meshes of the default extrapolation to the converged mesh: half, three quarters and all of 4 x 12."""


def fly(model):
    study = Study(load_case(model=model, settings=[f"mission.num_nodes={NUM_NODES}"]))
    study.result = study.run()
    return study


@pytest.fixture(scope="module")
def study():
    return fly("openaerostruct")


@pytest.fixture(scope="module")
def lattice_study(study):
    lattice = fly("vortex_lattice")  # after the openaerostruct study, in the same process
    yield lattice
    lattice.workspace.close()


def components(study):
    return [s for s in study.problem.model.system_iter(recurse=True) if isinstance(s, AerodynamicLoadsComp)]


def test_mission_converges_with_every_stage(study):
    result = study.result
    assert result.converged, result.message
    assert result.model == "openaerostruct"
    assert [stage.converged for stage in result.stages] == [True, True, True]


def test_every_phase_flies_the_lattice_with_the_one_workspace(study):
    found = components(study)
    assert len(found) == 12
    assert isinstance(study.workspace, OASWorkspace)
    assert all(c.options["workspace"] is study.workspace for c in found)
    assert all(issubclass(c.options["model"], OpenAeroStructLoads) for c in found)
    # One nested problem per mesh of the extrapolation for the whole mission, one geometry solved on each.
    assert study.workspace.engine.sizes == MESHES
    assert len(study.workspace) == len(MESHES)


def test_results_are_a_b738_and_differ_plausibly_from_the_polar(study):
    # The flat lattice's span efficiency (~0.99, extrapolated to the converged mesh) beats the case's e = 0.8.
    result = study.result
    assert 0.8 * POLAR["block_fuel_kg"] < result.block_fuel_kg < POLAR["block_fuel_kg"]
    assert 0.9 * POLAR["mtow_kg"] < result.mtow_kg < POLAR["mtow_kg"]
    assert result.oew_kg == pytest.approx(POLAR["oew_kg"], rel=0.05)
    for phase, values in result.profile.items():
        assert np.all(values["drag_N"] > 0.0), phase


def cruise_node(study):
    """CL, Mach and the drag coefficient the mission's cruise phase computed, at its middle node."""
    problem = study.problem
    cl = problem.get_val("mission.cruise.fltcond|CL")[NUM_NODES // 2]
    mach = problem.get_val("mission.cruise.fltcond|M")[NUM_NODES // 2]
    q = problem.get_val("mission.cruise.fltcond|q", units="Pa")[NUM_NODES // 2]
    drag = problem.get_val("mission.cruise.drag", units="N")[NUM_NODES // 2]
    cd0 = problem.get_val("mission.cruise.zero_lift_drag.CD0")[NUM_NODES // 2]
    return FlightCondition(CL=cl, mach=mach), drag / (q * B738.area) - cd0


def own_answer(model_name, condition):
    from cdadt.plugins import get_model

    model = get_model(model_name)
    built = model.build(planform=B738, span_efficiency=0.8, zero_lift_drag=0.0, workspace=model.new_workspace())
    return float(built.coefficients(condition, B738).CD[0])


def test_two_studies_in_one_process_keep_their_own_stores(study, lattice_study):
    from cdadt_openavl import LatticeWorkspace

    assert lattice_study.result.converged, lattice_study.result.message
    assert isinstance(study.workspace, OASWorkspace) and isinstance(lattice_study.workspace, LatticeWorkspace)
    assert all(c.options["workspace"] is lattice_study.workspace for c in components(lattice_study))
    # Each study's lift-dependent drag is its own code's, as a fresh store computes it. Extrapolated
    # to the converged mesh, OpenAeroStruct's near-field drag comes within 0.1 % of AVL's
    # Trefftz-plane drag on this wing, still five orders of magnitude beyond the tolerance, so a
    # shared store would show.
    for flown, name in ((study, "openaerostruct"), (lattice_study, "vortex_lattice")):
        condition, induced = cruise_node(flown)
        other = "vortex_lattice" if name == "openaerostruct" else "openaerostruct"
        assert induced == pytest.approx(own_answer(name, condition), rel=1e-9), name
        assert abs(induced / own_answer(other, condition) - 1.0) > 1e-4, name
    # The openaerostruct store still holds its one geometry and nothing of the lattice's.
    assert study.workspace.engine.sizes == MESHES and len(study.workspace) == len(MESHES)
    assert lattice_study.workspace.engine.densities == ((6, 20),)
    assert study.result.block_fuel_kg != lattice_study.result.block_fuel_kg


@pytest.fixture(scope="module")
def totals_check(study, block_fuel_totals):
    return block_fuel_totals(study.problem)


def test_block_fuel_totals_match_finite_differences(totals_check):
    data, errors = totals_check
    print("block-fuel totals, relative error against central FD:", errors)
    assert set(errors) == set(PLANFORM)
    assert max(errors.values()) < TOTALS_RTOL, errors
    for entry in data.values():
        assert np.all(np.abs(entry["J_fd"]) > 0.0)


def test_totals_check_catches_a_one_per_mille_error(totals_check):
    data, _ = totals_check
    for entry in data.values():
        analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
        assert np.max(np.abs(1.001 * analytic - entry["J_fd"]) / np.abs(entry["J_fd"])) > TOTALS_RTOL
