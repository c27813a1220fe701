"""``cdadt new-model``: the scaffold installs into a fresh virtual environment and passes ``cdadt check``.

Installing cdadt's whole stack (OpenMDAO, OpenConcept, ...) into a throwaway venv would take
minutes and the network, so the temporary venv sees this interpreter's site-packages through a
``.pth`` file and only the scaffolded distribution is installed into it, editable and without
dependencies. The running interpreter must not see the new model; the venv must find it through
the new distribution's entry point.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import sysconfig
import tomllib
import venv
from pathlib import Path

import pytest

from cdadt.conformance import check_ids
from cdadt.models import API_VERSION
from cdadt.plugins import PluginError, get_model
from cdadt.scaffold import scaffold_model, scaffold_names

MODEL = "scaffold_smoke_polar"
DISTRIBUTION = "cdadt-scaffold-smoke-polar"
SCRATCH = "scaffold_scratch_polar"
"""The name the file-level tests scaffold: one no user would install (the README's example, my_polar, may be)."""


def run(*args: str | Path, cwd: Path | None = None, timeout: float = 120.0) -> subprocess.CompletedProcess:
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(PIP_DISABLE_PIP_VERSION_CHECK="1", PIP_CONFIG_FILE=os.devnull)
    return subprocess.run(
        [str(arg) for arg in args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False
    )


def site_packages(python: Path) -> Path:
    out = run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])")
    assert out.returncode == 0, out.stderr
    return Path(out.stdout.strip())


def build_flags(python: Path) -> list[str]:
    """Build offline with the environment's setuptools if it can make editable wheels itself.

    setuptools 70.1 and later ship ``bdist_wheel``; older ones need the ``wheel`` package. Without
    either, pip builds in isolation and fetches setuptools from the package index.
    """
    probe = "import importlib.util as u; assert u.find_spec('wheel') or u.find_spec('setuptools.command.bdist_wheel')"
    if run(python, "-c", probe).returncode == 0:
        return ["--no-build-isolation", "--no-index"]
    return []


def link_mpi_library(environment: Path) -> None:
    """Let the venv load this environment's MPI library, as one with cdadt[mpi] installed would.

    mpi4py (which OpenMDAO imports when it can) loads the MPI library from its own environment's
    ``lib/``, where the ``mpich`` wheel puts it; an overlay venv has its packages but not that.
    """
    for library in [*Path(sys.prefix, "lib").glob("libmpi*"), Path(sys.prefix, "lib", "mpich")]:
        if library.exists():
            (environment / "lib" / library.name).symlink_to(library.resolve())


@pytest.fixture(scope="module")
def installed_scaffold(tmp_path_factory):
    """Scaffold the model with the CLI, install it into a temporary venv; return (python, directory)."""
    root = tmp_path_factory.mktemp("scaffold")
    directory = root / "model"
    created = run(sys.executable, "-m", "cdadt", "new-model", MODEL, directory)
    assert created.returncode == 0, created.stderr
    assert f"cdadt check {MODEL}" in created.stdout

    environment = root / "venv"
    venv.EnvBuilder(with_pip=False).create(environment)
    python = environment / "bin" / "python"
    # addsitedir (not a bare path line) so the .pth files there, the editable cdadt among them, run too.
    parent = sysconfig.get_paths()["purelib"]
    (site_packages(python) / "parent_environment.pth").write_text(f"import site; site.addsitedir({parent!r})\n")
    link_mpi_library(environment)

    installed = run(python, "-m", "pip", "install", *build_flags(python), "--no-deps", "-e", directory)
    assert installed.returncode == 0, installed.stdout + installed.stderr
    return python, directory


def test_generated_files(tmp_path):
    target = scaffold_model(SCRATCH, tmp_path / "out")
    files = sorted(str(path.relative_to(target)) for path in target.rglob("*") if path.is_file())
    assert files == [
        "README.md",
        "cdadt_scaffold_scratch_polar/__init__.py",
        "cdadt_scaffold_scratch_polar/loads.py",
        "cdadt_scaffold_scratch_polar/plugin.py",
        "pyproject.toml",
        "tests/test_conformance.py",
    ]
    pyproject = (target / "pyproject.toml").read_text()
    assert '[project.entry-points.cdadt]\nscaffold_scratch_polar = "cdadt_scaffold_scratch_polar.plugin"' in pyproject
    assert 'name = "cdadt-scaffold-scratch-polar"' in pyproject
    assert "parametrize_with_checks([ScaffoldScratchPolarLoads])" in (target / "tests/test_conformance.py").read_text()
    assert (
        f"REQUIRES_API: ClassVar[tuple[int, int]] = {tuple(API_VERSION)!r}\n"
        in (target / "cdadt_scaffold_scratch_polar/loads.py").read_text()
    )


def test_refuses_bad_names_and_non_empty_directories(tmp_path):
    with pytest.raises(ValueError, match="'my-polar'"):
        scaffold_model("my-polar", tmp_path / "a")
    with pytest.raises(ValueError, match="'class'"):
        scaffold_model("class", tmp_path / "b")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    with pytest.raises(ValueError, match="not empty"):
        scaffold_model(SCRATCH, tmp_path / "full")
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine"


