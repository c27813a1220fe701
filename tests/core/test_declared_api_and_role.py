"""What a model declares about itself: the models API it was written for, and its role."""

import json
import os
import subprocess
import sys
from importlib import metadata

import pytest

from cdadt.models import API_VERSION, AerodynamicLoads
from cdadt.models.contract import contract_problems
from cdadt.plugins import PluginError, api_incompatibility, compose_installed, get_model, installed_models

MODEL = """
import numpy as np
from cdadt import hookimpl
from cdadt.models import AeroCoefficients, AerodynamicLoads

class {cls}(AerodynamicLoads):
    model_name = "{name}"
    DRAG_DEPENDS_ON = ("CD0",)
{declaration}
    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        raise RuntimeError("{name} was built")

    def coefficients(self, condition, planform):
        return AeroCoefficients(CL=condition.CL, CD=0.02)

    def drag_gradients(self, condition, planform):
        z = np.zeros_like(condition.CL)
        return {{n: z for n in self.GRADIENT_NAMES}}

@hookimpl
def cdadt_models():
    return [{cls}]
"""


def model_source(cls, name, declaration=""):
    return MODEL.format(cls=cls, name=name, declaration=f"    {declaration}\n" if declaration else "")


def entry_points_in(path):
    return [ep for dist in metadata.distributions(path=[str(path)]) for ep in dist.entry_points if ep.group == "cdadt"]


@pytest.fixture
def future_and_plain(make_distribution, monkeypatch):
    """A distribution written for models API 2.0 and one that declares no API, side by side."""
    make_distribution(
        "future-loads",
        "9.0",
        {"future": "future_loads"},
        {"future_loads": model_source("Future", "future", "REQUIRES_API = (2, 0)")},
    )
    path = make_distribution(
        "plain-loads", "1.0", {"plain": "plain_loads"}, {"plain_loads": model_source("Plain", "plain")}
    )
    monkeypatch.syspath_prepend(str(path))
    return path


def run_cdadt(*args, pythonpath=None):
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath), env.get("PYTHONPATH")]))
    return subprocess.run([sys.executable, "-m", "cdadt", *args], capture_output=True, text=True, env=env, timeout=300)


# --- the declared API ------------------------------------------------------------------------


def test_api_version_is_one_one_and_the_default_declaration_is_one_zero():
    assert API_VERSION == (1, 1)
    assert AerodynamicLoads.REQUIRES_API == (1, 0)


@pytest.mark.parametrize(
    ("required", "reason"),
    [
        ((2, 0), "written for models API 2.0; this cdadt provides 1.1"),
        ((1, 2), "written for models API 1.2; this cdadt provides 1.1"),
        ((1, 1), None),
        ((1, 0), None),
        ((0, 9), None),
    ],
)
def test_a_newer_major_or_minor_is_incompatible_an_older_one_is_not(required, reason):
    assert api_incompatibility(required, (1, 1)) == reason


def test_a_model_written_for_api_two_is_incompatible_and_hides_nothing(future_and_plain):
    records = {r.distribution: r for r in installed_models(entry_points_in(future_and_plain))}
    future, plain = records["future-loads"], records["plain-loads"]
    assert future.status == "incompatible" and future.model_name == "future"
    assert future.error == "written for models API 2.0; this cdadt provides 1.1"
    assert future.as_dict()["requires_api"] == [2, 0]
    # The model that declares nothing is taken as written for 1.0, which 1.1 runs.
    assert plain.status == "ok" and plain.requires_api == (1, 0) and plain.as_dict()["requires_api"] == [1, 0]
    with pytest.raises(
        PluginError, match=r"'future' cannot be used: written for models API 2.0; this cdadt provides 1\.1"
    ):
        get_model("future", entry_points_in(future_and_plain))  # refused before build() could raise


@pytest.mark.parametrize("declared", ['"2.0"', "(2, 0, 1)", "(1, -1)", "(True, 0)", "[1, 1]"])
def test_a_malformed_declaration_is_refused_at_class_creation(declared):
    with pytest.raises(TypeError, match=r"REQUIRES_API must be \(major, minor\), two non-negative integers"):
        type("Odd", (AerodynamicLoads,), {"model_name": "odd", "REQUIRES_API": eval(declared)})


def test_a_declaration_changed_after_class_creation_is_a_contract_problem():
    class Later(AerodynamicLoads):
        model_name = "later"

    Later.REQUIRES_API = "1.1"
    Later.ROLE = "addition"
    problems = " | ".join(contract_problems(Later))
    assert "Later.REQUIRES_API must be (major, minor)" in problems
    assert "Later.ROLE must be 'complete' or 'increment', got 'addition'" in problems


