"""Optimizing a trimmed aircraft: the static-margin and tail-lift constraints, the CG as a design variable."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from cdadt.adapter.drivers.optimize import OptimizationStudy
from cdadt.adapter.drivers.trim_responses import TrimResponsesComp
from cdadt.cases import PHASES, CaseError, parse_case, read_case_table

CASE = str(resources.files("cdadt.cases").joinpath("b738_trim_wing.toml"))
CAMBERED = {"name": "parabolic_polar", "cm0": -0.02, "x_ac": 0.34}
DESIGN = ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper", "ac|trim|cg_mac")


def _table(model=None, nodes=3):
    table = read_case_table(CASE)
    table["mission"]["num_nodes"] = nodes
    if model is not None:
        table["model"] = dict(model)
    return table


def test_the_shipped_trimmed_wing_case_reads_its_trimmed_design_and_constraints():
    case = parse_case(read_case_table(CASE), CASE)
    assert case.model.name == "vortex_lattice" and case.trim.cg == 0.30
    assert "ac|trim|cg_mac" in case.optimize.design
    assert case.optimize.constraints["static_margin"].lower == 0.25
    tail = case.optimize.constraints["tail_CL"]
    assert (tail.lower, tail.upper) == (-0.5, 0.5)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda t: t.pop("trim"), r"optimize.design.ac\|trim\|cg_mac needs a trimmed mission: add a \[trim\] section"),
        (
            lambda t: (t.pop("trim"), t["optimize"]["design"].pop("ac|trim|cg_mac")),
            "optimize.constraints.static_margin needs a trimmed mission",
        ),
        (
            lambda t: t["trim"].update(cg=0.8),
            r"the start 0.8 \(the case's trim.cg\) lies outside the band \[0.15, 0.7\]",
        ),
    ],
    ids=["cg-untrimmed", "margin-untrimmed", "cg-start-outside"],
)
def test_trimmed_design_and_constraints_are_refused_by_name_before_anything_is_built(change, message):
    table = _table(CAMBERED)
    change(table)
    with pytest.raises(CaseError, match=message):
        OptimizationStudy(parse_case(table, "trimmed.toml"))


@pytest.mark.parametrize(
    ("band", "message"),
    [
        ({"lower": 0.1, "upper": 2.5}, r"must lie in \(-1, 2\) mean aerodynamic chords"),
        ({"lower": 0.1, "upper": 0.5, "units": "m"}, "the CG is in mean aerodynamic chords and takes no units"),
    ],
)
def test_a_bad_cg_band_is_refused_by_name(band, message):
    table = _table(CAMBERED)
    table["optimize"]["design"]["ac|trim|cg_mac"] = band
    with pytest.raises(CaseError, match=message):
        parse_case(table, "trimmed.toml")


def test_a_static_margin_constraint_refuses_a_model_whose_centre_has_no_derivatives():
    from cdadt.models import AerodynamicLoads
    from cdadt_polar import PolarLoads

    class NoSlopeGradients(PolarLoads):
        model_name = "without_slope_gradients"
        moment_slope_gradients = AerodynamicLoads.moment_slope_gradients

    with pytest.raises(CaseError, match="static_margin has no gradient: model 'without_slope_gradients' offers no"):
        OptimizationStudy(parse_case(_table(CAMBERED), "trimmed.toml"), model=NoSlopeGradients)


def test_the_responses_stack_every_flight_phase_with_identity_partials():
    import openmdao.api as om

    problem = om.Problem(reports=False)
    problem.model.add_subsystem("stack", TrimResponsesComp(num_nodes=3), promotes=["*"])
    problem.setup()
    for index, phase in enumerate(PHASES):
        problem.set_val(f"static_margin_{phase}", [index, index + 0.1, index + 0.2])
    problem.run_model()
    assert problem.get_val("static_margin")[3:6].tolist() == [1.0, 1.1, 1.2]
    data = problem.check_partials(method="fd", out_stream=None)["stack"]
    assert max(np.max(np.abs(entry["J_fwd"] - entry["J_fd"])) for entry in data.values()) < 1e-8


@pytest.mark.slow
def test_the_trimmed_constraints_totals_match_central_differences(fd_error):
    study = OptimizationStudy(parse_case(_table(CAMBERED), "trimmed.toml"))
    assert study.run().converged
    problem = study.problem
    of = ["trim_responses.static_margin", "trim_responses.tail_CL"]
    data = problem.check_totals(
        of=of, wrt=list(DESIGN), method="fd", form="central", step=1e-6, step_calc="rel", out_stream=None
    )
    for (response, name), entry in data.items():
        analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
        step = 1e-6 * abs(float(problem.get_val(name).item()))
        scale = max(np.max(np.abs(entry["J_fd"])), 1e-8)
        assert fd_error(analytic, entry["J_fd"], problem.get_val(response), step, scale=scale) < 1e-5, (response, name)


@pytest.mark.slow
def test_a_polar_trimmed_wing_optimization_moves_the_cg_aft_until_the_static_margin_binds():
    study = OptimizationStudy(parse_case(_table(CAMBERED), "trimmed.toml"))
    result = study.optimize()
    assert result.success, result.message
    margin = result.constraints["static_margin"]
    assert margin.active and margin.final == pytest.approx(0.25, abs=1e-6)
    assert result.design["ac|trim|cg_mac"].final > result.design["ac|trim|cg_mac"].initial
    assert result.optimum.trim["static_margin"] == pytest.approx(0.25, abs=1e-6)
    low, high = result.optimum.trim["tail_CL"]
    assert -0.5 - 1e-6 <= low <= high <= 0.5 + 1e-6
    assert result.objective_final < result.objective_initial


@pytest.mark.slow
def test_the_shipped_trimmed_wing_optimization_converges_with_the_lattice_and_its_static_margin_met():
    # the shipped case, its model (vortex_lattice), at 3 nodes per phase for the test's time (~90 s)
    study = OptimizationStudy(parse_case(_table(), CASE))
    result = study.optimize()
    assert result.model == "vortex_lattice"
    assert result.success, result.message
    margin = result.constraints["static_margin"]
    assert margin.final >= 0.25 - 1e-6 and margin.active
    assert result.optimum.converged and result.optimum.trim["static_margin"] >= 0.25 - 1e-6
    assert result.design["ac|trim|cg_mac"].final > 0.30  # the CG goes aft until the margin binds
    assert result.objective_final < result.objective_initial
