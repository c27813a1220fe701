"""Provenance: what a result was computed with, in its JSON and its OpenMDAO record; resumes held to it.

The sweep's points are a cheap stand-in (as in ``test_sweep.py``), so the recorder, the metadata
and the resume refusal run for real in seconds.
"""

from __future__ import annotations

import json

import openmdao.api as om
import pytest

from cdadt.adapter.drivers import sweep as sweep_module
from cdadt.adapter.drivers.provenance_record import recorded_provenance
from cdadt.adapter.drivers.sweep import PointResult, SweepPlan, parts_directory, run_sweep, segment_files
from cdadt.cases import CaseError, load_case, read_case_table
from cdadt.cases.sweep import RESULTS, parse_sweep
from cdadt.provenance import NUMERIC_KEYS, build_provenance, case_hash, provenance_differences

AR = "ac|geom|wing|AR"
SWEEP = {"vary": {AR: {"lower": 8.0, "upper": 10.0, "n": 3}}}


@pytest.fixture
def fake_missions(monkeypatch):
    calls = []

    def evaluate(plan, point, inputs, comm=None):
        calls.append(point)
        values = dict.fromkeys(RESULTS, 1000.0 * inputs[AR])
        return PointResult(point, dict(inputs), values, True, 0.01)

    monkeypatch.setattr(sweep_module, "fly_point", evaluate)
    return calls


def plan(table=None) -> SweepPlan:
    return SweepPlan.create(table or read_case_table(), "<b738>", parse_sweep(SWEEP).validated())


# --- the provenance itself -------------------------------------------------------------------


def test_provenance_names_versions_plugins_model_case_command_and_time():
    case = load_case(model="parabolic_polar+viscous_lift")
    provenance = build_provenance(case, command=["run", "--model", "parabolic_polar+viscous_lift"])
    assert set(NUMERIC_KEYS) < set(provenance) and {"command", "utc_time"} < set(provenance)
    assert provenance["models_api"] == "1.1" and provenance["packages"]["numpy"]
    assert provenance["model"]["name"] == "parabolic_polar+viscous_lift"
    assert [part["name"] for part in provenance["model"]["parts"]] == ["parabolic_polar", "viscous_lift"]
    plugins = {entry["distribution"]: entry for entry in provenance["plugins"]}
    assert plugins["cdadt-polar"]["models"] == ["parabolic_polar"]
    assert plugins["cdadt-buildup"]["models"] == ["viscous_lift"] and plugins["cdadt-buildup"]["license"] == "MIT"
    assert provenance["command"] == "cdadt run --model parabolic_polar+viscous_lift"
    assert provenance["utc_time"].endswith("+00:00")
    json.dumps(provenance, allow_nan=False)  # every document that carries it is JSON


def test_the_case_hash_follows_what_is_flown_not_where_it_was_read():
    base = load_case()
    assert case_hash(base) == case_hash(load_case(settings=["title='renamed'"]))
    assert case_hash(base) != case_hash(load_case(settings=["mission.range_nmi=2000"]))
    assert case_hash(base) != case_hash(load_case(settings=["overrides.ac|geom|wing|AR=10.0"]))


def test_differences_name_what_changes_numbers_and_ignore_the_rest():
    old = build_provenance(load_case(), command=["sweep"])
    same = {**old, "command": "cdadt sweep --resume x.db", "utc_time": "2030-01-01T00:00:00+00:00"}
    assert provenance_differences(old, same) == []
    newer = json.loads(json.dumps(old))
    newer["packages"]["openmdao"] = "9.9"
    newer["plugins"][0]["version"] = "7.0"
    assert provenance_differences(old, newer) == ["openmdao: was 3.41.0, now 9.9", "cdadt-polar: was 0.1.0, now 7.0"]
    assert provenance_differences(None, old)[0].startswith("the record holds no provenance")


# --- in records and documents -----------------------------------------------------------------


def test_a_sweep_record_holds_its_provenance_for_case_reader(tmp_path, fake_missions):
    record = tmp_path / "study.db"
    outcome = run_sweep(record, plan(), command=["sweep", "--record", str(record)])
    options = om.CaseReader(str(record)).list_model_options(out_stream=None)["root"]
    assert options["provenance"] == outcome.provenance
    assert options["provenance"]["command"] == f"cdadt sweep --record {record}"
    assert options["provenance_history"] == [outcome.provenance]
    assert recorded_provenance(segment_files(record)[0]) == (True, outcome.provenance)


def test_a_resume_after_the_case_changed_is_refused_by_name_and_forced_records_both(tmp_path, fake_missions):
    record = tmp_path / "study.db"
    first = run_sweep(record, plan())
    plan_file = parts_directory(record) / "plan.json"
    document = json.loads(plan_file.read_text())
    document["table"].setdefault("mission", {})["range_nmi"] = 2000.0  # the case changed under the record
    plan_file.write_text(json.dumps(document))

    with pytest.raises(CaseError, match=r"--resume .*study.db: .*the resolved case: was sha256:.*segment-0.rank-0.db"):
        run_sweep(record)
    assert len(segment_files(record)) == 1  # refused before a segment was started

    said = []
    forced = run_sweep(record, force=True, progress=said.append)
    assert any(line.startswith("--force: resuming although the resolved case") for line in said)
    history = om.CaseReader(str(record)).list_model_options(out_stream=None)["root"]["provenance_history"]
    assert [entry["case_hash"] for entry in history] == [first.provenance["case_hash"], forced.provenance["case_hash"]]
    assert history[0]["case_hash"] != history[1]["case_hash"]


def test_a_resume_with_the_same_provenance_goes_on(tmp_path, fake_missions):
    record = tmp_path / "study.db"
    run_sweep(record, plan())
    assert run_sweep(record).computed == 0


def test_a_sweep_refuses_an_increment_before_any_point(tmp_path, fake_missions):
    table = read_case_table()
    table["model"] = {"name": "korn_wave"}
    with pytest.raises(CaseError, match=r"korn_wave is an increment .*use it as `parabolic_polar\+korn_wave`"):
        run_sweep(tmp_path / "study.db", plan(table))
    assert fake_missions == [] and list(tmp_path.iterdir()) == []  # no record left to block the next sweep


def test_sweep_json_carries_the_provenance_and_force_needs_resume(tmp_path, fake_missions, monkeypatch, capsys):
    from cdadt.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--vary", f"{AR}=8:10:2", "--record", "s.db", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert document["provenance"]["command"] == f"cdadt sweep --vary '{AR}=8:10:2' --record s.db --json"
    assert main(["sweep", "--force"]) == 1
    assert "--force goes with --resume" in capsys.readouterr().err


def test_check_json_carries_the_provenance(capsys):
    from cdadt.cli import main

    assert main(["check", "parabolic_polar", "--only", "model_name", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    provenance = document["provenance"]
    assert provenance["model"] is None and provenance["case_hash"] is None
    assert [(p["distribution"], p["models"]) for p in provenance["plugins"]] == [("cdadt-polar", ["parabolic_polar"])]
    assert set(provenance["packages"]) == {"python", "numpy", "scipy", "openmdao", "openconcept", "jax"}
