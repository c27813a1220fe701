"""``cdadt sweep`` without missions: the [sweep] section, the designs, the record and resuming.

The point evaluation (:func:`cdadt.adapter.drivers.sweep.fly_point`) is replaced by a cheap deterministic
stand-in here, so the DOEDriver, the recorder, the resume logic and the plot run for real in
milliseconds; ``test_sweep_mission.py`` flies real missions.
"""

from __future__ import annotations

import math
import sqlite3
import sys

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter.drivers import sweep as sweep_module
from cdadt.adapter.drivers import sweep_plan as sweep_plan_module
from cdadt.adapter.drivers.sweep import PointResult, SweepPlan, design_points, read_points, run_sweep, segment_files
from cdadt.adapter.plots.sweep import plot_sweep
from cdadt.cases import CaseError, Quantity, parse_case, read_case_table
from cdadt.cases.sweep import RESULTS, SweepBand, SweepSettings, parse_sweep, parse_vary, with_command_line

AR = "ac|geom|wing|AR"
S_REF = "ac|geom|wing|S_ref"


def settings(**sweep) -> SweepSettings:
    return parse_sweep(sweep).validated()


def plan_for(sweep_settings: SweepSettings) -> SweepPlan:
    return SweepPlan.create(read_case_table(), "<b738>", sweep_settings)


def fake_point(plan, point, inputs, comm=None) -> PointResult:
    """A point whose numbers are a smooth function of the inputs; small S_ref fails."""
    area, aspect = inputs.get(S_REF, 124.6), inputs.get(AR, 9.45)
    values = dict.fromkeys(RESULTS, math.nan)
    values["span_m"] = math.sqrt(area * aspect)
    if area < 105.0:
        return PointResult(
            point, dict(inputs), values, False, 0.01, "the mission did not converge: climb throttle", "bound"
        )
    values.update(
        mtow_kg=70e3 + 60 * area,
        oew_kg=40e3 + 10 * area,
        block_fuel_kg=20e3 - 300 * aspect + 5 * area,
        total_fuel_kg=23e3 - 300 * aspect,
        tofl_m=260e3 / area - 500 + 10 * aspect,
    )
    return PointResult(point, dict(inputs), values, True, 0.01)


@pytest.fixture
def fake_missions(monkeypatch):
    calls = []

    def evaluate(plan, point, inputs, comm=None):
        calls.append(point)
        return fake_point(plan, point, inputs)

    monkeypatch.setattr(sweep_module, "fly_point", evaluate)
    return calls


# --- the [sweep] section -------------------------------------------------------------------


def test_case_file_section_is_read_with_the_optimize_band_syntax():
    table = read_case_table()
    table["sweep"] = {
        "design": "full_factorial",
        "result": "mtow_kg",
        "vary": {S_REF: {"lower": 1200.0, "upper": 1500.0, "n": 2, "units": "ft**2"}, AR: {"values": [8.0, 10.0]}},
        "limits": {"tofl_m": 1800.0},
    }
    case = parse_case(table, "t.toml")
    sweep = case.sweep.validated()
    assert sweep.bands == (
        SweepBand(S_REF, "ft**2", lower=1200.0, upper=1500.0, n=2),
        SweepBand(AR, None, values=(8.0, 10.0)),
    )
    assert (sweep.result, sweep.limits.tofl_m, sweep.limits.span_m) == ("mtow_kg", 1800.0, 36.0)
    shipped = parse_case(read_case_table(), "b738.toml").sweep.validated()
    assert [band.name for band in shipped.bands] == [S_REF, AR] and len(design_points(shipped)) == 16
    del table["sweep"]
    assert parse_case(table, "t.toml").sweep is None


