"""Trimmed flight: the wing and tail share the lift so the moment about the CG vanishes; exact partials."""

from __future__ import annotations

import warnings

import numpy as np
import openmdao.api as om
import pytest

from cdadt.adapter.mission.aircraft import JetTransportAircraft, aircraft_factory
from cdadt.adapter.trim import TRIM_INPUTS, TailSettings, TrimmedLoadsComp
from cdadt.adapter.trim.relations import half_chord_sweep, lift_curve_slope, mean_aerodynamic_chord
from cdadt.cases import CaseError, load_case, parse_case, read_case_table
from cdadt.models import TrapezoidalPlanform
from cdadt_polar import PolarLoads

CAMBERED_POLAR = PolarLoads.configured(cm0=-0.05, x_ac=0.3)
POINTS = {
    "fltcond|CL": [0.45, 0.55, 0.7],
    "CD0": [0.018, 0.019, 0.02],
    "fltcond|M": [0.3, 0.6, 0.78],
    "fltcond|h": [1000.0, 5000.0, 10000.0],
    "fltcond|q": [5e3, 9e3, 11e3],
    "ac|geom|wing|S_ref": 124.6,
    "ac|geom|wing|AR": 9.45,
    "ac|geom|wing|c4sweep": 25.0,
    "ac|geom|wing|taper": 0.159,
    "ac|aero|polar|e": 0.801,
    "ac|geom|hstab|S_ref": 32.78,
    "ac|geom|hstab|c4_to_wing_c4": 17.9,
    "ac|trim|cg_mac": 0.2,
    "ac|trim|cg_travel_mac": 0.12,  # the static margin is the aft CG's, 0.32
}


def _problem(model, tail=None):
    problem = om.Problem(reports=False)
    tail = TailSettings() if tail is None else tail
    component = TrimmedLoadsComp(num_nodes=3, model=model, workspace=model.new_workspace(), tail=tail)
    problem.model.add_subsystem("trim", component, promotes=["*"])
    problem.setup()
    for name, value in POINTS.items():
        problem.set_val(name, value)
    problem.run_model()
    return problem


def _lattice():
    from cdadt_openavl import OpenAVLLoads
    from cdadt_openavl.lattice import chebyshev_samples

    # a coarse lattice: every perturbed wing of the check is a new lattice solve
    coarse = {"chordwise_panels": 4, "spanwise_panels": 10, "mach_samples": chebyshev_samples(0.0, 0.9, 5)}
    return OpenAVLLoads.configured(section_cm0=-0.03, **coarse)


@pytest.mark.parametrize(
    ("make", "tail"),
    [(lambda: CAMBERED_POLAR, None), (lambda: CAMBERED_POLAR, TailSettings(downwash_gradient=0.4)), (_lattice, None)],
    ids=["polar", "polar-given-downwash", "lattice"],
)
@pytest.mark.slow
def test_partials_match_finite_differences_and_undeclared_ones_are_zero(make, tail):
    problem = _problem(make(), tail)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = problem.check_partials(method="fd", form="central", step=1e-6, step_calc="rel_avg", out_stream=None)
    declared = {(of, wrt) for of, wrt in problem.model.trim._declared_partials_patterns}
    assert ("static_margin", "ac|geom|wing|AR") in declared  # both models offer their moment slope's derivatives
    for (of, wrt), entry in data["trim"].items():
        if of == "neutral_point":
            continue  # for reporting only: no partials
        estimate = entry["J_fd"]
        analytic = entry.get("J_fwd", np.zeros_like(estimate))
        scale = max(np.max(np.abs(estimate)), np.max(np.abs(analytic)), 1e-6 * np.max(np.abs(problem[of])))
        assert np.max(np.abs(analytic - estimate)) <= 2e-6 * scale, (of, wrt)
    # truthful sparsity: an input no partial is declared for does not move the output
    for wrt in POINTS:
        before = {of: problem.get_val(of).copy() for of in ("drag", "CL_wing", "CL_tail", "static_margin")}
        value = problem.get_val(wrt).copy()
        problem.set_val(wrt, value * (1.0 + 1e-4) + 1e-4)
        problem.run_model()
        for of, old in before.items():
            if (of, wrt) not in declared:
                assert np.array_equal(problem.get_val(of), old), (of, wrt)
        problem.set_val(wrt, value)
        problem.run_model()


