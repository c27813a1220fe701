"""The B738 sizing mission flown with the drag buildup vortex_lattice+korn_wave+viscous_lift.

One converged mission (11 nodes per phase) is shared by the module; its block-fuel totals with
respect to the four planform inputs are checked against central finite differences (relative
step 1e-5, every point a re-converged mission) to 1e-5 relative, as for the plain lattice.
"""

import numpy as np
import pytest

from cdadt.adapter import AerodynamicLoadsComp, Study
from cdadt.adapter.solve.stages import convergence_stages
from cdadt.cases import load_case
from cdadt.models import CompositeLoads, CompositeWorkspace

pytestmark = pytest.mark.slow

NUM_NODES = 11
PLANFORM = ["ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper"]
TOTALS_RTOL = 1e-5
COMPOSITE = "vortex_lattice+korn_wave+viscous_lift"
# The plain lattice's B738 at 11 nodes (tests/openavl/test_mission.py).
LATTICE = {"mtow_kg": 76460.6, "block_fuel_kg": 14615.7}


@pytest.fixture(scope="module")
def study():
    study = Study(load_case(model=COMPOSITE, settings=[f"mission.num_nodes={NUM_NODES}"]))
    study.result = study.run()
    yield study
    study.workspace.close()


def test_the_composite_mission_converges_with_one_workspace_per_part(study):
    result = study.result
    assert result.converged, result.message
    assert result.model == COMPOSITE
    # The base's three stages, then the buildup from the base's solution (Study._start_from_base).
    base_stages = len(convergence_stages(study.case.mission))
    assert [stage.converged for stage in result.stages] == [True] * (base_stages + 1)
    components = [s for s in study.problem.model.system_iter(recurse=True) if isinstance(s, AerodynamicLoadsComp)]
    assert components and all(c.options["workspace"] is study.workspace for c in components)
    assert all(issubclass(c.options["model"], CompositeLoads) for c in components)
    assert isinstance(study.workspace, CompositeWorkspace)
    assert study.workspace.model_names == tuple(COMPOSITE.split("+"))


def test_the_increments_add_fuel_to_the_plain_lattice(study):
    # Profile drag due to lift and (at Mach 0.78, CL ~0.5, below M_dd ~0.83) a little wave drag
    # are added to the lattice's inviscid drag: more fuel than the lattice, still a B738.
    result = study.result
    assert LATTICE["block_fuel_kg"] * 1.005 < result.block_fuel_kg < LATTICE["block_fuel_kg"] * 1.2
    assert LATTICE["mtow_kg"] < result.mtow_kg < LATTICE["mtow_kg"] * 1.1
    for phase, values in result.profile.items():
        assert np.all(values["drag_N"] > 0.0), phase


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
        analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
        # The check can fail: a one-per-mille error in the analytic total would be caught.
        assert np.max(np.abs(1.001 * analytic - entry["J_fd"]) / np.abs(entry["J_fd"])) > TOTALS_RTOL