@pytest.mark.parametrize(
    ("sweep", "message"),
    [
        (
            {"vary": {"ac|geom|wing|span": {"lower": 1, "upper": 2, "n": 2}}},
            "'ac|geom|wing|span' is not an aircraft input",
        ),
        ({"vary": {AR: {"lower": 10, "upper": 8, "n": 2}}}, "lower must be below upper"),
        ({"vary": {AR: {"lower": 8, "upper": 10, "n": 0}}}, "AR.n must be an integer from 2 to 100000, got 0"),
        ({"vary": {AR: {"lower": 8, "upper": 10, "values": [9]}}}, "give values or lower/upper/n, not both"),
        ({"vary": {AR: {"lower": 8, "upper": 10}}}, "needs n (the number of levels) or values"),
        ({"vary": {AR: {"lower": 8, "upper": 10, "step": 1}}}, "unknown key 'sweep.vary.ac|geom|wing|AR.step'"),
        ({"design": "sobol", "vary": {AR: {"values": [9]}}}, "sweep.design must be one of full_factorial, lhs, list"),
        ({"design": "lhs", "vary": {AR: {"lower": 8, "upper": 10}}}, "needs sweep.samples"),
        ({"design": "lhs", "samples": 4, "vary": {AR: {"values": [8, 9]}}}, "a Latin hypercube samples lower..upper"),
        ({"samples": 4, "vary": {AR: {"values": [8, 9]}}}, "sweep.samples and sweep.seed are for design 'lhs'"),
        (
            {"design": "list", "vary": {AR: {"values": [8, 9]}, S_REF: {"values": [120.0]}}},
            "values lists of one length",
        ),
        ({"limits": {"span_m": -1}, "vary": {AR: {"values": [8]}}}, "sweep.limits.span_m must be positive"),
        ({"result": "fuel", "vary": {AR: {"values": [8]}}}, "sweep.result must be one of"),
        ({}, "a sweep needs at least one variable"),
    ],
)
def test_bad_sweep_sections_are_refused_by_key(sweep, message):
    with pytest.raises(CaseError) as error:
        parse_sweep(sweep).validated()
    assert message in str(error.value)


def test_band_units_are_checked_before_anything_runs():
    with pytest.raises(
        CaseError, match=r"sweep.vary.ac\|geom\|wing\|S_ref.units: 'ft' cannot be converted to 'm\*\*2'"
    ):
        plan_for(settings(vary={S_REF: {"lower": 1, "upper": 2, "n": 2, "units": "ft"}}))
    with pytest.raises(CaseError, match="dimensionless and takes no units"):
        plan_for(settings(vary={AR: {"lower": 8, "upper": 9, "n": 2, "units": "m"}}))


def test_every_point_is_validated_as_a_case_before_anything_flies(monkeypatch):
    checked = []

    def check_units(case):
        checked.append(case.overrides.get(S_REF))
        if case.overrides.get(S_REF) == Quantity(120.0, "m**2"):
            raise CaseError("overrides.ac|geom|wing|S_ref: refused")

    monkeypatch.setattr(sweep_plan_module, "check_units", check_units)
    with pytest.raises(CaseError, match=r"^sweep point 1 \(ac\|geom\|wing\|S_ref=120\): overrides.*: refused$"):
        plan_for(settings(vary={S_REF: {"values": [110.0, 120.0, 130.0]}}))
    assert checked == [None, Quantity(110.0, "m**2"), Quantity(120.0, "m**2")]


def test_vary_option():
    assert parse_vary("ac|geom|wing|AR=8:11") == SweepBand(AR, None, lower=8.0, upper=11.0)
    assert parse_vary("ac|geom|wing|S_ref=110:140:4").units == "m**2"
    for bad, message in [
        ("ac|geom|wing|AR", "expects NAME=LOW:HIGH:N"),
        ("ac|geom|wing|AR=8:x:3", "upper must be a number, got 'x'"),
        ("ac|geom|wing|AR=8:11:2.5", "N must be a whole number of levels, got .2.5."),
        ("AR=8:11:3", "'AR' is not an aircraft input"),
    ]:
        with pytest.raises(CaseError, match=message):
            parse_vary(bad)
    with pytest.raises(CaseError, match="--seed is for a Latin hypercube"):
        with_command_line(SweepSettings(), seed=3)


# --- the designs ---------------------------------------------------------------------------


def test_full_factorial_covers_every_combination_first_variable_fastest():
    points = design_points(
        settings(vary={AR: {"lower": 8.0, "upper": 10.0, "n": 3}, S_REF: {"values": [120.0, 130.0]}})
    )
    assert points == [{AR: a, S_REF: s} for s in (120.0, 130.0) for a in (8.0, 9.0, 10.0)]


def test_explicit_list_flies_the_values_together():
    points = design_points(
        settings(design="list", vary={AR: {"values": [8.0, 9.0]}, S_REF: {"values": [120.0, 110.0]}})
    )
    assert points == [{AR: 8.0, S_REF: 120.0}, {AR: 9.0, S_REF: 110.0}]


