"""``cdadt doctor``: healthy on the test environment, and each of its checks able to find a problem."""

import json
import os
import subprocess
import sys
import tempfile

import pytest

from cdadt.cli import doctor_command
from cdadt.cli.doctor_command import (
    check_engine_deck,
    check_mpi,
    check_temporary_directory,
    check_versions,
)

FUTURE_MODEL = """
from cdadt import hookimpl
from cdadt.models import AerodynamicLoads

class Future(AerodynamicLoads):
    model_name = "future"
    REQUIRES_API = (2, 0)

@hookimpl
def cdadt_models():
    return [Future]
"""


def doctor(*args, pythonpath=None):
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath), env.get("PYTHONPATH")]))
    return subprocess.run(
        [sys.executable, "-m", "cdadt", "doctor", *args], capture_output=True, text=True, env=env, timeout=300
    )


@pytest.mark.slow
def test_doctor_is_healthy_on_the_test_environment():
    completed = doctor("--json")
    document = json.loads(completed.stdout)
    problems = [check for check in document["checks"] if check["status"] == "problem"]
    assert completed.returncode == 0 and document["healthy"] is True, problems
    found = {(check["section"], check["name"]): check for check in document["checks"]}
    for package in ("python", "numpy", "openmdao", "openconcept", "pluggy", "jax"):
        assert found["versions", package]["status"] == "ok", found["versions", package]
    polar = found["plugins", "parabolic_polar"]
    assert polar["status"] == "ok" and "cdadt-polar" in polar["detail"] and "models API 1.1" in polar["detail"]
    assert " imported in " in polar["detail"]
    # The test environment has the mpi extra (the README's test command installs it).
    assert found["mpi", "2-rank hello"]["status"] == "ok", found["mpi", "2-rank hello"]
    assert found["engine deck", "CFM56 surrogate"]["status"] in ("ok", "note")
    assert found["temporary directory", "write access"]["status"] == "ok"
    assert document["provenance"]["command"] == "cdadt doctor --json"

    table = doctor()
    assert table.returncode == 0 and table.stdout.rstrip().endswith("healthy"), table.stdout + table.stderr


@pytest.mark.slow
def test_an_incompatible_plugin_is_a_problem_with_its_fix(make_distribution):
    path = make_distribution("future-loads", "9.0", {"future": "future_doctor"}, {"future_doctor": FUTURE_MODEL})
    completed = doctor(pythonpath=path)
    assert completed.returncode == 1
    assert "plugins: future" in completed.stdout
    assert "incompatible: written for models API 2.0; this cdadt provides 1.1" in completed.stdout
    assert "fix: install a future-loads release for this cdadt's models API" in completed.stdout


def test_versions_outside_the_tested_range_or_missing_are_problems_an_optional_one_a_note():
    outside, missing, optional = check_versions(
        {"numpy": ("2.5", "3"), "not-a-real-package": ("1", "2"), "jax-not-installed": ("0.7", "0.8")}
    )
    assert outside.status == "problem" and "outside what is tested (tested >=2.5,<3)" in outside.detail
    assert outside.fix == "pip install 'numpy>=2.5,<3'"
    assert missing.status == "problem" and missing.fix == "pip install 'not-a-real-package>=1,<2'"
    assert optional.status == "problem"  # only the names in OPTIONAL may be absent
    python = check_versions({"python": ("2.7", "3.0")})[0]
    assert python.status == "problem" and python.fix.startswith("use a Python 2.7 environment")


def test_a_missing_optional_package_is_a_note(monkeypatch):
    monkeypatch.setattr(doctor_command, "OPTIONAL", ("jax-not-installed",))
    (finding,) = check_versions({"jax-not-installed": ("0.7", "0.8")})
    assert finding.status == "note" and finding.fix is None


def test_mpi_half_installed_or_silent_is_a_problem(monkeypatch):
    real_find_spec = doctor_command.util.find_spec
    monkeypatch.setattr(
        doctor_command.util, "find_spec", lambda name: None if name == "mpi4py" else real_find_spec(name)
    )
    half = check_mpi()
    assert half.status == "problem" and "mpi4py is not importable" in half.detail
    monkeypatch.undo()

    def hangs(*args, **kwargs):
        raise subprocess.TimeoutExpired(args[0], kwargs["timeout"])

    monkeypatch.setattr(doctor_command.subprocess, "run", hangs)
    silent = check_mpi(timeout=0.5)
    assert silent.status == "problem" and "did not answer within 0.5 s" in silent.detail


def test_the_engine_deck_untrained_is_a_note_and_unreadable_a_problem(monkeypatch):
    from cdadt.adapter.mission import engine_surrogate

    monkeypatch.setattr(engine_surrogate, "shipped_deck_installed", lambda: True)
    assert check_engine_deck().status == "ok" and "shipped deck" in check_engine_deck().detail
    monkeypatch.setattr(engine_surrogate, "shipped_deck_installed", lambda: False)
    monkeypatch.setattr(engine_surrogate, "engine_surrogate_trained", lambda: True)
    assert check_engine_deck().status == "note" and "replaces it with the shipped deck" in check_engine_deck().detail
    monkeypatch.setattr(engine_surrogate, "engine_surrogate_trained", lambda: False)
    assert check_engine_deck().status == "note" and "the first mission installs" in check_engine_deck().detail

    def unreadable():
        raise OSError("cache directory vanished")

    monkeypatch.setattr(engine_surrogate, "engine_surrogate_trained", unreadable)
    broken = check_engine_deck()
    assert broken.status == "problem" and "cache directory vanished" in broken.detail


def test_an_unwritable_temporary_directory_and_a_stale_optvl_link_are_problems(tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "absent"))
    access, _ = check_temporary_directory()
    assert access.status == "problem" and "set TMPDIR" in access.fix

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    link = tmp_path / "optvl.libs"
    link.symlink_to(tmp_path / "deleted-venv" / "optvl.libs")
    access, stale = check_temporary_directory()
    assert access.status == "ok"
    assert stale.status == "problem" and stale.fix == f"rm {link}" and "which is gone" in stale.detail
    link.unlink()
    link.symlink_to(tmp_path)  # a link whose target exists is optvl's own, in use
    assert check_temporary_directory()[1].status == "ok"


@pytest.mark.parametrize("value", [("1.2.6", (1, 2, 6)), ("1.2.6rc1", (1, 2, 6)), ("3.41.0+local", (3, 41, 0))])
def test_release_numbers(value):
    text, numbers = value
    assert doctor_command._release(text) == numbers
