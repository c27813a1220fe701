# SPDX-License-Identifier: GPL-3.0-or-later
"""The B738 sizing mission flown with vortex_lattice: convergence, results and block-fuel totals.

One converged mission (11 nodes per phase, ~10 s) is shared by every test of the module. Its
block-fuel totals with respect to the four planform inputs are checked against central finite
differences (relative step 1e-5, every point a re-converged mission, ~25 s for the eight):
they must agree to 1e-5 relative; measured: 6e-7 for taper, 5e-8 for S_ref, 3e-8 for c4sweep,
6e-9 for AR.
"""

import numpy as np
import pytest

from cdadt.adapter import AerodynamicLoadsComp, Study
from cdadt.cases import load_case
from cdadt_openavl import LatticeWorkspace, OpenAVLLoads

NUM_NODES = 11
PLANFORM = ["ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper"]
TOTALS_RTOL = 1e-5

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def study():
    study = Study(load_case(model="vortex_lattice", settings=[f"mission.num_nodes={NUM_NODES}"]))
    study.result = study.run()
    yield study
    study.workspace.close()


# parabolic_polar's B738 at 11 nodes, rounded (B738_PUBLISHED in tests/conftest.py).
POLAR = {"mtow_kg": 78345.246, "oew_kg": 41748.241, "block_fuel_kg": 15976.705, "tofl_m": 1599.504}


def test_mission_converges_with_every_stage(study):
    result = study.result
    assert result.converged, result.message
    assert result.model == "vortex_lattice"
    assert [stage.converged for stage in result.stages] == [True, True, True]


def test_every_phase_flies_the_lattice_with_the_one_workspace(study):
    components = [s for s in study.problem.model.system_iter(recurse=True) if isinstance(s, AerodynamicLoadsComp)]
    assert len(components) == 12
    assert isinstance(study.workspace, LatticeWorkspace)
    assert all(c.options["workspace"] is study.workspace for c in components)
    assert all(issubclass(c.options["model"], OpenAVLLoads) for c in components)
    # One geometry, one density: one solver for the whole mission.
    assert study.workspace.engine.densities == ((6, 20),)


def test_results_are_a_b738_and_differ_plausibly_from_the_polar(study):
    # The untwisted lattice's span efficiency (~0.99) beats the case's assumed e = 0.8, so the
    # lattice aircraft burns less fuel and closes lighter; the weights must stay B738-like.
    result = study.result
    assert 0.85 * POLAR["block_fuel_kg"] < result.block_fuel_kg < POLAR["block_fuel_kg"]
    assert 0.95 * POLAR["mtow_kg"] < result.mtow_kg < POLAR["mtow_kg"]
    assert 0.9 * POLAR["tofl_m"] < result.tofl_m < POLAR["tofl_m"]
    assert result.oew_kg == pytest.approx(POLAR["oew_kg"], rel=0.05)
    # This mission's own figures at the default lattice (6 x 20, 9 Mach samples), within what a
    # change of Mach samples or spacing may move them, so a regression still shows.
    assert result.mtow_kg == pytest.approx(76460.6, rel=1e-3)
    assert result.block_fuel_kg == pytest.approx(14615.7, rel=1e-3)
    assert result.tofl_m == pytest.approx(1505.7, rel=1e-3)
    for phase, values in result.profile.items():
        assert np.all(values["drag_N"] > 0.0), phase
        assert np.all(values["mach"] <= OpenAVLLoads.options["mach_samples"][-1]), phase


@pytest.fixture(scope="module")
def totals_check(study, block_fuel_totals):
    return block_fuel_totals(study.problem)


def test_block_fuel_totals_match_finite_differences(totals_check):
    data, errors = totals_check
    assert set(errors) == set(PLANFORM)
    assert max(errors.values()) < TOTALS_RTOL, errors
    # Every planform input moves the fuel (a zero FD column would make the relative check vacuous).
    for entry in data.values():
        assert np.all(np.abs(entry["J_fd"]) > 0.0)
