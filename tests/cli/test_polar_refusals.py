"""``cdadt polar`` under bad input: every refusal named, exit 1, one JSON document, no model evaluated."""

from __future__ import annotations

import os

import pytest

from tests.cli.conftest import assert_refused

REFUSALS = [
    (
        ["--wing", "-124,9,25,0.2"],
        "area must be positive, got -124.0",
    ),  # a value starting with '-' is the wing's, not an option
    (["--wing", "124.6,9.45,25"], "--wing must be four numbers S,AR,SWEEP,TAPER"),
    (["--wing", "124.6,9.45,25,0.159,1"], "--wing must be four numbers"),
    (["--wing", "124.6,9.45,inf,0.159"], "--wing must be four numbers"),
    (["--wing", "124.6,9.45,95,0.159"], "sweep must be between -90 and 90 degrees, got 95.0"),
    (["--mach", "x"], "argument --mach: must be a number, got 'x'"),
    (["--mach", "-0.5"], "--mach must be a finite number >= 0, got -0.5"),
    (["--mach", "nan"], "--mach must be a finite number >= 0, got nan"),
    (["--e", "0"], "--e must be a finite number > 0, got 0.0"),
    (["--e", "inf"], "--e must be a finite number > 0, got inf"),
    (["--e", "1e308"], "--e must be in (0, 1.5], got 1e+308"),
    (["--mach", "1e308"], "--mach must be at most 5, got 1e+308"),
    (["--plot", "polar.txt"], "the file name must end in .png, .pdf or .svg"),
    (["--plot", "/nonexistent/dir/polar.png"], "cannot write to '/nonexistent/dir'"),
    (["nope"], "no installed loads model is named 'nope'"),
    (
        ["parabolic_polar+vortex_lattice"],
        "vortex_lattice is a complete model, so it cannot be added to parabolic_polar",
    ),
    (["parabolic_polar++korn_wave"], "has an empty part"),
]


@pytest.mark.parametrize(("args", "message"), REFUSALS, ids=[message for _, message in REFUSALS])
@pytest.mark.parametrize("as_json", [True, False], ids=["json", "table"])
def test_refused_before_a_model_is_evaluated(cdadt, args, message, as_json):
    models = [] if not args[0].startswith("-") else ["parabolic_polar"]  # a MODEL argument, or the polar
    completed = cdadt("polar", *models, *args, *(["--json"] if as_json else []))
    assert_refused(completed, message, as_json=as_json)
    if as_json:
        document = completed.document()
        assert document["models"] is None and document["wing"] is None


def test_an_option_without_its_value_is_a_usage_error_with_its_document(cdadt):
    completed = cdadt("polar", "--wing", "--json")
    assert completed.status == 2 and "argument --wing: expected one argument" in completed.err
    assert "expected one argument" in completed.document()["error"]


def test_a_plot_path_that_is_a_fifo_is_refused_before_any_model_runs(cdadt, tmp_path):
    os.mkfifo(tmp_path / "polar.png")
    assert_refused(
        cdadt("polar", "parabolic_polar", "--plot", "polar.png"), "exists and is not a regular file", as_json=False
    )
