"""``cdadt check`` under bad input: a refused option is exit 1, one JSON document; a bad name, that model's failure."""

from __future__ import annotations

import pytest

from tests.cli.conftest import assert_refused

REFUSALS = [
    (["--jobs", "0"], "argument --jobs: must be at least 1, got 0"),
    (["--jobs", "two"], "argument --jobs: must be a whole number, got 'two'"),
    (["--only", "nonexistent"], "argument --only: no check is named 'nonexistent'; see cdadt check --list"),
    (["--only", ","], "argument --only: no check is named ','"),
    (["--timeout", "0"], "argument --timeout: must be a finite number of seconds greater than 0, got '0'"),
    (["--timeout", "nan"], "argument --timeout: must be a finite number of seconds greater than 0, got 'nan'"),
    (["--timeout", "soon"], "argument --timeout: must be a number of seconds, got 'soon'"),
]


@pytest.mark.parametrize(("args", "message"), REFUSALS, ids=[message for _, message in REFUSALS])
@pytest.mark.parametrize("as_json", [True, False], ids=["json", "table"])
def test_a_refused_option_is_exit_1_before_any_worker_starts(cdadt, args, message, as_json):
    completed = cdadt("check", "parabolic_polar", *args, *(["--json"] if as_json else []))
    assert_refused(completed, message, as_json=as_json)
    assert "[1/1]" not in completed.err  # no model was checked
    if as_json:
        assert completed.document()["models"] is None


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("parabolic_polar++korn_wave", "model.name must be a model name, or model names joined by '+'"),
        ("+parabolic_polar", "model.name must be a model name"),
        ("parabolic_polar+parabolic_polar", "'parabolic_polar' appears more than once"),
    ],
)
def test_a_bad_model_name_is_that_models_failure_with_the_words_run_uses(cdadt, name, message):
    completed = cdadt("check", name, "--json")
    assert completed.status == 1
    (model,) = completed.document()["models"]
    assert model["model"] == name and model["passed"] is False
    assert message in model["checks"][0]["message"]
    run = cdadt("run", "--model", name, "--json")
    assert run.status == 1 and message in run.document()["error"]


def test_a_malformed_command_line_is_a_usage_error_with_its_document(cdadt):
    completed = cdadt("check", "--only", "--json")
    assert completed.status == 2 and "expected at least one argument" in completed.err
    assert "--only" in completed.document()["error"]
