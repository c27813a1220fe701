"""``cdadt sweep`` flying real missions, as a user runs it: serially, on 2 MPI ranks, killed and resumed.

One small design over S_ref x AR, from a case file's ``[sweep]`` section (an explicit list of
three wings, 3 nodes per phase, 10 Newton iterations a stage; the 60 m² wing cannot climb: its
throttle sits at the 1.05 bound), is flown serially once; the 2-rank run and the
killed-then-resumed run must give the same numbers (to the Newton tolerance: a point
warm-starts from a neighbour on its rank, which the split decides).
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import openmdao.api as om
import pytest

from cdadt.schema import RESULT_KEYS as MISSION_RESULTS

pytestmark = pytest.mark.slow

CASE = """
[mission]
num_nodes = 3

[solver]
maxiter = 10  # the wing that cannot climb gives up sooner; the others converge in fewer

[sweep]
design = "list"

[sweep.vary]
"ac|geom|wing|S_ref" = { values = [60.0, 130.0, 150.0], units = "m**2" }
"ac|geom|wing|AR" = { values = [9.45, 9.0, 10.0] }
"""
DESIGN = ["sweep.toml"]


def mpiexec() -> str | None:
    beside = Path(sys.executable).parent / "mpiexec"
    return str(beside) if beside.exists() else shutil.which("mpiexec")


needs_mpi = pytest.mark.skipif(
    importlib.util.find_spec("mpi4py") is None or mpiexec() is None,
    reason="MPI is not installed (the README's test command installs it: pip install -e '.[test,mpi]')",
)


def cdadt(*args, cwd, launcher=(), timeout=600):
    (cwd / "sweep.toml").write_text(CASE)
    command = [*launcher, sys.executable, "-m", "cdadt", "sweep", *args]
    return subprocess.run(command, capture_output=True, text=True, cwd=cwd, timeout=timeout)


def numbers(document):
    """The results without the wall times, which differ from run to run, and the starts, which differ by rank."""
    return [{k: v for k, v in row.items() if k not in ("wall_time_s", "start")} for row in document["results"]]


def assert_same_numbers(document, reference):
    """The same results to the Newton tolerance (1e-8 relative); everything else identical.

    A point warm-starts from the nearest point its rank flew before it, so another split over
    ranks, or a resume, may start it elsewhere: its mission's numbers then differ in the digits
    the solver's tolerance leaves free, and bit-for-bit equality is not to be had.
    """
    got, expected = numbers(document), numbers(reference)
    assert [list(row) for row in got] == [list(row) for row in expected]
    for row, want in zip(got, expected, strict=True):
        for key, value in row.items():
            if key in MISSION_RESULTS and value is not None and want[key] is not None:
                assert value == pytest.approx(want[key], rel=1e-8, abs=0.0), (row["point"], key)
            else:
                assert value == want[key], (row["point"], key)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    where = tmp_path_factory.mktemp("serial")
    completed = cdadt(*DESIGN, "--record", "serial.db", "--json", "--csv", "serial.csv", "--plot", "s.png", cwd=where)
    assert completed.returncode == 0, completed.stderr
    return where, completed, json.loads(completed.stdout)


def test_serial_sweep_records_every_point_and_goes_on_past_a_failure(serial):
    where, completed, document = serial
    assert "MPI is not in use: the points are flown one after another" in completed.stderr
    assert (document["points"], document["recorded"], document["computed"], document["ranks"]) == (3, 3, 3, 1)
    assert document["complete"] is True and document["record"] == "serial.db"
    failed, *flown = document["results"]
    assert failed["ac|geom|wing|S_ref"] == 60.0 and failed["converged"] is False
    assert failed["message"].startswith("the mission did not converge") and failed["mtow_kg"] is None
    assert failed["diagnosis"] == "bound" and "climb.steadyflt.throttle at its upper bound" in failed["message"]
    assert "point 0 failed: the mission did not converge" in completed.stderr
    assert [row["converged"] for row in flown] == [True, True]
    # Point 0 failed, so point 1 has no converged neighbour; point 2 starts from point 1.
    assert [row["start"] for row in document["results"]] == ["cold", "cold", "from point 1"]
    assert "point 2 (" in completed.stderr and "converged (from point 1) in" in completed.stderr
    # A bigger wing: a shorter field length; and a bigger span.
    assert flown[1]["tofl_m"] < flown[0]["tofl_m"] and flown[1]["span_m"] > flown[0]["span_m"]
    assert "[2/3] point 1" in completed.stderr and "left" in completed.stderr

    cases = om.CaseReader(str(where / "serial.db")).get_cases("driver", recurse=False)
    assert [c.get_val("ac|geom|wing|S_ref", units="m**2").item() for c in cases] == [60.0, 130.0, 150.0]
    assert [c.get_val("ac|geom|wing|AR").item() for c in cases] == [9.45, 9.0, 10.0]
    assert [c.get_val("block_fuel_kg").item() for c in cases[1:]] == [row["block_fuel_kg"] for row in flown]
    with open(where / "serial.csv") as stream:
        rows = list(csv.DictReader(stream))
    assert [row["converged"] for row in rows] == ["False", "True", "True"]
    assert (where / "s.png").stat().st_size > 10_000


@needs_mpi
def test_two_ranks_give_the_serial_numbers(serial, tmp_path):
    completed = cdadt(*DESIGN, "--record", "mpi.db", "--json", cwd=tmp_path, launcher=(mpiexec(), "-n", "2"))
    assert completed.returncode == 0, completed.stderr
    assert len(completed.stdout.splitlines()) == 1  # one JSON object, from rank 0 only
    document = json.loads(completed.stdout)
    assert document["ranks"] == 2 and document["complete"] is True
    assert_same_numbers(document, serial[2])
    # Rank 0 flies points 0 and 2, rank 1 point 1: no rank has a converged neighbour to start from.
    assert [row["start"] for row in document["results"]] == ["cold", "cold", "cold"]
    assert "rank 1: [1/1] point 1" in completed.stderr
    assert sorted(p.name for p in (tmp_path / "mpi.db.parts").iterdir()) == [
        "plan.json",
        "segment-0.rank-0.db",
        "segment-0.rank-1.db",
    ]
    assert len(om.CaseReader(str(tmp_path / "mpi.db")).list_cases("driver", out_stream=None)) == 3


@needs_mpi
def test_killed_sweep_keeps_finished_points_and_resume_completes_it_identically(serial, tmp_path):
    # --jobs 2 starts mpiexec itself; the whole run (launcher and ranks) is killed once a point is in.
    log = tmp_path / "killed.log"
    (tmp_path / "sweep.toml").write_text(CASE)
    # What a killed launcher cannot remove (its ranks' private directory) stays in the test's own.
    temporary = tmp_path / "temporary"
    temporary.mkdir()
    with open(log, "w") as stderr:
        run = subprocess.Popen(
            [sys.executable, "-m", "cdadt", "sweep", *DESIGN, "--record", "k.db", "--jobs", "2"],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=stderr,
            start_new_session=True,
            env={**os.environ, "TMPDIR": str(temporary)},
        )
        deadline = time.monotonic() + 300
        while "] point " not in log.read_text() and run.poll() is None and time.monotonic() < deadline:
            time.sleep(0.1)
        os.killpg(run.pid, signal.SIGKILL)
        run.wait(timeout=60)
    text = log.read_text()
    assert "starting " in text and "mpiexec -n 2" in text
    finished = text.count("] point ")
    assert 1 <= finished < 3, text
    assert not (tmp_path / "k.db").exists()

    resumed = cdadt("--resume", "k.db", "--json", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    document = json.loads(resumed.stdout)
    assert f"3 points, {finished} already recorded, {3 - finished} to fly" in resumed.stderr
    assert document["computed"] == 3 - finished and document["complete"] is True
    assert_same_numbers(document, serial[2])