def test_latin_hypercube_is_reproducible_stratified_and_in_bounds():
    sweep = settings(
        design="lhs", samples=8, seed=4, vary={AR: {"lower": 8, "upper": 12}, S_REF: {"lower": 110, "upper": 140}}
    )
    points = design_points(sweep)
    assert points == design_points(sweep) and len(points) == 8
    ar = np.array([p[AR] for p in points])
    assert np.all((ar >= 8) & (ar <= 12))
    # One sample in each of the 8 strata of every variable: that is what makes it a Latin hypercube.
    assert sorted(np.floor((ar - 8) / 0.5).astype(int)) == list(range(8))
    assert design_points(sweep) != design_points(
        settings(
            design="lhs", samples=8, seed=5, vary={AR: {"lower": 8, "upper": 12}, S_REF: {"lower": 110, "upper": 140}}
        )
    )


# --- the record and resuming ---------------------------------------------------------------

GRID = {"vary": {S_REF: {"lower": 100.0, "upper": 140.0, "n": 3}, AR: {"lower": 8.0, "upper": 11.0, "n": 2}}}


def test_record_holds_every_point_and_opens_with_case_reader(tmp_path, fake_missions):
    record = tmp_path / "study.db"
    outcome = run_sweep(record, plan_for(settings(**GRID)))
    assert outcome.complete and outcome.computed == 6 and sorted(fake_missions) == list(range(6))
    cases = om.CaseReader(str(record)).get_cases("driver", recurse=False)
    assert [round(c.get_val("point").item()) for c in cases] == list(range(6))
    failed = [c for c in cases if c.get_val("converged").item() == 0.0]
    assert [c.get_val(S_REF).item() for c in failed] == [100.0, 100.0]
    assert failed[0]["message"] == "the mission did not converge: climb throttle"
    assert failed[0]["diagnosis"] == "bound" and cases[1]["diagnosis"] == ""
    assert math.isnan(failed[0].get_val("block_fuel_kg").item())
    best = cases[5]
    assert best.get_val("block_fuel_kg", units="kg").item() == pytest.approx(20e3 - 300 * 11 + 5 * 140)
    assert (record.parent / "study.db.parts" / "plan.json").is_file()


def test_a_new_sweep_refuses_an_existing_record(tmp_path, fake_missions):
    record = tmp_path / "study.db"
    run_sweep(record, plan_for(settings(**GRID)))
    with pytest.raises(CaseError, match="already has a sweep: finish it with --resume"):
        run_sweep(record, plan_for(settings(**GRID)))
    with pytest.raises(CaseError, match="no sweep plan"):
        run_sweep(tmp_path / "other.db")


def test_interrupted_sweep_keeps_finished_points_and_resume_flies_only_the_rest(tmp_path, monkeypatch):
    reference = run_sweep_with(monkeypatch, tmp_path / "whole.db", interrupt_at=None)
    record = tmp_path / "cut.db"
    with pytest.raises(KeyboardInterrupt):
        run_sweep_with(monkeypatch, record, interrupt_at=3)
    assert not record.exists()  # the consolidated record is written only when a segment ends
    bands = plan_for(settings(**GRID)).settings.bands
    # OpenMDAO recorded the interrupted case too (on the way out); it is recognised as unfinished.
    rows = sqlite3.connect(segment_files(record)[0]).execute("SELECT COUNT(*) FROM driver_iterations").fetchone()
    assert rows == (4,)
    assert sorted(read_points(segment_files(record), bands)) == [0, 1, 2]
    calls = []
    resumed = run_sweep_with(monkeypatch, record, interrupt_at=None, calls=calls, resume=True)
    assert calls == [3, 4, 5] and resumed.computed == 3 and resumed.complete
    assert [r.as_dict(resumed.plan.settings.limits) for r in resumed.results] == [
        r.as_dict(reference.plan.settings.limits) for r in reference.results
    ]
    assert [p.name for p in segment_files(record)] == ["segment-0.rank-0.db", "segment-1.rank-0.db"]
    again = run_sweep_with(monkeypatch, record, interrupt_at=None, calls=calls, resume=True)
    assert again.computed == 0 and calls == [3, 4, 5]