@pytest.mark.slow
def test_the_cli_lists_the_incompatible_model_refuses_it_by_name_and_keeps_the_shipped_ones(future_and_plain):
    listed = run_cdadt("models", "--json", pythonpath=future_and_plain)
    assert listed.returncode == 1
    records = {r["model_name"]: r for r in json.loads(listed.stdout)}
    assert records["future"]["status"] == "incompatible" and "models API 2.0" in records["future"]["error"]
    assert records["plain"]["status"] == "ok"
    for shipped in ("parabolic_polar", "vortex_lattice", "korn_wave"):
        assert records[shipped]["status"] == "ok" and records[shipped]["requires_api"] == [1, 1]
    assert records["vortex_lattice"]["license"] == "GPL-3.0-or-later"

    table = run_cdadt("models", pythonpath=future_and_plain)
    assert table.returncode == 1
    header = table.stdout.splitlines()[0].split()
    assert header == ["model", "role", "distribution", "version", "license", "API", "depends", "on", "status"]
    assert "cdadt: incompatible plugin future-loads" in table.stderr and "this cdadt provides 1.1" in table.stderr

    check = run_cdadt("check", "future", "--json", pythonpath=future_and_plain)
    assert check.returncode == 1
    (model,) = json.loads(check.stdout)["models"]
    assert model["model"] == "future" and not model["passed"]
    assert "written for models API 2.0; this cdadt provides 1.1" in model["checks"][0]["message"]

    run = run_cdadt("run", "--model", "future", pythonpath=future_and_plain)
    assert run.returncode == 1
    assert "'future' cannot be used: written for models API 2.0; this cdadt provides 1.1" in run.stderr
    assert "was built" not in run.stderr and "Traceback" not in run.stderr


# --- the role --------------------------------------------------------------------------------


def test_the_shipped_increments_say_so_and_the_wings_are_complete():
    roles = {r.model_name: r.role for r in installed_models() if r.status == "ok"}
    assert roles["korn_wave"] == roles["viscous_lift"] == "increment"
    assert roles["parabolic_polar"] == roles["vortex_lattice"] == roles["openaerostruct"] == "complete"
    assert AerodynamicLoads.ROLE == "complete"


@pytest.mark.parametrize("role", ["incremental", "", None, 1])
def test_a_role_outside_the_two_is_refused_at_class_creation(role):
    with pytest.raises(TypeError, match=f"Odd.ROLE must be 'complete' or 'increment', got {role!r}"):
        type("Odd", (AerodynamicLoads,), {"model_name": "odd", "ROLE": role})


def test_an_increment_alone_is_a_model_for_the_checks_and_refused_for_a_mission():
    assert get_model("korn_wave").model_name == "korn_wave"  # what the conformance suite evaluates
    with pytest.raises(PluginError, match=r"korn_wave is an increment .* use it as `parabolic_polar\+korn_wave`"):
        compose_installed([("korn_wave", {})])


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("korn_wave+viscous_lift", r"korn_wave is an increment .*`parabolic_polar\+korn_wave\+viscous_lift`"),
        ("korn_wave+vortex_lattice", r"korn_wave is an increment .*`vortex_lattice\+korn_wave`"),
        (
            "parabolic_polar+vortex_lattice",
            "vortex_lattice is a complete model, so it cannot be added to parabolic_polar",
        ),
    ],
)
def test_a_buildup_holds_its_parts_to_their_roles(name, message):
    with pytest.raises(PluginError, match=message):
        get_model(name)
    assert get_model("vortex_lattice+korn_wave+viscous_lift").ROLE == "complete"


@pytest.mark.slow
def test_run_refuses_an_increment_at_once_with_the_fix():
    # "At once" is structural here (no mission is set up, no stage flown); its time is the
    # process start-up's, which benchmarks/startup.py measures.
    result = run_cdadt("run", "--model", "korn_wave")
    assert result.returncode == 1 and result.stdout == ""
    assert "korn_wave is an increment" in result.stderr and "use it as `parabolic_polar+korn_wave`" in result.stderr
    assert "setting up the mission" not in result.stderr and "stage 1/" not in result.stderr


def test_a_misspelled_model_name_suggests_the_close_ones():
    with pytest.raises(
        PluginError, match=r"'vortex_latice'; did you mean vortex_lattice\? installed: .*parabolic_polar"
    ):
        get_model("vortex_latice")
    with pytest.raises(PluginError, match=r"'nope'; installed: "):
        get_model("nope")
