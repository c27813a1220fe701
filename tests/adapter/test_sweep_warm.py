"""Warm-started sweeps: each point from its nearest finished neighbour on its rank, cold when that fails.

The choice of the neighbour, the settings, the record's ``start`` and the fallback when a warm
study raises are tested without missions (a stand-in study); the warm sweep against the cold one,
and the fallback when the warm solve does not converge, fly real 3-node missions (slow).
"""

from __future__ import annotations

import math

import openmdao.api as om
import pytest

from cdadt.adapter.drivers import sweep as sweep_module
from cdadt.adapter.drivers.sweep import PointResult, SweepPlan, fly_point, read_points, run_sweep, segment_files
from cdadt.adapter.drivers.sweep_warm import COLD, WarmStarts, band_widths
from cdadt.adapter.solve.continuation import FromSolution
from cdadt.cases import CaseError, read_case_table
from cdadt.cases.sweep import RESULTS, SweepBand, parse_sweep

AR = "ac|geom|wing|AR"
S_REF = "ac|geom|wing|S_ref"
BANDS = (SweepBand(S_REF, "m**2", lower=120.0, upper=150.0, n=4), SweepBand(AR, None, lower=8.0, upper=11.0, n=4))


def test_the_nearest_neighbour_is_measured_in_band_widths_and_ties_go_to_the_first_in_the_plan():
    warm = WarmStarts(BANDS)
    assert warm.nearest({S_REF: 130.0, AR: 9.0}) is None
    warm.add(5, {S_REF: 140.0, AR: 9.0}, {"x": 5.0})  # 10 m² away: a third of the S_ref band
    warm.add(2, {S_REF: 130.0, AR: 10.5}, {"x": 2.0})  # 1.5 away in AR: half the AR band
    assert warm.nearest({S_REF: 130.0, AR: 9.0}).point == 5  # nearer in band widths, farther in raw numbers
    warm.add(7, {S_REF: 130.0, AR: 8.0}, {"x": 7.0})  # 1 away in AR: a third of the AR band, as point 5
    neighbour = warm.nearest({S_REF: 130.0, AR: 9.0})
    assert (neighbour.point, neighbour.state) == (5, {"x": 5.0})  # a tie: point 5 comes first in the plan
    warm.add(1, {S_REF: 130.0, AR: 8.0}, {"x": 1.0})
    assert warm.nearest({S_REF: 130.0, AR: 9.0}).point == 1 and len(warm) == 4


def test_band_widths_of_levels_values_and_a_single_value():
    widths = band_widths((*BANDS, SweepBand(AR, None, values=(9.0, 8.0, 10.5)), SweepBand(AR, None, values=(9.0,))))
    assert widths == (30.0, 3.0, 2.5, 1.0)


def test_warm_start_is_a_sweep_setting_on_by_default():
    assert parse_sweep({}).warm_start is True
    assert parse_sweep({"warm_start": False}).warm_start is False
    with pytest.raises(CaseError, match="sweep.warm_start must be true or false, got 'no'"):
        parse_sweep({"warm_start": "no"})


GRID = {"vary": {S_REF: {"lower": 126.0, "upper": 141.0, "n": 2}, AR: {"lower": 9.0, "upper": 10.0, "n": 2}}}


def plan_for(sweep: dict, num_nodes: int | None = None) -> SweepPlan:
    table = read_case_table()
    if num_nodes is not None:
        table = {**table, "mission": {**table["mission"], "num_nodes": num_nodes}}
    return SweepPlan.create(table, "<b738>", parse_sweep(sweep).validated())


@pytest.fixture
def warm_seen(monkeypatch):
    """The ``warm`` each point is flown with; a point after the first says it started from the one before."""
    seen = []

    def fly(plan, point, inputs, comm=None, warm=None):
        seen.append(warm)
        values = dict.fromkeys(RESULTS, 1.0)
        start = COLD if point == 0 or warm is None else f"from point {point - 1}"
        return PointResult(point, dict(inputs), values, True, 0.01, start=start)

    monkeypatch.setattr(sweep_module, "fly_point", fly)
    return seen


def test_the_record_and_the_rows_say_where_each_point_started(tmp_path, warm_seen):
    record = tmp_path / "s.db"
    outcome = run_sweep(record, plan_for(GRID))
    assert len({id(warm) for warm in warm_seen}) == 1 and isinstance(warm_seen[0], WarmStarts)
    starts = ["cold", "from point 0", "from point 1", "from point 2"]
    assert [row.as_dict(outcome.plan.settings.limits)["start"] for row in outcome.results] == starts
    assert [case["start"] for case in om.CaseReader(str(record)).get_cases("driver", recurse=False)] == starts
    assert [result.start for result in read_points(segment_files(record), outcome.plan.settings.bands).values()] == (
        starts
    )


def test_cold_flies_every_point_without_warm_starts(tmp_path, warm_seen):
    run_sweep(tmp_path / "a.db", plan_for(GRID), warm_start=False)
    run_sweep(tmp_path / "b.db", plan_for({**GRID, "warm_start": False}))
    assert warm_seen == [None] * 8


def test_the_cold_option_of_the_command(tmp_path, monkeypatch, capsys, warm_seen):
    from cdadt.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--vary", f"{AR}=9:10:2", "--cold", "--json"]) == 0
    assert warm_seen == [None, None]
    assert main(["sweep", "--resume", "sweep.db", "--cold", "--json"]) == 0  # a run option, not the plan's
    capsys.readouterr()


