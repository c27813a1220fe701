"""The ``[optimize]`` case section: bands, constraints and driver settings, refused by name before anything runs."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from cdadt.cases import Band, CaseError, load_case, optimize_case_path, parse_band, read_case_table
from cdadt.cases.case import parse_case


def wing_case(*settings: str):
    return load_case(optimize_case_path(), settings=list(settings))


def test_shipped_wing_case_reads_completely():
    settings = wing_case().optimize
    assert settings.objective == "block_fuel"
    assert list(settings.design) == [
        "ac|geom|wing|S_ref",
        "ac|geom|wing|AR",
        "ac|geom|wing|c4sweep",
        "ac|geom|wing|taper",
    ]
    assert settings.design["ac|geom|wing|S_ref"] == Band(100.0, 160.0, "m**2")
    assert settings.constraints["span"] == Band(None, 36.0, "m")
    assert settings.constraints["tofl"].upper == pytest.approx(1600.0)
    assert {f"{p}_throttle" for p in ("climb", "cruise", "descent")} <= set(settings.constraints)
    assert settings.driver.optimizer == "SLSQP"


def test_a_case_without_the_section_has_none():
    assert load_case().optimize is None


@pytest.mark.parametrize(
    ("entry", "require", "expected"),
    [
        ({"lower": 7, "upper": 12}, "both", Band(7.0, 12.0, None)),
        ({"lower": 1, "upper": 2, "units": "ft"}, "both", Band(1.0, 2.0, "ft")),
        ({"upper": 36.0, "units": "m"}, "either", Band(None, 36.0, "m")),
        ({"lower": -1.0}, "either", Band(-1.0, None, None)),
    ],
)
def test_parse_band_reads_bands(entry, require, expected):
    assert parse_band("x", entry, require=require) == expected


@pytest.mark.parametrize(
    ("entry", "require", "message"),
    [
        (7.0, "both", "x must be a table"),
        ({"lower": 7}, "both", "x needs both lower and upper; upper missing"),
        ({}, "either", "x needs a lower or an upper limit"),
        ({"lower": 2, "upper": 1}, "both", "x: lower (2.0) must be below upper (1.0)"),
        ({"lower": 1, "upper": 1}, "both", "x: lower (1.0) must be below upper (1.0)"),
        ({"lower": "1", "upper": 2}, "both", "x.lower must be a number, got '1'"),
        ({"lower": float("nan"), "upper": 2}, "both", "x.lower must be finite, got nan"),
        ({"lower": True, "upper": 2}, "both", "x.lower must be a number, got True"),
        ({"lower": 1, "upper": 2, "units": ""}, "both", "x.units must be a non-empty unit string"),
        ({"lower": 1, "upper": 2, "start": 1.5}, "both", "unknown key 'x.start'; allowed here: lower, upper, units"),
    ],
)
def test_parse_band_refuses_bad_bands_by_name(entry, require, message):
    with pytest.raises(ValueError, match="^" + re.escape(message)):
        parse_band("x", entry, require=require)


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("optimize.objective='range'", "optimize.objective must be one of block_fuel, total_fuel, mtow, oew"),
        ("optimize.design.ac|geom|wing|MAC={lower=1, upper=2}", "optimize.design.ac|geom|wing|MAC is not a scalar"),
        (
            "optimize.design.ac|propulsion|num_engines={lower=1, upper=4}",
            "optimize.design.ac|propulsion|num_engines counts something (an integer)",
        ),
        ("optimize.design.ac|geom|wing|AR={lower=7}", "optimize.design.ac|geom|wing|AR needs both lower and upper"),
        ("optimize.design.ac|geom|wing|AR=[7, 12]", "optimize.design.ac|geom|wing|AR must be a table"),
        ("optimize.constraints.range={upper=3000}", "optimize.constraints.range is not a quantity"),
        ("optimize.constraints.span={}", "optimize.constraints.span needs a lower or an upper limit"),
        ("optimize.driver.optimizer='COBYLA'", "optimize.driver.optimizer must be one of SLSQP, trust-constr"),
        ("optimize.driver.maxiter=0", "optimize.driver.maxiter must be an integer from 1 to 10000, got 0"),
        ("optimize.driver.tol=-1", "optimize.driver.tol must be positive, got -1.0"),
        ("optimize.driver.design_scaling='log'", "optimize.driver.design_scaling must be one of band, none"),
        ("optimize.driver.seed=1", "unknown key 'optimize.driver.seed'"),
        ("optimize.start=1", "unknown key 'optimize.start'"),
    ],
)
def test_bad_optimize_section_is_refused_by_name(setting, message):
    with pytest.raises(CaseError, match="b738_wing.toml: " + re.escape(message)):
        wing_case(setting)


def test_empty_design_is_refused():
    table = read_case_table(optimize_case_path())
    table["optimize"]["design"] = {}
    with pytest.raises(CaseError, match="optimize.design needs at least one band"):
        parse_case(table, "case")


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "optimize.design.ac|geom|wing|AR={lower=10, upper=12}",
            r"optimize.design.ac\|geom\|wing\|AR: the start 9.45 \(the case's value\) lies outside the band \[10, 12\]",
        ),
        (
            "optimize.design.ac|geom|wing|S_ref={lower=1000, upper=1300, units='ft**2'}",
            r"the start 1341.18 ft\*\*2 \(the case's value\) lies outside the band \[1000, 1300\]",
        ),
        ("optimize.design.ac|geom|wing|S_ref={lower=1, upper=200, units='m'}", "'m' cannot be converted to 'm\\*\\*2'"),
        ("optimize.design.ac|geom|wing|AR={lower=7, upper=12, units='m'}", "is dimensionless and takes no units"),
        ("optimize.constraints.tofl={upper=5000, units='kg'}", "'kg' cannot be converted to 'm'"),
        ("optimize.constraints.span={upper=36, units='furlongs'}", "'furlongs' is not a unit OpenMDAO knows"),
        ("optimize.constraints.block_fuel={upper=20000}", "block_fuel is the objective; it cannot also be constrained"),
    ],
)
def test_units_and_start_are_checked_before_anything_is_built(setting, message):
    from cdadt.adapter.drivers.optimize import OptimizationStudy

    with pytest.raises(CaseError, match=message):
        OptimizationStudy(wing_case(setting))


def test_a_case_without_the_section_cannot_be_optimized():
    from cdadt.adapter.drivers.optimize import OptimizationStudy

    with pytest.raises(CaseError, match=r"has no \[optimize\] section"):
        OptimizationStudy(load_case())


def test_cli_rejects_a_bad_case_with_exit_1_before_flying(tmp_path):
    completed = subprocess.run(
        [sys.executable, "-m", "cdadt", "optimize", "--json", "--set", "optimize.driver.optimizer='nope'"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert completed.returncode == 1
    assert "optimize.driver.optimizer must be one of SLSQP, trust-constr, got 'nope'" in completed.stderr
    document = json.loads(completed.stdout)  # under --json a refusal is still one document
    assert document["success"] is False and document["baseline"] is None
    assert "optimize.driver.optimizer must be one of" in document["error"]
    assert "stage 1/3" not in completed.stderr


def test_wing_span_component_has_exact_partials():
    import numpy as np
    import openmdao.api as om

    from cdadt.adapter.drivers.optimize import WingSpanComp

    problem = om.Problem(reports=False)
    problem.model.add_subsystem("span", WingSpanComp())
    problem.setup(force_alloc_complex=True)
    problem.set_val("span.S_ref", 124.6)
    problem.set_val("span.AR", 9.45)
    problem.run_model()
    assert problem.get_val("span.span").item() == pytest.approx(np.sqrt(124.6 * 9.45), rel=1e-15)
    data = problem.check_partials(method="cs", out_stream=None)
    for entry in data["span"].values():
        assert entry["rel error"].forward < 1e-12


def test_a_failed_design_is_named_in_the_error():
    from cdadt.adapter.drivers.backoff import FailedDesignError

    error = FailedDesignError({"ac|geom|wing|AR": 11.5, "ac|geom|wing|S_ref": 130.25}, "the mission did not converge")
    assert str(error) == (
        "the optimizer could not back off from a failed design (ac|geom|wing|AR = 11.5, "
        "ac|geom|wing|S_ref = 130.25): the mission did not converge"
    )
    assert error.design == {"ac|geom|wing|AR": 11.5, "ac|geom|wing|S_ref": 130.25}


def test_progress_line_names_the_worst_constraint_and_failures():
    from cdadt.adapter.drivers.backoff import Evaluation
    from cdadt.cli.optimize_command import _progress_line

    good = Evaluation(3, 2, {}, 14769.4012, 9.29e-3, "tofl")
    assert _progress_line(good, "block_fuel") == (
        "evaluation   3  iteration   2  block_fuel 14,769.401  worst violation 9.29e-03 (tofl)"
    )
    failed = Evaluation(4, 2, {}, float("nan"), float("nan"), None, "the mission did not converge: ...")
    assert _progress_line(failed, "block_fuel").endswith("FAILED, backing off: the mission did not converge: ...")
