"""Fixtures shared across the test suite."""

import textwrap
from pathlib import Path
from typing import NamedTuple

import pytest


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


PLANFORM_INPUTS = ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper")
"""The wing inputs whose block-fuel totals the mission tests compare with finite differences."""


@pytest.fixture(scope="session")
def block_fuel_totals():
    """Return ``totals(problem) -> (check_totals data, {input: worst relative error})``.

    Block fuel against the four planform inputs, analytic against central differences (relative
    step 1e-5) of the converged mission: one definition for every model's mission test.
    """
    import numpy as np

    from cdadt.adapter.mission.analysis import BLOCK_FUEL

    def totals(problem):
        data = problem.check_totals(
            of=[BLOCK_FUEL],
            wrt=list(PLANFORM_INPUTS),
            method="fd",
            form="central",
            step=1e-5,
            step_calc="rel",
            out_stream=None,
        )
        errors = {}
        for (_, wrt), entry in data.items():
            analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
            errors[wrt] = float(np.max(np.abs(analytic - entry["J_fd"]) / np.abs(entry["J_fd"])))
        return data, errors

    return totals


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