def run_sweep_with(monkeypatch, record, *, interrupt_at, calls=None, resume=False):
    calls = [] if calls is None else calls

    def evaluate(plan, point, inputs, comm=None):
        if point == interrupt_at:
            raise KeyboardInterrupt
        calls.append(point)
        return fake_point(plan, point, inputs)

    monkeypatch.setattr(sweep_module, "fly_point", evaluate)
    return run_sweep(record, None if resume else plan_for(settings(**GRID)))


def test_plot_draws_contours_limits_and_failed_points(tmp_path, fake_missions):
    sweep = settings(
        design="lhs", samples=12, seed=1, vary={S_REF: {"lower": 100, "upper": 150}, AR: {"lower": 8, "upper": 12}}
    )
    outcome = run_sweep(tmp_path / "lhs.db", plan_for(sweep))
    assert any(not r.converged for r in outcome.results) and any(not r.feasible(sweep.limits) for r in outcome.results)
    figure = plot_sweep(outcome, tmp_path / "carpet.png")
    assert figure.stat().st_size > 20_000
    one = run_sweep(tmp_path / "one.db", plan_for(settings(vary={S_REF: {"lower": 100, "upper": 140, "n": 3}})))
    assert plot_sweep(one, tmp_path / "line.png", result="tofl_m").stat().st_size > 10_000


# --- the command line ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--resume", "s.db", "--vary", "ac|geom|wing|AR=8:9:2"], "--resume flies the recorded plan unchanged"),
        (["--samples", "sobol:8", "--vary", "ac|geom|wing|AR=8:9"], "--samples expects lhs:N"),
        (["--vary", "ac|geom|wing|AR=8:9:2", "--result", "drag"], "--result must be one of"),
        (["--resume", "absent.db"], "no sweep plan at"),
    ],
)
def test_command_refuses_bad_options_in_one_line(tmp_path, monkeypatch, capsys, args, message):
    from cdadt.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["sweep", *args]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("cdadt: error:") == 1


def test_jobs_without_mpi_runs_serially_and_says_so(monkeypatch, capsys):
    import importlib.util

    from cdadt.cli import sweep_command

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "mpi4py" else real(name, *a))
    from cdadt.cli._mpi_launch import launch
    from cdadt.cli._output import Output

    assert launch(4, ["sweep"], Output(sys.stdout, False), sweep_command.say) is None
    assert (
        "--jobs 4: MPI is not installed (pip install 'cdadt[mpi]'), so the sweep runs serially"
        in capsys.readouterr().err
    )
    assert sweep_command._without_jobs(["sweep", "--jobs", "2", "--json", "--jobs=3", "x.toml"]) == [
        "sweep",
        "--json",
        "x.toml",
    ]


def test_axes_are_labelled_in_words_with_readable_units():
    from cdadt.adapter.plots.sweep import input_label

    assert input_label("ac|geom|wing|S_ref", "m**2") == "wing area S_ref (m²)"
    assert input_label("ac|geom|wing|c4sweep", "deg") == "wing quarter-chord sweep Λ (°)"
    assert input_label("ac|geom|wing|AR", None) == "wing aspect ratio AR"
    assert input_label("ac|geom|fuselage|length", "ft") == "fuselage length (ft)"
    assert input_label("ac|num_passengers_max", None) == "num passengers max"


def test_an_infeasible_point_names_the_limit_it_lies_beyond(tmp_path, fake_missions):
    from cdadt.cli.sweep_command import _feasibility

    sweep = settings(
        design="lhs", samples=12, seed=1, vary={S_REF: {"lower": 100, "upper": 150}, AR: {"lower": 8, "upper": 12}}
    )
    outcome = run_sweep(tmp_path / "limits.db", plan_for(sweep))
    for result in outcome.results:
        violated = result.violated(sweep.limits)
        row = result.as_dict(sweep.limits)
        assert row["violated"] == violated and row["feasible"] == (result.converged and not violated)
        if not result.converged:
            assert _feasibility(result, sweep.limits) == "FAILED" and violated == []
        elif violated:
            assert _feasibility(result, sweep.limits) == f"no ({', '.join(violated)} beyond limit)"
            assert (result.values["tofl_m"] > sweep.limits.tofl_m) == ("TOFL" in violated)
            assert (result.values["span_m"] > sweep.limits.span_m) == ("span" in violated)
    assert any(result.violated(sweep.limits) for result in outcome.results)
