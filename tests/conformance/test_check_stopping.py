"""Stopping ``cdadt check``: every worker goes at once, however the parent is stopped; --timeout validated."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cdadt.cli import build_parser, main
from cdadt.conformance.isolation import run_isolated

# Models whose first evaluation writes the worker's pid and then hangs, as a slow model would.
SLEEPERS = """
import os
import time

from cdadt import hookimpl
from cdadt_polar import PolarLoads


class SleepsA(PolarLoads):
    model_name = "sleeps_a"

    def coefficients(self, condition, planform):
        with open(os.environ["CDADT_TEST_PIDS"], "a") as pids:
            pids.write(f"{os.getpid()}\\n")
        time.sleep(600)


class SleepsB(SleepsA):
    model_name = "sleeps_b"


class SleepsC(SleepsA):
    model_name = "sleeps_c"


@hookimpl
def cdadt_models():
    return [SleepsA, SleepsB, SleepsC]
"""


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie nobody reaped, as in a container without init, has ended)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def start_check(make_distribution, tmp_path) -> tuple[subprocess.Popen[str], Path]:
    """Start ``cdadt check`` on three sleepers, two at a time; return once both workers hang.

    Its temporary directory is ``tmp_path / "temporary"``, empty at the start.
    """
    path = make_distribution("sleepers", "1.0", {"models": "sleepers"}, {"sleepers": SLEEPERS})
    pids = tmp_path / "pids.txt"
    (tmp_path / "temporary").mkdir()
    env = {
        **os.environ,
        "TMPDIR": str(tmp_path / "temporary"),
        "CDADT_TEST_PIDS": str(pids),
        "PYTHONPATH": os.pathsep.join(filter(None, [str(path), os.environ.get("PYTHONPATH", "")])),
    }
    command = [sys.executable, "-m", "cdadt", "check", "sleeps_a", "sleeps_b", "sleeps_c", "--jobs", "2"]
    parent = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (pids.exists() and len(pids.read_text().split()) == 2):
        if time.monotonic() > deadline or parent.poll() is not None:
            parent.kill()
            pytest.fail(f"the workers did not start: {parent.communicate()}")
        time.sleep(0.1)
    return parent, pids


def workers_gone_after(pids: Path, limit: float) -> float:
    """Seconds until every worker listed in ``pids`` has ended (fails after ``limit``)."""
    started = time.monotonic()
    workers = [int(pid) for pid in pids.read_text().split()]
    while any(alive(pid) for pid in workers):
        if time.monotonic() - started > limit:
            for pid in workers:
                if alive(pid):
                    os.kill(pid, signal.SIGKILL)
            pytest.fail(f"workers still running {limit} s after their parent was stopped")
        time.sleep(0.05)
    return time.monotonic() - started


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_to_the_parent_alone_stops_every_worker_at_once(make_distribution, tmp_path, signum, status):
    parent, pids = start_check(make_distribution, tmp_path)
    sent = time.monotonic()
    parent.send_signal(signum)  # to the parent's pid only, as a CI cancel does
    try:
        _, err = parent.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        parent.kill()
        parent.communicate()
        workers_gone_after(pids, 10)
        pytest.fail("cdadt check was still running 20 s after the signal")
    assert parent.returncode == status, err
    assert time.monotonic() - sent < 8
    assert workers_gone_after(pids, 2.0) < 2.0
    assert len(pids.read_text().split()) == 2  # and the third model never started
    assert list((tmp_path / "temporary").iterdir()) == []


@pytest.mark.slow
def test_workers_stop_themselves_when_the_parent_is_killed(make_distribution, tmp_path):
    parent, pids = start_check(make_distribution, tmp_path)
    parent.kill()  # SIGKILL: the parent can clean nothing up
    parent.communicate()
    # Each worker unwinds at once (its model's sleep interrupted), well before the 5 s grace period
    # would end it without cleaning up, and removes what the parent made for it.
    assert workers_gone_after(pids, 10) < 4.0
    assert list((tmp_path / "temporary").iterdir()) == []


@pytest.mark.parametrize("text", ["0", "-5", "nan", "inf", "-inf", "soon"])
def test_check_timeout_must_be_a_finite_positive_number(text, capsys):
    # A refused value is the command's refusal (exit 1), not a malformed command line (2).
    assert main(["check", "parabolic_polar", f"--timeout={text}"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and "--timeout" in err and repr(text) in err and "seconds" in err


def test_check_timeout_accepts_a_positive_number():
    assert build_parser().parse_args(["check", "--timeout", "2.5"]).timeout == 2.5


@pytest.mark.parametrize("timeout", [0, -1.0, float("nan"), float("inf")])
def test_run_isolated_refuses_a_bad_timeout(timeout):
    with pytest.raises(ValueError, match="timeout must be a finite number of seconds"):
        run_isolated([], timeout=timeout)
