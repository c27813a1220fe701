"""A trimmed mission end to end: its trim block, summary table and plot, and its block-fuel totals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdadt.adapter import Study
from cdadt.adapter.trim.report import TRIM_KEYS
from cdadt.cases import PHASES, parse_case, read_case_table

CG = "ac|trim|cg_mac"
WING_AND_CG = ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper", CG)
WING_AND_E = ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|aero|polar|e")
CAMBERED = {"name": "parabolic_polar", "cm0": -0.02, "x_ac": 0.34}
CAMBERED_LATTICE = {"name": "vortex_lattice", "section_cm0": -0.03}


def _case(trim: dict | None, model: dict = CAMBERED, nodes: int = 3):
    table = read_case_table()
    table["model"] = dict(model)
    table["mission"]["num_nodes"] = nodes
    if trim is not None:
        table["trim"] = trim
    return parse_case(table, "trimmed.toml" if trim else "untrimmed.toml")


@pytest.fixture(scope="module")
def fly_lattice():
    """Return ``fly(model, trim) -> (study, result)``: each lattice case flown once in this module."""
    flown = {}

    def fly(model: dict, trim: dict | None = None):
        key = json.dumps([model, trim], sort_keys=True)
        if key not in flown:
            study = Study(_case(trim, model))
            flown[key] = study, study.run()
        return flown[key]

    return fly


@pytest.fixture(scope="module")
def flown():
    trimmed = Study(_case({"cg": 0.30}))
    untrimmed = Study(_case(None))
    return trimmed, trimmed.run(), untrimmed.run()


@pytest.mark.slow
def test_the_trim_block_reports_the_stability_and_the_trim_drag(flown):
    study, result, untrimmed = flown
    assert result.converged and untrimmed.converged
    trim = result.as_dict()["trim"]
    assert tuple(trim) == TRIM_KEYS and trim["trimmed"] is True
    json.dumps(trim)  # what --json prints
    assert trim["cg_mac"] == 0.30
    problem = study.problem
    margins = [problem.get_val(f"mission.{phase}.acmodel.aero_loads.static_margin") for phase in PHASES]
    assert trim["static_margin"] == pytest.approx(min(float(np.min(m)) for m in margins), rel=1e-14)
    assert list(trim["static_margin_by_phase"]) == list(PHASES)
    assert min(trim["static_margin_by_phase"].values()) == trim["static_margin"]
    assert trim["neutral_point_mac"] == pytest.approx(trim["static_margin"] + 0.30, rel=1e-12)
    low, high = trim["tail_CL"]
    assert low <= high < 0.0  # the aerodynamic centre aft of the CG and a nose-down camber: a download
    assert 0.0 < trim["trim_drag_counts"] < 50.0
    # the trim drag is the tail's induced drag and the wing's extra lift, on the model's own polar
    loads = "mission.cruise.acmodel.aero_loads."
    cl, cd0, q = (problem.get_val(loads + name)[1] for name in ("fltcond|CL", "CD0", "fltcond|q"))
    area, aspect_ratio, e = (problem.get_val(loads + name).item() for name in WING_AND_E)
    trimmed = problem.get_val(loads + "drag", units="N")[1] / (q * area)
    at_flight_lift = cd0 + cl**2 / (np.pi * e * aspect_ratio)  # the polar's, untrimmed
    assert trim["trim_drag_counts"] == pytest.approx((trimmed - at_flight_lift) * 1e4, rel=1e-9)
    assert "trim" not in untrimmed.as_dict()  # an untrimmed run's JSON is unchanged
    assert result.block_fuel_kg > untrimmed.block_fuel_kg
    assert result.tofl_m != untrimmed.tofl_m  # the takeoff phases are flown trimmed too
    assert set(result.profile["cruise"]) >= {"CL_tail", "drag_N"} and "CL_tail" not in untrimmed.profile["cruise"]


@pytest.mark.slow
def test_a_cg_range_is_flown_at_the_forward_cg_and_its_static_margin_is_the_aft_cgs(flown):
    from cdadt.cli.run_command import _summary

    _, at_aft, _ = flown  # the CG at 0.30
    ranged = Study(_case({"cg": [0.22, 0.30]})).run()
    forward = Study(_case({"cg": 0.22})).run()
    assert ranged.converged and forward.converged
    assert (ranged.block_fuel_kg, ranged.tofl_m) == (forward.block_fuel_kg, forward.tofl_m)
    assert ranged.trim["tail_CL"] == forward.trim["tail_CL"]
    assert ranged.trim["cg_mac"] == 0.22 and ranged.trim["cg_range_mac"] == [0.22, 0.30]
    assert ranged.trim["static_margin"] == pytest.approx(forward.trim["static_margin"] - 0.08, abs=1e-12)
    # the polar's aerodynamic centre does not move with the lift: the aft CG's margin, however flown
    assert ranged.trim["static_margin"] == pytest.approx(at_aft.trim["static_margin"], abs=1e-12)
    # forward, the camber's and the wing's nose-down moments need more download: more trim drag
    assert forward.trim["trim_drag_counts"] > at_aft.trim["trim_drag_counts"]
    table = _summary(ranged)
    assert "static margin (minimum) (at the aft CG)" in table and "0.220 to 0.300 MAC (flown at the forward)" in table
    assert at_aft.trim["cg_range_mac"] == [0.30, 0.30] and "at the aft CG" not in _summary(at_aft)


@pytest.mark.slow
def test_the_summary_table_and_the_plot_show_the_trim(flown, tmp_path):
    from cdadt.adapter.plots.profile import plot_profile
    from cdadt.cli.run_command import _summary

    _, result, untrimmed = flown
    table = _summary(result)
    for label in ("static margin (minimum)", "neutral point", "tail CL", "trim drag (mid-cruise)"):
        assert label in table
    assert "static margin" not in _summary(untrimmed)
    assert plot_profile(result, tmp_path / "trimmed.png").stat().st_size > 0


@pytest.mark.slow
def test_trimmed_block_fuel_totals_match_finite_differences_for_the_wing_and_the_cg(flown, block_fuel_totals):
    study, _, _ = flown
    _, errors = block_fuel_totals(study.problem, wrt=WING_AND_CG)
    assert set(errors) == set(WING_AND_CG)
    assert max(errors.values()) < 1e-5, errors


@pytest.mark.slow
def test_cdadt_run_json_of_the_shipped_trimmed_case_reports_the_trim_block(cdadt_main):
    from importlib import resources

    case = str(resources.files("cdadt.cases").joinpath("b738_trim.toml"))
    ran = cdadt_main("run", case, "--model", "parabolic_polar", "--set", "mission.num_nodes=3", "--json")
    assert ran.returncode == 0, ran.stderr
    document = json.loads(ran.stdout)
    assert document["converged"] and document["trim"]["trimmed"] is True
    assert tuple(document["trim"]) == TRIM_KEYS
    assert document["trim"]["cg_mac"] == 0.30


@pytest.mark.slow
@pytest.mark.parametrize(
    "model",
    [CAMBERED_LATTICE, {"name": "vortex_lattice", "add": [{"name": "korn_wave"}]}],
    ids=["lattice", "lattice-buildup"],
)
def test_trimmed_against_untrimmed_with_the_lattice_and_a_buildup(model, fly_lattice):
    (_, untrimmed), (_, trimmed) = fly_lattice(model), fly_lattice(model, {"cg": 0.30})
    assert untrimmed.converged and trimmed.converged
    # the swept wing's aerodynamic centre lies aft of the CG: the tail pulls down, trim costs fuel and field
    assert trimmed.trim["tail_CL"][1] < 0.0 and trimmed.trim["trim_drag_counts"] > 0.0
    assert trimmed.block_fuel_kg > untrimmed.block_fuel_kg
    assert trimmed.tofl_m > untrimmed.tofl_m


@pytest.mark.slow
def test_trimmed_lattice_block_fuel_totals_match_finite_differences_for_the_wing_and_the_cg(
    fly_lattice, block_fuel_totals
):
    # every step of the difference is a new lattice; the comparison above reads only the result
    study, result = fly_lattice(CAMBERED_LATTICE, {"cg": 0.30})
    assert result.converged
    _, errors = block_fuel_totals(study.problem, wrt=WING_AND_CG)
    assert max(errors.values()) < 1e-5, errors
