"""A study's start strategies: which apply when, tried in order, the one that converged recorded.

The choices are tested without flying anything; the flights on missions of 3 nodes per phase
(slow): a buildup whose base fails from the cold start, flown base first from the shipped
aircraft, and a case started from another case's converged solution.
"""

from __future__ import annotations

import pytest

from cdadt.adapter import Study
from cdadt.adapter.solve.continuation import (
    Attempt,
    BaseModelFirst,
    FromShippedAircraft,
    FromSolution,
    StagedProfile,
    capture_state,
    default_starts,
)
from cdadt.adapter.solve.result import StageReport
from cdadt.cases import load_case

SMALL = "mission.num_nodes=3"
BUILDUP = "parabolic_polar+viscous_lift"


def attempt(*converged: bool) -> Attempt:
    stages = tuple(StageReport(f"stage {n}", ok, 0.0) for n, ok in enumerate(converged))
    return Attempt("earlier", problem=None, workspace=None, stages=stages)  # type: ignore[arg-type]


def names(starts) -> list[str]:
    return [start.name for start in starts]


def test_the_default_starts_are_the_staged_profile_then_the_shipped_aircraft_base_first_for_a_buildup():
    assert names(Study(load_case()).starts) == ["staged profile", "from the shipped aircraft"]
    assert names(Study(load_case(model=BUILDUP)).starts) == [
        "base model first, staged profile",
        "base model first, from the shipped aircraft",
    ]
    assert names(default_starts(Study(load_case()).model)) == names(Study(load_case()).starts)


def test_the_shipped_aircraft_is_tried_only_after_a_failed_warm_up_of_another_aircraft():
    other = Study(load_case(settings=["overrides.ac|geom|wing|S_ref=110"]))
    shipped = Study(load_case())
    start = FromShippedAircraft()
    assert start.applies(other, [attempt(False, False, False)])
    assert not start.applies(other, [])  # nothing failed yet
    assert not start.applies(other, [attempt(True, False, False)])  # the warm-up converged: a later limit
    assert not start.applies(shipped, [attempt(False, False, False)])  # the same start again


def test_base_model_first_applies_to_a_buildup_only_and_as_its_inner_strategy_does():
    buildup, single = Study(load_case(model=BUILDUP)), Study(load_case())
    assert BaseModelFirst().applies(buildup, []) and not BaseModelFirst().applies(single, [])
    assert BaseModelFirst().inner.name == StagedProfile.name
    assert not BaseModelFirst(FromShippedAircraft()).applies(buildup, [])


def test_a_study_whose_starts_all_decline_says_so():
    study = Study(load_case(), starts=[BaseModelFirst()])
    with pytest.raises(ValueError, match="no start strategy of this study applies to parabolic_polar"):
        study.run()


@pytest.mark.slow
def test_a_buildup_whose_base_fails_from_the_cold_start_is_flown_base_first_from_the_shipped_aircraft():
    # The base alone fails from the cold start (a 110 m² wing: the rejected-takeoff roll goes to
    # a negative airspeed), and so does the buildup from that failure; from the shipped aircraft
    # the base converges, and the buildup from the base.
    result = Study(load_case(model=BUILDUP, settings=[SMALL, "overrides.ac|geom|wing|S_ref=110"])).run()
    assert result.converged, result.message
    assert result.start == "base model first, from the shipped aircraft"
    descriptions = [stage.description for stage in result.stages]
    assert descriptions == [
        "warm-up",
        "full mission, gentle descent",
        "full mission",
        "full mission",
        "warm-up, shipped aircraft",
        "warm-up, the case's aircraft",
        "full mission, gentle descent",
        "full mission",
        "full mission",
    ]
    assert [stage.converged for stage in result.stages] == [False] * 4 + [True] * 5


@pytest.mark.slow
def test_a_case_started_from_a_neighbours_solution_converges_in_one_solve_to_the_same_numbers():
    neighbour = Study(load_case(settings=[SMALL]))
    assert neighbour.run().converged
    state = capture_state(neighbour.problem)
    case = load_case(settings=[SMALL, "overrides.ac|geom|wing|AR=9.8"])
    cold = Study(case).run()
    warm = Study(case, starts=[FromSolution(state, "from the neighbour")]).run()
    assert cold.converged and cold.start == "staged profile" and len(cold.stages) == 3
    assert warm.converged and warm.start == "from the neighbour" and len(warm.stages) == 1
    for key in cold.RESULT_KEYS:
        assert getattr(warm, key) == pytest.approx(getattr(cold, key), rel=1e-6), key
