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


FD_NOISE = 1e-13
"""Relative noise of a converged mission's block fuel between neighbouring solves.

A central difference of step h carries an error of about FD_NOISE * |f| / h on top of its h²
truncation. Measured on the B738 (polar, 11 nodes): d(block fuel)/dS_ref = 0.0112 kg/m², a
near-zero derivative, converges as h² to the analytic value down to a floor of 3e-5 to 5e-5 of
itself at h/S = 1e-5 (h/S 1e-2: 0.45, 1e-3: 4.5e-3, 1e-4: 8.3e-5), i.e. 4e-14 to 9e-14 of block
fuel. A derivative is judged against that floor, not against a fixed fraction of itself.
"""


def fd_relative_error(analytic, fd, value, step, rtol=1e-5, scale=None):
    """Return the error of ``analytic`` against ``fd`` relative to ``|fd|``, the difference's noise allowed for.

    ``value`` is the differenced function's value, ``step`` the absolute step and ``rtol`` the
    tolerance the result is compared with. The result is below ``rtol`` exactly when
    ``|analytic - fd| <= rtol |fd| + FD_NOISE |value| / step``: where the noise floor is negligible
    it is the plain relative error; a derivative near zero is judged against the accuracy its
    central difference can have. ``scale``, if given, replaces ``|fd|`` (an entry's largest
    derivative, for a vector whose other entries are near zero by nature).
    """
    import numpy as np

    floor = FD_NOISE * np.max(np.abs(value)) / step
    reference = np.abs(fd) if scale is None else scale
    return float(np.max(np.abs(analytic - fd) / (reference + floor / rtol)))


TOTALS_STEP = 1e-5
"""The relative step of the block-fuel totals check."""


@pytest.fixture(scope="session")
def block_fuel_totals():
    """Return ``totals(problem, wrt=PLANFORM_INPUTS) -> (check_totals data, {input: worst relative error})``.

    Block fuel against the planform inputs, analytic against central differences (relative step
    ``TOTALS_STEP``) of the converged mission, errors by :func:`fd_relative_error`: one definition
    for every model's mission test.
    """
    import numpy as np

    from cdadt.adapter.mission.analysis import BLOCK_FUEL

    def totals(problem, wrt=PLANFORM_INPUTS):
        data = problem.check_totals(
            of=[BLOCK_FUEL],
            wrt=list(wrt),
            method="fd",
            form="central",
            step=TOTALS_STEP,
            step_calc="rel",
            out_stream=None,
        )
        fuel = problem.get_val(BLOCK_FUEL)
        errors = {}
        for (_, name), entry in data.items():
            analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
            step = TOTALS_STEP * float(np.max(np.abs(problem.get_val(name))))
            errors[name] = fd_relative_error(analytic, entry["J_fd"], fuel, step)
        return data, errors

    return totals


@pytest.fixture(scope="session")
def fd_error():
    """Return :func:`fd_relative_error`, for tests that difference other outputs than block fuel."""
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
