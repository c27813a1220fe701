"""``cdadt sweep`` under bad input: every refusal named, exit 1, one JSON document, nothing left behind.

The missions are replaced by a cheap stand-in (``fly_point``) where a test needs a sweep to run,
so the DOE driver, the record and resuming are real and take milliseconds.
"""

from __future__ import annotations

import json
import math
import os

import pytest

from cdadt.adapter.drivers import sweep as sweep_module
from cdadt.adapter.drivers.sweep import PointResult
from cdadt.cases.sweep import RESULTS
from tests.cli.conftest import assert_refused

AR = "ac|geom|wing|AR"
TWO = f"{AR}=9:10:2"


@pytest.fixture
def fake_missions(monkeypatch):
    """Points whose numbers are a smooth function of the inputs, flown without a mission."""

    def fly(plan, point, inputs, comm=None):
        values = dict.fromkeys(RESULTS, math.nan)
        values.update(mtow_kg=7e4, oew_kg=4e4, block_fuel_kg=2e4 - 300 * inputs.get(AR, 9.45))
        values.update(total_fuel_kg=2.3e4, tofl_m=1500.0, span_m=34.0)
        return PointResult(point, dict(inputs), values, True, 0.01)

    monkeypatch.setattr(sweep_module, "fly_point", fly)


REFUSALS = [
    (["--jobs", "0"], "argument --jobs: must be at least 1, got 0"),
    (["--jobs", "x"], "argument --jobs: must be a whole number, got 'x'"),
    (["--vary", TWO, "--vary", TWO, "--record", "dup.db"], f"{AR} is varied more than once"),
    (["--samples", "lhs:2", "--vary", f"{AR}=8:10:7"], "n = 7 is a number of levels, which a Latin hypercube"),
    (["--vary", f"{AR}=8:10:1"], f"--vary {AR}.n must be an integer from 2 to 100000, got 1"),
    (["--vary", f"{AR}=8:10:2.5"], f"--vary {AR}: N must be a whole number of levels, got '2.5'"),
    (["--vary", f"{AR}=10:8:3"], "lower must be below upper"),
    (["--vary", f"{AR}=-1:8:3"], f"--vary {AR} must be positive, got -1.0"),
    (["--vary", "ac|aero|polar|e=0.5:2:3"], "ac|aero|polar|e must be in (0, 1.5], got 2.0"),
    (["--vary", "ac|geom|wing|bogus=1:2:2"], "'ac|geom|wing|bogus' is not an aircraft input"),
    (["--vary", f"{AR}=1:2:1000", "--vary", "ac|geom|wing|taper=0.1:0.9:1000"], "the sweep has 1,000,000 points"),
    (["--samples", "lhs:2", "--vary", f"{AR}=8:10", "--seed", "-1"], "--seed must be an integer from 0 to 4294967295"),
    (["--samples", "lhs:2", "--vary", f"{AR}=8:10", "--seed", "4294967296"], "--seed must be an integer from 0"),
    (["--samples", "lhs:2", "--vary", f"{AR}=8:10", "--seed", "x"], "argument --seed: must be a whole number"),
    (["--samples", "lhs:0", "--vary", f"{AR}=8:10"], "--samples expects lhs:N with N a positive integer"),
    (["--samples", "lhs:1000001", "--vary", f"{AR}=8:10"], "--samples lhs:N must be an integer from 1 to 100000"),
    (["--vary", TWO, "--result", "bogus"], "--result must be one of"),
    (["--vary", TWO, "--model", "vortex_lattice", "--set", "model.name=parabolic_polar"], "contradicts --set"),
    (["--vary", TWO, "--model", "nope"], "no installed loads model is named 'nope'"),
    (
        ["--vary", TWO, "--model", "parabolic_polar+vortex_lattice"],
        "vortex_lattice is a complete model, so it cannot be added to parabolic_polar",
    ),
    (["--vary", TWO, "--set", "model=3"], "model must be a table, got 3"),
    (["--vary", TWO, "--model", "vortex_lattice", "--set", "model=3"], "model must be a table"),
    (["--vary", TWO, "--record", "/dev/null"], "--record /dev/null exists and is not a regular file"),
    (["--vary", TWO, "--record", "."], "--record . is a directory"),
    (["--vary", TWO, "--record", "no-dir/s.db"], "the directory 'no-dir' does not exist"),
    (["--vary", TWO, "--csv", "no-dir/s.csv"], "--csv 'no-dir/s.csv': the directory 'no-dir' does not exist"),
    (["--vary", TWO, "--csv", "sweep.db"], "is the file --record names too"),
    (["--vary", TWO, "--plot", "carpet.xyz"], "unknown figure format 'xyz'"),
    (["--vary", TWO, "--plot", "."], "--plot '.' is a directory"),
    (["--resume", "missing.db"], "--resume missing.db: no sweep plan at missing.db.parts/plan.json"),
    (["--resume", "s.db", "--vary", TWO], "--resume flies the recorded plan unchanged; it takes no --vary"),
    (["--jobs", "100000", "--vary", TWO], "--jobs 100000: this machine gives this process"),
    (["--vary", "=8:10:3"], "--vary expects NAME=LOW:HIGH:N or NAME=LOW:HIGH, got '=8:10:3'"),
    (["--vary", "ac|propulsion|num_engines=2:3:3"], "sweep point 1 (ac|propulsion|num_engines=2.5)"),
]


