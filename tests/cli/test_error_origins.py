"""A refused value is blamed where the user gave it: ``--model``, the ``--set``, or the case file and its line."""

from __future__ import annotations

import pytest

from cdadt.cases import CaseError, load, optimize_case_path
from cdadt.cases.origins import Origins, line_of
from tests.cli.conftest import assert_refused

CASE = """\
title = "a case"

[model]
name = "vortex_latice"

[mission]
num_nodes = 4

[overrides]
"ac|geom|wing|AR" = "abc"
"""


@pytest.mark.parametrize("command", ["run", "optimize", "sweep"])
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "vortex_latice"], "--model vortex_latice: model.name: no installed loads model"),
        (
            ["--set", "overrides.ac|geom|wing|AR=abc"],
            "--set 'overrides.ac|geom|wing|AR=abc': overrides.ac|geom|wing|AR must be a number, got 'abc'",
        ),
        (["--set", "mission.num_nodes=4"], "--set 'mission.num_nodes=4': mission.num_nodes must be an odd integer"),
    ],
    ids=["--model", "--set override", "--set mission"],
)
def test_a_value_from_the_command_line_is_blamed_on_the_option_not_the_case_file(cdadt, command, args, message):
    case = [str(optimize_case_path())] if command == "optimize" else []
    vary = ["--vary", "ac|geom|wing|AR=9:10:2"] if command == "sweep" else []
    completed = cdadt(command, *case, *args, *vary)
    assert_refused(completed, message, as_json=False)
    assert ".toml" not in completed.err, completed.err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "model.no_such_option=1"], "--set 'model.no_such_option=1': model: parabolic_polar has no option"),
        (
            ["--model", "vortex_lattice", "--set", "model.spanwise_panels=0"],
            "--set 'model.spanwise_panels=0': model: vortex_lattice: spanwise_panels must be >= 1, got 0",
        ),
    ],
    ids=["unknown option", "refused option value"],
)
def test_a_model_option_from_the_command_line_is_blamed_on_its_set(cdadt, args, message):
    assert_refused(cdadt("run", *args), message, as_json=False)


def test_a_misspelled_model_is_answered_with_the_close_names(cdadt):
    completed = cdadt("run", "--model", "vortex_latice")
    assert_refused(completed, "did you mean vortex_lattice?", as_json=False)


@pytest.mark.parametrize(
    ("setting", "line", "message"),
    [
        (None, 7, "mission.num_nodes must be an odd integer"),
        ("mission.num_nodes=5", 10, "overrides.ac|geom|wing|AR must be a number"),
    ],
)
def test_a_value_from_the_case_file_is_blamed_on_the_file_and_its_line(tmp_path, setting, line, message):
    path = tmp_path / "mine.toml"
    path.write_text(CASE)
    with pytest.raises(CaseError) as refused:
        load(path, settings=[setting] if setting else [])
    assert str(refused.value).startswith(f"{path}, line {line}: {message}"), refused.value


def test_a_model_from_the_case_file_is_blamed_on_its_line(tmp_path, cdadt):
    path = tmp_path / "mine.toml"
    path.write_text(CASE.split("[mission]")[0])
    assert_refused(cdadt("run", str(path)), f"{path}, line 4: model.name: no installed loads model", as_json=False)


def test_a_later_set_of_the_same_key_is_the_one_blamed():
    origins = Origins.of("case.toml", model="parabolic_polar", settings=["model={cd0=1}", "model.cd0=x"])
    assert origins.where("model.cd0") == "--set 'model.cd0=x'"
    assert origins.where("model.name") == "--set 'model={cd0=1}'"
    assert origins.where("mission.range_nmi") == "case.toml"  # no such file: no line


def test_lines_are_found_under_headers_dotted_keys_and_array_tables():
    lines = ["[mission]", "climb.eas_kn = [1, 2]", "[[model.add]]", 'name = "korn_wave"', "[mission.cruise] # cruise"]
    text = "\n".join([*lines, "eas_kn = 3"])
    assert line_of(text, ["mission", "climb", "eas_kn"]) == 2
    assert line_of(text, ["model", "add", "name"]) == 4
    assert line_of(text, ["mission", "cruise"]) == 5
    assert line_of(text, ["mission", "cruise", "eas_kn"]) == 6
    assert line_of(text, ["mission", "descent"]) is None
