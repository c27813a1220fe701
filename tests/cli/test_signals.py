"""SIGINT and SIGTERM under ``--json``: exit 130 or 143, and exactly one JSON document on stdout.

Real processes, stopped while they fly (3-node missions); the 2-rank sweeps run under ``--jobs 2``,
whose parent process owns what reaches stdout and must leave nothing in the temporary directory.
"""

from __future__ import annotations

import glob
import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

NODES = ["--set", "mission.num_nodes=3"]
SWEEP = ["sweep", *NODES, "--vary", "ac|geom|wing|AR=9:10:4", "--record", "s.db", "--json"]


def mpiexec() -> str | None:
    beside = Path(sys.executable).parent / "mpiexec"
    return str(beside) if beside.exists() else shutil.which("mpiexec")


needs_mpi = pytest.mark.skipif(
    importlib.util.find_spec("mpi4py") is None or mpiexec() is None, reason="MPI is not installed (cdadt[mpi])"
)


def stopped(argv: list[str], moment: str | None, signum: int, cwd: Path, settle: float = 1.0):
    """Start ``cdadt *argv``, send ``signum`` ``settle`` s after ``moment`` is on stderr (``None``: at once).

    Returns the exit status, stdout and stderr.
    """
    process = subprocess.Popen(
        [sys.executable, "-m", "cdadt", *argv],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=cwd,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    seen: list[str] = []
    reached = threading.Event()

    def read() -> None:
        assert process.stderr is not None
        for line in process.stderr:
            seen.append(line)
            if moment is not None and moment in line:
                reached.set()
        reached.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    if moment is None:
        reached.set()
    assert reached.wait(600), "".join(seen)
    time.sleep(settle)
    process.send_signal(signum)
    out, _ = process.communicate(timeout=60)
    reader.join(10)
    return process.returncode, out, "".join(seen)


def one_document(out: str, err: str = "") -> dict:
    try:
        document = json.loads(out)  # the whole of stdout
    except json.JSONDecodeError:
        pytest.fail(f"stdout is not one JSON document: {out!r}\nstderr:\n{err}")
    assert isinstance(document, dict) and out.count("\n") == 1, out
    return document


@pytest.mark.parametrize(
    ("argv", "moment", "signum"),
    [
        (["run", *NODES, "--json"], "stage 2/3", signal.SIGINT),
        (["optimize", *NODES, "--json"], "stage 1/3", signal.SIGTERM),
        (SWEEP, "to fly", signal.SIGINT),
        (SWEEP, "to fly", signal.SIGTERM),
        (["check", "vortex_lattice", "--json"], None, signal.SIGTERM),
    ],
    ids=["run SIGINT", "optimize SIGTERM", "sweep SIGINT", "sweep SIGTERM", "check SIGTERM"],
)
def test_a_stopped_command_exits_with_the_signal_and_one_document(tmp_path, argv, moment, signum):
    status, out, err = stopped(argv, moment, signum, tmp_path, settle=1.0 if moment else 8.0)
    assert status == 128 + signum, err
    stopped_by = "interrupted by SIGINT" if signum == signal.SIGINT else "terminated by SIGTERM"
    assert one_document(out, err)["error"] == stopped_by


def hydra_files() -> set[str]:
    return set(glob.glob(os.path.join(tempfile.gettempdir(), "hydra_hwloc_xmlfile_*")))


@needs_mpi
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_two_rank_sweep_stopped_by_a_signal(tmp_path, signum):
    before = hydra_files()
    status, out, err = stopped([*SWEEP, "--jobs", "2"], "to fly on 2 MPI ranks", signum, tmp_path, settle=3.0)
    assert status == 128 + signum, err
    document = one_document(out)  # nothing of mpiexec's on stdout
    assert document["complete"] is False and document["error"] in ("interrupted by SIGINT", "terminated by SIGTERM")
    assert "starting " in err and "mpiexec -n 2" in err
    assert not hydra_files() - before  # the launcher's topology file was kept out of the temporary directory
    resumed = subprocess.run(
        [sys.executable, "-m", "cdadt", "sweep", "--resume", "s.db", "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert one_document(resumed.stdout)["complete"] is True


@needs_mpi
def test_a_two_rank_sweep_refused_before_mpiexec_starts(tmp_path):
    completed = subprocess.run(
        [sys.executable, "-m", "cdadt", "sweep", "--jobs", "2", "--vary", "ac|geom|wing|bogus=1:2:2", "--json"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert completed.returncode == 1
    assert completed.stderr.count("is not an aircraft input") == 1 and "starting " not in completed.stderr
    assert "is not an aircraft input" in one_document(completed.stdout)["error"]