@pytest.mark.parametrize(("args", "message"), REFUSALS, ids=[message for _, message in REFUSALS])
@pytest.mark.parametrize("as_json", [True, False], ids=["json", "table"])
def test_refused_before_a_point_flies_and_nothing_is_left(cdadt, tmp_path, args, message, as_json):
    completed = cdadt("sweep", *args, *(["--json"] if as_json else []))
    assert_refused(completed, message, as_json=as_json)
    if as_json:
        document = completed.document()
        assert document["complete"] is False and document["results"] is None
    assert sorted(path.name for path in tmp_path.iterdir()) == []  # no record, no plan, no parts


def test_a_refused_sweep_does_not_block_the_next_one(cdadt, tmp_path, fake_missions):
    refused = cdadt("sweep", "--vary", TWO, "--vary", TWO, "--record", "dup.db", "--json")
    assert_refused(refused, "is varied more than once", as_json=True)
    assert not (tmp_path / "dup.db.parts").exists()
    completed = cdadt("sweep", "--vary", TWO, "--record", "dup.db", "--json")
    assert completed.status == 0, completed.err
    assert completed.document()["complete"] is True and completed.document()["error"] is None


def test_a_new_sweep_over_a_finished_one_is_sent_to_resume(cdadt, fake_missions):
    assert cdadt("sweep", "--vary", TWO, "--record", "s.db").status == 0
    completed = cdadt("sweep", "--vary", TWO, "--record", "s.db", "--json")
    assert_refused(completed, "s.db already has a sweep: finish it with --resume s.db", as_json=True)
    resumed = cdadt("sweep", "--resume", "s.db", "--json")
    assert resumed.status == 0 and resumed.document()["computed"] == 0


def test_a_file_that_is_not_a_sweep_record_is_named_as_such(cdadt, tmp_path):
    (tmp_path / "notes.db").write_text("mine")
    completed = cdadt("sweep", "--vary", TWO, "--record", "notes.db", "--json")
    assert_refused(completed, "--record notes.db exists and is a regular file without a sweep plan", as_json=True)
    assert (tmp_path / "notes.db").read_text() == "mine"


