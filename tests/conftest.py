"""Fixtures shared across the test suite."""

import signal
import textwrap
from pathlib import Path
from typing import NamedTuple

import pytest


def pytest_configure(config):
    """Let the commands the tests start take SIGINT as a terminal's Ctrl-C delivers it.

    A suite started in the background of a non-interactive shell (``.ci/run &``, a CI script)
    inherits SIGINT ignored, and so would every ``cdadt`` it starts: cdadt keeps an inherited
    ignored SIGINT ignored, as a shell's background job expects, and the tests that interrupt a
    command would see it run to the end. A handler set here is reset to the default in children.
    """
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def make_distribution(tmp_path):
    """Return a factory writing a throwaway installed distribution into ``tmp_path``.

    ``make(name, version, entry_points={"ep": "module:object"}, modules={"module": "source"})``
    creates ``<name>-<version>.dist-info`` with METADATA and entry_points.txt plus the modules, so
    importlib.metadata sees a real distribution once ``tmp_path`` is on the path.
    """

    def make(name: str, version: str, entry_points: dict[str, str], modules: dict[str, str]) -> Path:
        dist_info = tmp_path / f"{name.replace('-', '_')}-{version}.dist-info"
        dist_info.mkdir()
        (dist_info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
        lines = ["[cdadt]"] + [f"{key} = {value}" for key, value in entry_points.items()]
        (dist_info / "entry_points.txt").write_text("\n".join(lines) + "\n")
        for module, source in modules.items():
            (tmp_path / f"{module}.py").write_text(textwrap.dedent(source))
        return tmp_path

    return make


B738_PUBLISHED = {
    "mtow_kg": 78345.24641812651,
    "oew_kg": 41748.24144537018,
    "block_fuel_kg": 15976.705022361986,
    "total_fuel_kg": 18597.004972801187,
    "tofl_m": 1599.503626704372,
}
"""The shipped B738 case with parabolic_polar at 11 nodes, as published (README, docs).

The same on every machine, because cdadt ships OpenConcept's trained CFM56 deck; tests compare
with these to ``PUBLISHED_RTOL``.
"""

PUBLISHED_RTOL = 1e-10
"""How closely a run reproduces the published numbers: the mission's Newton tolerance, not the machine."""


@pytest.fixture(scope="session")
def published_b738():
    """Return the published B738 results (:data:`B738_PUBLISHED`) and their tolerance."""
    return dict(B738_PUBLISHED), PUBLISHED_RTOL


PLANFORM_INPUTS = ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper")
"""The wing inputs whose block-fuel totals the mission tests compare with finite differences."""


@pytest.fixture(scope="session")
def block_fuel_totals():
    """Return ``totals(problem, wrt=PLANFORM_INPUTS) -> (check_totals data, {input: worst relative error})``.

    Block fuel against the planform inputs, analytic against central differences of the
    converged mission (:func:`cdadt.adapter.totals_check.block_fuel_totals`): one definition for
    every model's mission test and the verification report.
    """
    from cdadt.adapter.totals_check import block_fuel_totals as totals_of

    def totals(problem, wrt=PLANFORM_INPUTS):
        return totals_of(problem, wrt)

    return totals


@pytest.fixture(scope="session")
def fd_error():
    """Return :func:`cdadt.adapter.totals_check.fd_relative_error`, for tests that difference other outputs."""
    from cdadt.adapter.totals_check import fd_relative_error

    return fd_relative_error


class Completed(NamedTuple):
    """What a ``cdadt`` command left: its exit status and what it wrote, as ``subprocess.run`` reports it."""

    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cdadt_main(capsys, monkeypatch, tmp_path):
    """Return ``run(*args, cwd=None) -> Completed``: ``cdadt ARGS`` through ``cdadt.cli.main``, in this process.

    What a user sees of a command, without a new interpreter per call (seconds of imports each):
    the exit status, and stdout and stderr kept apart. The working directory is ``cwd`` (default
    ``tmp_path``) for the call. Each command keeps one real subprocess test of its own.
    """
    from cdadt.cli import main

    def run(*args: str, cwd: Path | None = None) -> Completed:
        capsys.readouterr()
        with monkeypatch.context() as scoped:
            scoped.chdir(cwd or tmp_path)
            status = main(list(args))
        captured = capsys.readouterr()
        return Completed(status, captured.out, captured.err)

    return run


@pytest.fixture(scope="session")
def b738():
    """The shipped B738 case flown once per test session (11 nodes, parabolic_polar): for tests that only read it.

    Returns the :class:`~cdadt.adapter.Study`, its problem converged (``study.problem``), and its
    result. A test that changes the problem must fly its own.
    """
    from cdadt.adapter import Study
    from cdadt.cases import load_case

    study = Study(load_case())
    return study, study.run()
