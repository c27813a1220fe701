"""Standard output that cannot take the result: a full device, a reader that went away. Named, exit 1."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def test_a_full_device_is_named_as_standard_output():
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full here")
    with open("/dev/full", "w") as full:
        completed = subprocess.run(
            [sys.executable, "-m", "cdadt", "models", "--json"], stdout=full, stderr=subprocess.PIPE, text=True
        )
    assert completed.returncode == 1
    assert "the result cannot be written to standard output: No space left on device" in completed.stderr
    assert "Traceback" not in completed.stderr


def test_a_reader_that_goes_away_ends_the_command_quietly():
    process = subprocess.Popen(
        [sys.executable, "-m", "cdadt", "check", "--list", "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stdout is not None
    process.stdout.close()  # before the command has written anything
    _, err = process.communicate(timeout=120)
    assert process.returncode == 1, err
    assert "standard output was closed before the result was written" in err and "Traceback" not in err
