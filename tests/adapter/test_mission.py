"""The full sizing mission with parabolic_polar: parity with OpenConcept's B738_sizing and totals.

The session's converged B738 (``b738``, 11 nodes, as the shipped case and the published numbers)
and one converged reference at the same 11 nodes are read by the parity tests. Block-fuel totals
are checked against central finite differences (relative step 1e-5, every point a re-converged
mission) on a mission of 3 nodes per phase, which exercises every derivative of the 11-node one
at a fraction of the cost: they agree to better than 1e-5 relative.
"""

from __future__ import annotations

import contextlib
import io
import os

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter import AerodynamicLoadsComp, SizingMissionAnalysis, Study
from cdadt.adapter.mission.analysis import BLOCK_FUEL, MTOW, OEW, TOFL, TOTAL_FUEL
from cdadt.cases import load_case
from cdadt_polar import PolarLoads

NUM_NODES = 11
"""The shipped case's nodes per phase: what parity with OpenConcept and the published numbers hold at."""
DERIVATIVE_NODES = 3
WING = ["ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper", "ac|aero|polar|e"]
TOTALS_RTOL = 1e-5


@pytest.fixture(scope="module")
def reference():
    from openconcept.examples.B738_sizing import run_738_sizing_analysis

    from cdadt.adapter.mission.engine_surrogate import install_engine_deck

    install_engine_deck()  # OpenConcept flies cdadt's shipped CFM56 deck too: the same engine

    previous = os.environ.get("OPENMDAO_REPORTS")
    os.environ["OPENMDAO_REPORTS"] = "0"  # the example's Problem would otherwise write report files
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # its Newton prints every iteration
            problem = run_738_sizing_analysis(num_nodes=NUM_NODES)
    finally:
        if previous is None:
            del os.environ["OPENMDAO_REPORTS"]
        else:
            os.environ["OPENMDAO_REPORTS"] = previous
    return problem


@pytest.fixture(scope="module")
def study(b738):
    study, result = b738
    assert study.case.mission.num_nodes == NUM_NODES
    return study, result


@pytest.mark.slow
@pytest.mark.parametrize(
    ("attribute", "path", "units"),
    [
        ("mtow_kg", MTOW, "kg"),
        ("oew_kg", OEW, "kg"),
        ("block_fuel_kg", BLOCK_FUEL, "kg"),
        ("total_fuel_kg", TOTAL_FUEL, "kg"),
        ("tofl_m", TOFL, "m"),
    ],
)
def test_polar_mission_reproduces_openconcept_b738(study, reference, attribute, path, units):
    _, result = study
    assert result.converged
    expected = reference.get_val(path, units=units).item()
    assert getattr(result, attribute) == pytest.approx(expected, rel=1e-10, abs=0.0)


@pytest.mark.slow
def test_result_is_the_b738(study, published_b738):
    # The published figures at 11 nodes, so a regression in both cdadt and the reference would still show.
    _, result = study
    published, rtol = published_b738
    for key, value in published.items():
        assert getattr(result, key) == pytest.approx(value, rel=rtol, abs=0.0), key
    assert [stage.converged for stage in result.stages] == [True, True, True]
    assert result.start == "staged profile"  # the cold start converges: nothing is flown twice
    assert set(result.as_dict()) == set(result.SUMMARY_KEYS)
    for values in result.profile.values():
        assert len(values["drag_N"]) == NUM_NODES and np.all(values["drag_N"] > 0.0)


@pytest.mark.slow
def test_every_phase_flies_the_loads_component_with_the_one_workspace(study):
    study, _ = study
    components = [s for s in study.problem.model.system_iter(recurse=True) if isinstance(s, AerodynamicLoadsComp)]
    phases = {c.pathname.split(".")[1] for c in components}
    assert phases == {
        "v0v1",
        "v1vr",
        "rotate",
        "v1v0",
        "engineoutclimb",
        "climb",
        "cruise",
        "descent",
        "reserve_climb",
        "reserve_cruise",
        "reserve_descent",
        "loiter",
    }
    assert all(c.options["workspace"] is study.workspace for c in components)
    assert all(c.options["model"] is PolarLoads for c in components)


@pytest.fixture(scope="module")
def totals_check(block_fuel_totals):
    study = Study(load_case(settings=[f"mission.num_nodes={DERIVATIVE_NODES}"]))
    assert study.run().converged
    return block_fuel_totals(study.problem, wrt=WING)


@pytest.mark.slow
def test_block_fuel_totals_match_finite_differences(totals_check):
    _, errors = totals_check
    assert set(errors) == set(WING)
    assert max(errors.values()) < TOTALS_RTOL, errors


def test_analysis_group_creates_one_workspace_when_none_is_given():
    created = []

    class Stored(PolarLoads):
        model_name = "stored_polar"

        @classmethod
        def new_workspace(cls):
            created.append(object())
            return created[-1]

    problem = om.Problem(SizingMissionAnalysis(num_nodes=3, loads_model=Stored), reports=False)
    problem.setup()
    problem.final_setup()
    components = [s for s in problem.model.system_iter(recurse=True) if isinstance(s, AerodynamicLoadsComp)]
    assert len(created) == 1 and len(components) == 12
    assert all(c.options["workspace"] is created[0] for c in components)
