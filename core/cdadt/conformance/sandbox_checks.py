"""The isolation check: a model writes nothing outside its workspace and the system temporary directory.

The ranks of ``cdadt sweep --jobs N`` share one working directory, and a study runs wherever its
user happens to be. A model that writes a scratch file there (a solver's input deck, a log)
leaves litter in the user's project, and two processes writing the same file name read each
other's: each then flies the other's wing, with no error anywhere. So the model's checks are run
in an empty working directory and fail on anything created there, and two processes evaluate
different wings at once in one directory, each compared with its own answers alone.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import IO, Any

from cdadt.conformance._sandbox_worker import evaluation_bits, wing_job
from cdadt.conformance.evaluation import build_wing, fail
from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import PanelWing, panel_wings
from cdadt.conformance.recipes import RecipeError, model_recipe
from cdadt.models import AerodynamicLoads, TrapezoidalPlanform

__all__ = ["SANDBOX_REPEATS", "SANDBOX_TIMEOUT", "check_isolation", "concurrent_answers", "empty_working_directory"]

SANDBOX_REPEATS = 2
"""Evaluations per process, each on a new workspace: a race needs the two to overlap, so they repeat."""

SANDBOX_TIMEOUT = 600.0
"""Seconds the two processes may take together before the check stops them and reports it."""

_COMMAND = (sys.executable, "-m", "cdadt.conformance._sandbox_worker")
_SHARED = "such as a scratch file of a fixed name: give each workspace a directory of its own (tempfile.mkdtemp())"


@contextlib.contextmanager
def empty_working_directory() -> Iterator[Path]:
    """Make a new empty directory the working directory for the block; restore and remove it after."""
    previous = os.getcwd()
    path = Path(tempfile.mkdtemp(prefix="cdadt-check-"))
    os.chdir(path)
    try:
        yield path
    finally:
        os.chdir(previous)
        shutil.rmtree(path, ignore_errors=True)


def _created(path: Path) -> list[str]:
    return sorted(entry.name + ("/" if entry.is_dir() else "") for entry in path.iterdir())


def _two_wings(model: type[AerodynamicLoads]) -> list[PanelWing]:
    """Return two panel wings of different geometry (the second made from the first if need be)."""
    wings = list(panel_wings(model))
    if not wings:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
    first = wings[0]
    other = next((wing for wing in wings[1:] if wing.planform.key != first.planform.key), None)
    if other is None:
        area, aspect_ratio, sweep, taper = first.planform.key
        planform = TrapezoidalPlanform(area, aspect_ratio * 1.01, sweep, taper)
        other = replace(first, label=f"{first.label} with AR x 1.01", planform=planform)
    return [first, other]


def _workload(model: type[AerodynamicLoads], wings: list[PanelWing]) -> None:
    """Do what a study does with a model: workspaces, builds, every evaluation, a new geometry, close."""
    store = model.new_workspace()
    for wing in wings:
        built = build_wing(model, wing, store)
        built.coefficients(wing.condition, wing.planform)
        built.drag_gradients(wing.condition, wing.planform)
        build_wing(model, wing, None).coefficients(wing.condition, wing.planform)
    close = getattr(store, "close", None)
    if callable(close):
        close()


def _environment() -> dict[str, str]:
    """Return the environment of a child: this process's import path, absolute (its directory differs)."""
    environment = dict(os.environ)
    paths = [os.path.abspath(entry) if entry else os.getcwd() for entry in sys.path]
    environment["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    return environment


def _start(recipe: dict[str, Any], wing: PanelWing, directory: Path, stderr: IO[str]) -> subprocess.Popen[str]:
    process = subprocess.Popen(
        _COMMAND,
        cwd=directory,
        env=_environment(),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=stderr,
        text=True,
    )
    assert process.stdin is not None
    process.stdin.write(json.dumps({"recipe": recipe, "wing": wing_job(wing), "repeats": SANDBOX_REPEATS}) + "\n")
    process.stdin.flush()
    return process


def _read(process: subprocess.Popen[str], stderr: IO[str]) -> dict[str, Any]:
    assert process.stdout is not None
    line = process.stdout.readline()
    if not line:
        process.wait()
        stderr.seek(0)
        tail = " | ".join(text.strip() for text in stderr.read().splitlines()[-3:] if text.strip())
        raise CheckSkipped(f"a sandbox process ended (exit {process.returncode}) before answering: {tail}")
    return json.loads(line)


def concurrent_answers(model: type[AerodynamicLoads], wings: list[PanelWing], directory: Path) -> list[list[dict]]:
    """Evaluate each of ``wings`` in its own process, all at once in ``directory``; return each one's results.

    Raises
    ------
    CheckSkipped
        When the model cannot be made in another process (no importable name) or a process
        failed before it could answer.
    """
    try:
        recipe = model_recipe(model)
    except RecipeError as exc:
        raise CheckSkipped(f"the two-process part could not run: {exc}") from None
    with contextlib.ExitStack() as stack:
        errors = [stack.enter_context(tempfile.TemporaryFile(mode="w+")) for _ in wings]
        processes = [_start(recipe, wing, directory, error) for wing, error in zip(wings, errors, strict=True)]
        stack.callback(_close, processes)
        for process, error in zip(processes, errors, strict=True):  # every one ready before any starts
            message = _read(process, error)
            if "error" in message:
                raise CheckSkipped(f"the two-process part could not run: {message['error']}")
        for process in processes:
            assert process.stdin is not None
            process.stdin.write("go\n")
            process.stdin.flush()
        answers = []
        for wing, process, error in zip(wings, processes, errors, strict=True):
            message = _read(process, error)
            if "error" in message:
                raise AssertionError(
                    f"the process evaluating wing {wing.label} at once with another in the same working directory "
                    f"failed ({message['error']}), though alone it answers. They share something outside their "
                    f"workspaces, {_SHARED}"
                )
            answers.append(message["results"])
            process.wait(SANDBOX_TIMEOUT)
    return answers


def _close(processes: list[subprocess.Popen]) -> None:
    """Stop any process still running and close every pipe (an open pipe is a ResourceWarning)."""
    for process in processes:
        if process.poll() is None:
            process.kill()
            process.wait()
        for pipe in (process.stdin, process.stdout, process.stderr):
            if pipe is not None:
                pipe.close()


def _first_difference(expected: dict[str, list[str]], actual: dict[str, list[str]]) -> str | None:
    for name, values in expected.items():
        if actual.get(name) != values:
            got = [float.fromhex(v) for v in actual.get(name, [])]
            want = [float.fromhex(v) for v in values]
            if len(got) != len(want):
                return f"{name} has {len(got)} values instead of {len(want)}"
            worst = max(abs(a - b) for a, b in zip(got, want, strict=True))
            return f"{name} differs by up to {worst:.3g}"
    return None


def check_isolation(model: type[AerodynamicLoads]) -> None:
    """Check nothing appears in the working directory, and two processes evaluating at once each get their own answers.

    In a new empty working directory: a workspace, builds on two panel wings with and without it,
    coefficients and gradients, and the workspace's ``close()`` if it has one; then anything in
    the directory fails. Then, in another empty directory, two processes each evaluate one of the
    wings' coefficients (a solve each time), :data:`SANDBOX_REPEATS` times on new workspaces,
    started together; each must give the bits it gives alone (and create nothing there either).
    """
    wings = _two_wings(model)
    with empty_working_directory() as here:
        _workload(model, wings)
        created = _created(here)
    if created:
        raise AssertionError(
            f"the model created {', '.join(map(repr, created[:5]))} in the working directory. A study runs "
            "wherever its user is, and sweep ranks share one directory: write nothing there; keep scratch files "
            "in a directory of the workspace's own (tempfile.mkdtemp()), removed by its close()"
        )
    store = model.new_workspace()
    alone = [evaluation_bits(model, wing, store, gradients=False) for wing in wings]
    with empty_working_directory() as here:
        answers = concurrent_answers(model, wings, here)
        created = _created(here)
    for wing, expected, results in zip(wings, alone, answers, strict=True):
        for repeat, result in enumerate(results, start=1):
            difference = _first_difference(expected, result)
            if difference:
                fail(
                    model,
                    f"two processes evaluating wings {wings[0].label} and {wings[1].label} at once in one working "
                    f"directory: the one on wing {wing.label} got other answers than alone ({difference}, "
                    f"evaluation {repeat} of {SANDBOX_REPEATS}). They share something outside their workspaces, "
                    f"{_SHARED}",
                )
    if created:
        raise AssertionError(
            f"two processes evaluating at once created {', '.join(map(repr, created[:5]))} in their working "
            "directory: write nothing there (see above)"
        )
