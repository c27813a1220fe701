"""SIGINT and SIGTERM always stop a ``cdadt`` command with 130 / 143: real processes, real signals."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

THREE_NODES = ("--set", "mission.num_nodes=3")

# A command whose time goes mostly into a garbage-collector callback, as a vortex_lattice run's
# does into JAX's: Python reports a KeyboardInterrupt raised there as "ignored" and carries on.
SWALLOWING_COMMAND = """
import gc, sys, time
from cdadt import cli

def busy_callback(phase, info):
    end = time.perf_counter() + 0.02
    while time.perf_counter() < end:
        pass

def work(args):
    gc.callbacks.append(busy_callback)
    print("ready", flush=True)
    end = time.monotonic() + {seconds}
    while time.monotonic() < end:
        gc.collect()
        sum(range(20000))
    return 0

cli.run_command.run = work
sys.exit(cli.main(["run"]))
"""

# A command that swallows every exception, KeyboardInterrupt included, in a loop.
STUBBORN_COMMAND = """
import sys, time
from cdadt import cli

def work(args):
    for step in range(600):
        try:
            if step == 0:
                print("ready", flush=True)
            time.sleep(0.05)
        except BaseException:
            pass
    return 0

cli.run_command.run = work
sys.exit(cli.main(["run"]))
"""

# The same under --json, where stdout is the document's: "ready" is written past the redirection.
STUBBORN_JSON_COMMAND = STUBBORN_COMMAND.replace(
    'print("ready", flush=True)', 'sys.__stdout__.write("ready\\n"); sys.__stdout__.flush()'
).replace('cli.main(["run"])', 'cli.main(["run", "--json"])')

# A command with cleanup to do: SIGTERM must unwind through ``finally`` like SIGINT does.
CLEANUP_COMMAND = """
import sys, time
from cdadt import cli

def work(args):
    try:
        print("ready", flush=True)
        time.sleep(30)
    finally:
        print("cleaned up", flush=True)
    return 0

cli.run_command.run = work
sys.exit(cli.main(["run"]))
"""


def start(script: str) -> subprocess.Popen[str]:
    process = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert process.stdout is not None
    assert process.stdout.readline().strip() == "ready"
    return process


def stop(process: subprocess.Popen[str], signum: int, timeout: float = 30.0) -> tuple[int, float, str, str]:
    """Send ``signum``; return the exit status, seconds to exit, stdout and stderr."""
    sent = time.monotonic()
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
    return process.returncode, time.monotonic() - sent, out, err


def test_an_interrupt_swallowed_by_a_gc_callback_still_stops_the_command():
    trials = [stop(start(SWALLOWING_COMMAND.format(seconds=8)), signal.SIGINT) for _ in range(3)]
    for status, _, _, err in trials:
        assert status == 130, err
        assert "cdadt: interrupted" in err
        assert "Exception ignored" not in err  # delivered again, not reported as ignored
        assert "still running 5 s later" not in err, err  # raised again after the callback, not the last resort


@pytest.mark.slow
def test_an_interrupt_swallowed_by_a_bare_except_ends_the_process_after_the_grace_period():
    status, seconds, _, err = stop(start(STUBBORN_COMMAND), signal.SIGINT)
    assert status == 130, err
    assert 4.0 < seconds < 15.0
    assert "SIGINT: still running 5 s later, stopped" in err


@pytest.mark.slow
def test_a_json_command_ended_after_the_grace_period_still_prints_its_one_document():
    status, _, out, err = stop(start(STUBBORN_JSON_COMMAND), signal.SIGTERM)
    assert status == 143, err
    assert "SIGTERM: still running 5 s later, stopped" in err
    assert out.count("\n") == 1 and json.loads(out)["error"] == "terminated by SIGTERM", (out, err)


def test_sigterm_unwinds_through_cleanup_and_exits_143():
    status, _, out, err = stop(start(CLEANUP_COMMAND), signal.SIGTERM)
    assert (status, out.strip()) == (143, "cleaned up"), err
    assert "cdadt: terminated" in err and "still running 5 s later" not in err, err  # unwound, not ended


def test_an_inherited_ignored_sigint_stays_ignored():
    # A shell's background job (`cdadt run &` in a script) starts with SIGINT ignored.
    process = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(CLEANUP_COMMAND)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    assert process.stdout is not None and process.stdout.readline().strip() == "ready"
    process.send_signal(signal.SIGINT)
    time.sleep(0.5)
    assert process.poll() is None
    status, _, _, _ = stop(process, signal.SIGTERM)
    assert status == 143


@pytest.mark.slow
def test_ctrl_c_stops_a_vortex_lattice_run_at_every_stage():
    """A real run (3 nodes per phase), interrupted at set-up and in each stage of the staged start."""
    pytest.importorskip("cdadt_openavl")
    moments = ("setting up the mission", "stage 1/3", "stage 2/3", "stage 3/3")
    for moment in moments:
        process = subprocess.Popen(
            [sys.executable, "-m", "cdadt", "run", "--model", "vortex_lattice", *THREE_NODES, "--json"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        assert process.stderr is not None
        seen = []
        for line in process.stderr:
            seen.append(line)
            if moment in line:
                break
        time.sleep(0.3)  # into the stage's Newton iterations, lattice solves and JAX included
        status, _, out, err = stop(process, signal.SIGINT)
        err = "".join(seen) + err
        assert status == 130, f"interrupted at {moment!r}: exit {status}\n{err}"
        assert "cdadt: interrupted" in err and "still running 5 s later" not in err, err  # unwound, not ended
        document = json.loads(out)  # --json: one document, whatever happens
        assert document["error"] == "interrupted by SIGINT" and document["converged"] is False
