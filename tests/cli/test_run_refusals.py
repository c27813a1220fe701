"""``cdadt run`` with case files that are not cases, and models that cannot be flown: refused at once, by name."""

from __future__ import annotations

import os

import pytest

from tests.cli.conftest import assert_refused


@pytest.mark.parametrize(
    ("case", "args", "message"),
    [
        ("/dev/zero", [], "case file '/dev/zero' is not a regular file"),
        ("fifo", [], "is not a regular file (a device, FIFO or socket)"),
        ("string-model", ["--model", "vortex_lattice"], "model must be a table, got 'vortex_lattice'"),
        ("string-model", [], "model must be a table, got 'vortex_lattice'"),
        ("nested-add", [], "model.add[0].add: an increment has no increments of its own"),
        (
            None,
            ["--model", "parabolic_polar+vortex_lattice"],
            "vortex_lattice is a complete model, so it cannot be added to parabolic_polar",
        ),
        (None, ["--set", "solver.maxiter=2147483648"], "solver.maxiter must be an integer from 1 to 1000"),
        (None, ["--set", "mission.range_nmi=1e400"], "mission.range_nmi must be finite, got inf"),
        (None, ["--set", "x=" + "[" * 3000 + "]" * 3000], "--set value nests tables or arrays too deeply"),
        (None, ["--plot", "/dev/null"], "--plot '/dev/null' exists and is not a regular file"),
        (
            None,
            ["--model", "korn_wave"],
            "korn_wave is an increment (drag added to a complete model's), not a model a mission can fly",
        ),
        (
            None,
            ["--model", "viscous_lift+korn_wave"],
            "viscous_lift is an increment (drag added to a complete model's)",
        ),
        (None, ["--set", "mission.cruise_altitude_ft=1e6"], "mission.cruise_altitude_ft must be at most 65,616 ft"),
        ("empty name", [], "the case file name is empty"),
    ],
    ids=[
        "device",
        "fifo",
        "model string with --model",
        "model string",
        "nested add",
        "complete increment",
        "huge maxiter",
        "infinite range",
        "deep --set",
        "plot to a device",
        "an increment alone",
        "an increment as the base",
        "above the atmosphere",
        "empty case name",
    ],
)
def test_refused_before_the_mission(cdadt, tmp_path, case, args, message):
    path = tmp_path / "case.toml"
    if case == "fifo":
        os.mkfifo(path)
    elif case == "string-model":
        path.write_text('model = "vortex_lattice"\n')
    elif case == "nested-add":
        path.write_text('[[model.add]]\nname = "korn_wave"\n[[model.add.add]]\nname = "viscous_lift"\n')
    where = [] if case is None else [{"/dev/zero": "/dev/zero", "empty name": ""}.get(case, str(path))]
    assert_refused(cdadt("run", *where, *args, "--json"), message, as_json=True)


def test_a_byte_order_mark_before_the_first_key_is_read_as_the_editor_meant(tmp_path):
    from cdadt.cases import load_case

    path = tmp_path / "case.toml"
    path.write_text("\ufefftitle = 'saved on Windows'\n[mission]\nnum_nodes = 3\n", encoding="utf-8")
    case = load_case(path)
    assert case.title == "saved on Windows" and case.mission.num_nodes == 3