def test_cli_reports_a_bad_name_as_one_line(tmp_path):
    out = run(sys.executable, "-m", "cdadt", "new-model", "9lives", tmp_path / "x")
    assert out.returncode == 1
    assert out.stderr.startswith("cdadt: error: model name must be an ASCII Python identifier")
    assert not (tmp_path / "x").exists()


def test_the_running_interpreter_does_not_see_the_model():
    # Otherwise the venv tests below could pass without the scaffold's entry point.
    with pytest.raises(PluginError, match=MODEL):
        get_model(MODEL)


@pytest.mark.slow
def test_models_lists_it_from_its_own_distribution(installed_scaffold):
    python, _ = installed_scaffold
    out = run(python, "-m", "cdadt", "models", "--json")
    records = [r for r in json.loads(out.stdout) if r["model_name"] == MODEL]
    assert records == [
        {
            "model_name": MODEL,
            "role": "complete",
            "distribution": DISTRIBUTION,
            "version": "0.1.0",
            "license": "MIT",
            "requires_api": list(API_VERSION),
            "class": "cdadt_scaffold_smoke_polar.loads.ScaffoldSmokePolarLoads",
            "drag_depends_on": ["CL", "CD0", "AR"],
            "status": "ok",
            "error": None,
        }
    ]


@pytest.mark.slow
def test_check_passes_in_the_venv(installed_scaffold):
    python, _ = installed_scaffold
    out = run(python, "-m", "cdadt", "check", MODEL, "--json", "--strict")
    document = json.loads(out.stdout)
    assert out.returncode == 0, out.stdout + out.stderr
    (model,) = document["models"]
    assert (model["model"], model["distribution"], model["passed"]) == (MODEL, DISTRIBUTION, True)
    statuses = {check["check"]: check["status"] for check in model["checks"]}
    # A camber moment that does not change with lift has no moment slope to differentiate.
    assert statuses.pop("moment_slope_gradients") == "skipped"
    assert set(statuses.values()) == {"passed"}, statuses
    assert document["checks_run"] == len(statuses) + 1 == len(check_ids())


@pytest.mark.slow
def test_generated_tests_pass_under_pytest(installed_scaffold):
    python, directory = installed_scaffold
    out = run(python, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-W", "error", "tests", cwd=directory)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"{len(check_ids()) - 1} passed, 1 skipped" in out.stdout  # the moment slope's check: see above


@pytest.mark.parametrize("name", ["polar", "openavl", "Polar", "polar_"])
def test_refuses_names_that_would_replace_a_shipped_distribution(tmp_path, name):
    with pytest.raises(ValueError, match="would write the distribution cdadt-(polar|openavl).*replace it"):
        scaffold_model(name, tmp_path / "x")
    assert not (tmp_path / "x").exists()


def test_refuses_non_ascii_names_and_normalizes_underscores(tmp_path):
    with pytest.raises(ValueError, match="ASCII Python identifier"):
        scaffold_model("café_polar", tmp_path / "a")
    with pytest.raises(ValueError, match="no usable distribution name"):
        scaffold_model("__", tmp_path / "b")
    names = scaffold_names("_my__odd_polar_")
    assert names["distribution"] == "cdadt-my-odd-polar" and names["package"] == "cdadt_my_odd_polar"
    assert names["cls"] == "MyOddPolarLoads"
    # PEP 508: letters, digits, and -._ inside only; the scaffold writes the normalized form.
    pattern = re.compile(r"^[a-z0-9]([a-z0-9-]*[a-z0-9])?$")
    for name in ("_a", "a_", "a__b", "X1_y2", "_9"):
        assert pattern.match(scaffold_names(name)["distribution"]), name


def test_cli_warns_when_an_installed_model_has_the_name(tmp_path):
    out = run(sys.executable, "-m", "cdadt", "new-model", "parabolic_polar", tmp_path / "x")
    assert out.returncode == 0, out.stderr
    assert "warning: a model named 'parabolic_polar' is already installed (cdadt-polar" in out.stderr
    quiet = run(sys.executable, "-m", "cdadt", "new-model", "unused_name_polar", tmp_path / "y")
    assert quiet.returncode == 0 and "warning" not in quiet.stderr


def test_pyproject_pins_cdadt_names_a_license_and_the_readme_says_how_to_get_pytest(tmp_path):
    target = scaffold_model(SCRATCH, tmp_path / "out")
    project = tomllib.loads((target / "pyproject.toml").read_text())["project"]
    assert project["license"] == {"text": "MIT"}
    (cdadt_requirement,) = [d for d in project["dependencies"] if d.startswith("cdadt")]
    assert re.fullmatch(r"cdadt>=\d+\.\d+,<\d+(\.\d+)?", cdadt_requirement), cdadt_requirement
    assert project["optional-dependencies"]["test"] == ["pytest"]
    assert 'pip install -e ".[test]"' in (target / "README.md").read_text()