@pytest.mark.parametrize(
    ("plan", "message"),
    [
        ("{not json", "is damaged (not JSON: Expecting property name"),
        ('{"source": "x", "table": {}, "points": []}', "is not a cdadt sweep plan: it has no 'settings'"),
        ("[1, 2]", "is damaged or not a cdadt sweep plan"),
        (
            '{"source": "x", "table": {}, "points": [{"a": "x"}], "settings": {"bands": [], "limits": {}}}',
            "is damaged or not a cdadt sweep plan",
        ),
        (b"\xff\xfe\x00", "is not text: it is damaged or not a cdadt sweep plan"),
        (
            '{"source": "x", "table": {"mission": {"num_nodes": 2}}, "points": [{"ac|geom|wing|AR": 9.0}], '
            '"settings": {"design": "list", "bands": [{"name": "ac|geom|wing|AR", "units": null, "lower": null, '
            '"upper": null, "n": null, "values": [9.0]}], "samples": null, "seed": null, "result": "mtow_kg", '
            '"record": "s.db", "limits": {"tofl_m": 2000.0, "span_m": 36.0}}}',
            "holds a case that cannot be flown: x: mission.num_nodes must be an odd integer",
        ),
    ],
    ids=["not json", "no settings", "a list", "bad points", "binary", "an edited case"],
)
def test_resume_of_a_damaged_or_foreign_plan_names_the_record(cdadt, tmp_path, plan, message):
    parts = tmp_path / "s.db.parts"
    parts.mkdir()
    target = parts / "plan.json"
    target.write_bytes(plan) if isinstance(plan, bytes) else target.write_text(plan)
    completed = cdadt("sweep", "--resume", "s.db", "--json")
    assert_refused(completed, "--resume s.db: the sweep plan s.db.parts/plan.json", as_json=True)
    assert message in completed.err


def test_resume_with_a_segment_of_another_sweep_names_the_segment(cdadt, tmp_path, fake_missions):
    assert cdadt("sweep", "--vary", TWO, "--record", "a.db").status == 0
    assert cdadt("sweep", "--vary", "ac|geom|wing|taper=0.1:0.2:2", "--record", "b.db").status == 0
    os.replace(tmp_path / "b.db.parts" / "segment-0.rank-0.db", tmp_path / "a.db.parts" / "segment-0.rank-0.db")
    completed = cdadt("sweep", "--resume", "a.db", "--json")
    assert completed.status == 1
    assert "a.db.parts/segment-0.rank-0.db does not record this sweep's points" in completed.err
    assert "belongs to another sweep or is damaged" in completed.document()["error"]


def test_a_stray_file_among_the_segments_is_ignored(cdadt, tmp_path, fake_missions):
    assert cdadt("sweep", "--vary", TWO, "--record", "a.db").status == 0
    (tmp_path / "a.db.parts" / "segment-x.rank-0.db").write_text("not a segment")
    resumed = cdadt("sweep", "--resume", "a.db", "--json")
    assert resumed.status == 0, resumed.err
    assert resumed.document()["recorded"] == 2


def test_an_unwritable_csv_directory_is_refused_before_the_sweep(cdadt, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        completed = cdadt("sweep", "--vary", TWO, "--csv", str(locked / "s.csv"), "--json")
    finally:
        locked.chmod(0o700)
    assert_refused(completed, "cannot be written (permission denied)", as_json=True)


def test_the_json_document_of_a_sweep_has_the_refusal_documents_keys(cdadt, fake_missions):
    from cdadt.cli.sweep_command import JSON_KEYS

    completed = cdadt("sweep", "--vary", TWO, "--json")
    assert completed.status == 0, completed.err
    assert list(completed.document()) == [*JSON_KEYS, "provenance", "error"]
    assert json.loads(completed.out)["error"] is None
    refused = cdadt("sweep", "--vary", f"{AR}=9:10:1", "--json")
    assert list(refused.document()) == list(completed.document())


def test_a_latin_hypercube_over_the_case_bands_samples_their_ranges(cdadt, fake_missions):
    # The shipped case's bands are a full factorial's (n = 4); --samples makes them a box to sample.
    completed = cdadt("sweep", "--samples", "lhs:3", "--seed", "0", "--json")
    assert completed.status == 0, completed.err
    document = completed.document()
    assert document["design"] == "lhs" and document["points"] == 3