def test_the_trim_balances_lift_and_the_moment_about_the_cg():
    problem = _problem(CAMBERED_POLAR)
    cl, wing, tail = (problem.get_val(name) for name in ("fltcond|CL", "CL_wing", "CL_tail"))
    sigma = 0.9 * 32.78 / 124.6
    np.testing.assert_allclose(wing + sigma * tail, cl, rtol=1e-13)
    chord, _ = mean_aerodynamic_chord(124.6, 9.45, 0.159)
    assert chord == pytest.approx(TrapezoidalPlanform(124.6, 9.45, 25.0, 0.159).mean_aerodynamic_chord, rel=1e-14)
    cg = 0.2
    moment = -0.05 + (0.25 - 0.3) * wing + wing * (cg - 0.25) - sigma * tail * (17.9 / chord - (cg - 0.25))
    np.testing.assert_allclose(moment, 0.0, atol=1e-13)
    assert np.all(tail < 0.0)  # a forward CG and a nose-down camber moment: the tail pulls down
    # the trimmed drag exceeds the wing's drag at the flight CL: the trim drag
    untrimmed = 0.019 + np.array(cl) ** 2 / (np.pi * 0.801 * 9.45)
    trimmed = problem.get_val("drag") / (np.array(POINTS["fltcond|q"]) * 124.6) - (np.array(POINTS["CD0"]) - 0.019)
    assert np.all(trimmed > untrimmed)


def test_the_static_margin_is_the_neutral_point_less_the_aft_cg():
    problem = _problem(CAMBERED_POLAR, TailSettings(downwash_gradient=0.4))
    mach = np.array(POINTS["fltcond|M"])
    wing_slope = lift_curve_slope(9.45, half_chord_sweep(25.0, 9.45, 0.159), mach)
    tail_slope = lift_curve_slope(6.16, half_chord_sweep(30.0, 6.16, 0.203), mach)
    chord, _ = mean_aerodynamic_chord(124.6, 9.45, 0.159)
    volume = 32.78 * 17.9 / (124.6 * chord)
    expected = 0.3 + 0.9 * volume * tail_slope / wing_slope * (1.0 - 0.4)
    np.testing.assert_allclose(problem.get_val("neutral_point"), expected, rtol=1e-12)
    np.testing.assert_allclose(problem.get_val("static_margin"), expected - 0.32, rtol=1e-12)
    assert np.all(np.diff(wing_slope) > 0.0) and np.all((4.0 < wing_slope) & (wing_slope < 7.0))  # per radian


def test_a_model_without_moment_gradients_is_refused_by_name():
    class NoMoments(PolarLoads):
        model_name = "without_moments"
        MOMENT_DEPENDS_ON = ()

    with pytest.raises(TypeError, match="'without_moments' offers no pitching-moment gradients"):
        TrimmedLoadsComp(num_nodes=1, model=NoMoments)


def test_a_trim_case_with_a_model_without_moments_is_refused_by_name_before_anything_is_built():
    from cdadt.adapter import Study

    class NoMoments(PolarLoads):
        model_name = "without_moments"
        MOMENT_DEPENDS_ON = ()

    table = read_case_table()
    table["trim"] = {"cg": 0.3}
    with pytest.raises(CaseError, match=r"\[trim\].*'without_moments' offers no pitching-moment gradients"):
        Study(parse_case(table, "trimmed.toml"), model=NoMoments)
    assert Study(parse_case(table, "trimmed.toml")).model is PolarLoads  # the polar has moment gradients


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ({}, "trim.cg is required"),
        ({"cg": 0.3, "tail_area": 30.0}, "unknown key 'trim.tail_area'"),
        ({"cg": 2.5}, r"trim.cg must lie in \(-1, 2\), got 2.5"),
        ({"cg": "aft"}, "trim.cg must be a finite number"),
        ({"cg": 0.3, "downwash_gradient": 1.0}, r"trim.downwash_gradient must lie in \[0, 1\)"),
        ({"cg": 0.3, "tail_efficiency": 0.0}, r"trim.tail_efficiency must lie in \(0, 1.2\]"),
        ({"cg": [0.3, 0.2]}, r"trim.cg's range must be \[forward, aft\], forward first, got \[0.3, 0.2\]"),
        ({"cg": [0.1, 0.2, 0.3]}, r"trim.cg must be one CG or its \[forward, aft\] range, got a list of 3"),
        ({"cg": [0.1, "aft"]}, "trim.cg must be a finite number, got 'aft'"),
        ({"cg": [0.1, 2.0]}, r"trim.cg must lie in \(-1, 2\), got 2.0"),
    ],
)
def test_a_bad_trim_section_is_named(section, message):
    table = read_case_table()
    table["trim"] = section
    with pytest.raises(CaseError, match=message):
        parse_case(table, "trimmed.toml")