class _Result:
    """What a stand-in study's run gives: converged numbers and the start that converged."""

    def __init__(self, start: str) -> None:
        self.converged, self.start, self.message = True, start, ""
        for key in RESULTS:
            setattr(self, key, 1.0)


class _StandInStudy:
    """A study that flies nothing: a warm start (one that names a neighbour) raises; a cold one converges."""

    flown: list[tuple[str, object]] = []

    def __init__(self, case, *, model=None, comm=None, starts=None) -> None:
        self.starts, self.problem, self.workspace = starts, object(), object()

    def run(self) -> _Result:
        if self.starts is not None:
            self.flown.append((self.starts[0].name, self.starts[0].reuse))
            raise RuntimeError("Singular entry found")
        self.flown.append((COLD, (self.problem, self.workspace)))
        return _Result("staged profile")


def test_a_warm_study_that_raises_is_flown_cold_from_scratch(monkeypatch):
    monkeypatch.setattr(sweep_module, "Study", _StandInStudy)
    monkeypatch.setattr(_StandInStudy, "flown", [])
    monkeypatch.setattr(sweep_module, "capture_state", lambda problem: {"x": 1.0})
    plan = plan_for(GRID)
    warm = WarmStarts(plan.settings.bands)
    first = fly_point(plan, 0, plan.points[0], warm=warm)
    second = fly_point(plan, 1, plan.points[1], warm=warm)
    assert (first.converged, first.start) == (True, "cold")
    assert (second.converged, second.start) == (True, "cold (from point 0 raised RuntimeError)")
    (first_start, first_problem), (warm_start, reused), (third_start, third_problem) = _StandInStudy.flown
    assert (first_start, warm_start, third_start) == ("cold", "from point 0", "cold")
    # The warm start re-solves the problem of the last point converged; after the fallback, that is the cold one's.
    assert reused == first_problem and warm.problem == third_problem


def test_a_failed_point_leaves_its_rank_no_problem_to_re_solve(monkeypatch):
    class Failing(_StandInStudy):
        def run(self) -> _Result:
            result = super().run()
            result.converged = False
            return result

    monkeypatch.setattr(sweep_module, "Study", _StandInStudy)
    monkeypatch.setattr(_StandInStudy, "flown", [])
    monkeypatch.setattr(sweep_module, "capture_state", lambda problem: {"x": 1.0})
    plan = plan_for(GRID)
    warm = WarmStarts(plan.settings.bands)
    fly_point(plan, 0, plan.points[0], warm=warm)
    assert warm.problem is not None and len(warm) == 1
    monkeypatch.setattr(sweep_module, "Study", Failing)
    failed = fly_point(plan, 2, plan.points[2], warm=warm)
    assert not failed.converged and failed.start == "cold (from point 0 raised RuntimeError)"
    assert warm.problem is None and len(warm) == 1


# --- real missions --------------------------------------------------------------------------

LIST = {"design": "list", "vary": {S_REF: {"values": [131.0, 126.0, 136.0]}, AR: {"values": [9.45, 9.0, 10.0]}}}


def close(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=1e-8, abs_tol=0.0)


@pytest.fixture(scope="module")
def cold(tmp_path_factory):
    return run_sweep(tmp_path_factory.mktemp("cold") / "cold.db", plan_for(LIST, 3), warm_start=False)


@pytest.mark.slow
def test_a_warm_sweep_gives_the_cold_numbers_to_the_newton_tolerance(cold, tmp_path):
    warm = run_sweep(tmp_path / "warm.db", plan_for(LIST, 3))
    assert [row.start for row in cold.results] == ["cold"] * 3
    # In band widths (10 m², 1), point 2 (136 m², AR 10) is nearer point 0 (131 m², 9.45) than point 1 (126 m², 9).
    assert [row.start for row in warm.results] == ["cold", "from point 0", "from point 0"]
    for hot, reference in zip(warm.results, cold.results, strict=True):
        assert hot.converged and reference.converged
        for key in ("block_fuel_kg", "tofl_m", "mtow_kg"):
            assert close(hot.values[key], reference.values[key]), (hot.point, key)
    # Only the first point flew the staged start; the others converged in one solve from a neighbour.
    assert sum(row.wall_time_s for row in warm.results) < sum(row.wall_time_s for row in cold.results)


class _OneNewtonIteration(FromSolution):
    """The start from a neighbour with a single Newton iteration allowed: it cannot converge."""

    def fly(self, study, flight):
        assert self.reuse is not None  # the problem of the point before, which converged
        self.reuse[0].model.nonlinear_solver.options["maxiter"] = 1
        return super().fly(study, flight)


@pytest.mark.slow
def test_a_warm_start_that_does_not_converge_falls_back_to_the_cold_path(cold, tmp_path, monkeypatch):
    monkeypatch.setattr(sweep_module, "FromSolution", _OneNewtonIteration)
    two = {**LIST, "vary": {name: {"values": band["values"][:2]} for name, band in LIST["vary"].items()}}
    outcome = run_sweep(tmp_path / "fallback.db", plan_for(two, 3))
    first, second = outcome.results
    assert first.start == "cold" and second.start == "cold (from point 0 did not converge)"
    assert second.converged
    for key in ("block_fuel_kg", "tofl_m"):
        assert close(second.values[key], cold.results[1].values[key]), key