def test_a_cg_range_is_flown_at_the_forward_cg_with_its_travel_to_the_aft_one():
    table = read_case_table()
    table["trim"] = {"cg": [0.12, 0.32]}
    trim = parse_case(table, "trimmed.toml").trim
    assert (trim.cg, trim.cg_aft, trim.cg_travel) == (0.12, 0.32, pytest.approx(0.20, abs=1e-15))
    table["trim"] = {"cg": 0.3}
    assert parse_case(table, "trimmed.toml").trim.cg_travel == 0.0


def test_an_untrimmed_case_builds_the_aircraft_exactly_as_before():
    case = load_case()
    assert case.trim is None
    factory = aircraft_factory(PolarLoads)
    assert set(factory.keywords) == {"loads_model", "workspace"}  # no trim option is even passed
    assert JetTransportAircraft(loads_model=PolarLoads).options["trim"] is None
    trimmed = aircraft_factory(PolarLoads, trim=TailSettings())
    assert trimmed.keywords["trim"] == TailSettings()
    assert TRIM_INPUTS["cg"][0].startswith("ac|")  # promoted to every phase with the aircraft data


def test_the_shipped_trimmed_case_loads_and_flies_the_lattice():
    from importlib import resources

    case = load_case(str(resources.files("cdadt.cases").joinpath("b738_trim.toml")))
    assert case.trim is not None and case.trim.cg == 0.30
    assert case.model.name == "vortex_lattice"
    assert case.aircraft_inputs() == load_case().aircraft_inputs()  # the B738 data, untouched


@pytest.mark.slow
def test_a_trimmed_polar_mission_converges_and_differs_from_the_untrimmed_one():
    from cdadt.adapter import run_study

    table = read_case_table()
    table["model"] = {"name": "parabolic_polar", "cm0": -0.02, "x_ac": 0.34}
    table["mission"]["num_nodes"] = 3  # a comparison, not a published number
    untrimmed = run_study(parse_case(table, "untrimmed.toml"))
    table["trim"] = {"cg": 0.30}
    trimmed = run_study(parse_case(table, "trimmed.toml"))
    assert trimmed.converged and untrimmed.converged
    # the aerodynamic centre lies aft of the CG: the tail pulls down and costs fuel
    assert trimmed.block_fuel_kg > untrimmed.block_fuel_kg


def test_without_the_moment_slopes_derivatives_the_static_margin_is_for_reporting_only():
    from cdadt.models import AerodynamicLoads
    from cdadt.models.contract import moment_slope_problem

    class NoSlopeGradients(PolarLoads):
        model_name = "without_slope_gradients"
        moment_slope_gradients = AerodynamicLoads.moment_slope_gradients

    assert "'without_slope_gradients' offers no derivatives of its moment slope" in moment_slope_problem(
        NoSlopeGradients
    )
    assert moment_slope_problem(PolarLoads) is None
    problem = _problem(NoSlopeGradients)
    declared = {of for of, _ in problem.model.trim._declared_partials_patterns}
    assert "static_margin" not in declared and "drag" in declared
    assert np.all(problem.get_val("static_margin") > 0.0)  # still reported
