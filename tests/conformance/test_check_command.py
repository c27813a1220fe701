"""``cdadt check`` end to end: real worker processes, a third-party distribution, crashes reported."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from cdadt import __version__

THIRD_PARTY = """
import os
import signal

from cdadt import hookimpl
from cdadt_polar import PolarLoads


class ThirdPartyPolar(PolarLoads):
    model_name = "third_party_polar"


class Segfaults(PolarLoads):
    model_name = "third_party_segfault"

    def coefficients(self, condition, planform):
        os.kill(os.getpid(), signal.SIGSEGV)


class ExitsQuietly(PolarLoads):
    model_name = "third_party_exit"

    def coefficients(self, condition, planform):
        os._exit(0)


@hookimpl
def cdadt_models():
    return [ThirdPartyPolar, Segfaults, ExitsQuietly]
"""

OVER_DECLARED = """
from cdadt import hookimpl
from cdadt_polar import PolarLoads


class SweepClaimed(PolarLoads):
    model_name = "sweep_claimed"
    DRAG_DEPENDS_ON = (*PolarLoads.DRAG_DEPENDS_ON, "sweep")


@hookimpl
def cdadt_models():
    return [SweepClaimed]
"""


def cdadt(*args, path=None, **environment):
    env = dict(os.environ, **environment)
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(path), env.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, "-m", "cdadt", "check", *args], capture_output=True, text=True, env=env, check=False
    )


@pytest.mark.slow
def test_check_parabolic_polar_json_passes_with_the_documented_shape():
    completed = cdadt("parabolic_polar", "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    document = json.loads(completed.stdout)
    assert set(document) == {"checks_run", "models", "provenance", "error"} and document["error"] is None
    # What a plugin's README may state: the cdadt and models API the suite passed on.
    assert document["provenance"]["cdadt"] and document["provenance"]["models_api"] == "1.1"
    (plugin,) = document["provenance"]["plugins"]
    assert (plugin["distribution"], plugin["models"]) == ("cdadt-polar", ["parabolic_polar"])
    assert completed.stderr.count("passes cdadt check") == 0  # the line is the table's, never beside JSON
    # The defaults, then the polar's one declared variant (a cambered wing: a moment that moves with lift).
    model, variant = document["models"]
    assert variant["options"] == {"cm0": -0.05, "x_ac": 0.32} and variant["passed"]
    assert set(model) == {"model", "distribution", "options", "case", "passed", "points", "coverage", "checks"}
    assert (model["model"], model["distribution"], model["passed"]) == ("parabolic_polar", "cdadt-polar", True)
    assert model["options"] == {} and model["case"] is None
    assert document["checks_run"] == len(model["checks"]) + len(variant["checks"]) and len(model["checks"]) >= 26
    for check in model["checks"]:
        assert set(check) == {
            "check", "status", "message", "seconds", "worst_error", "tolerance", "evaluations", "points", "coverage"
        }  # fmt: skip
        assert check["status"] == "passed" and isinstance(check["seconds"], float)
    measured = {check["check"]: check for check in model["checks"] if check["tolerance"] is not None}
    assert set(measured) == {
        "gradient_accuracy", "moment_gradient_accuracy", "moment_slope_gradients", "adapter_partials", "between_samples"
    }  # fmt: skip
    for name in ("gradient_accuracy", "moment_gradient_accuracy", "moment_slope_gradients", "adapter_partials"):
        assert 0.0 <= measured[name]["worst_error"] < measured[name]["tolerance"] == 1e-5
    assert 0.0 <= measured["between_samples"]["worst_error"] < measured["between_samples"]["tolerance"] == 1.0
    # The flown envelope, covered; each check's evaluations counted.
    low, high = model["coverage"]["CL"]
    assert low <= -0.3 and high >= 2.2
    assert model["coverage"]["mach"][1] >= 0.9 and model["coverage"]["altitude"][1] >= 13000.0
    assert model["points"] == sum(check["points"] for check in model["checks"]) > 0
    assert all(check["evaluations"] > 0 for check in model["checks"] if check["check"] == "gradient_accuracy")
    # Progress on stderr, per check and per model; nothing but the JSON document on stdout.
    assert "  parabolic_polar: gradient_accuracy passed" in completed.stderr
    # The two configurations run at once: either may finish first.
    assert re.search(r"^\[[12]/2\] parabolic_polar: passed", completed.stderr, re.M), completed.stderr


@pytest.mark.slow
def test_crashing_models_are_reported_and_the_others_still_run(make_distribution, tmp_path_factory):
    temporary = tmp_path_factory.mktemp("system-temporary")
    path = make_distribution(
        "third-party-models",
        "1.0",
        {"models": "third_party_models", "broken": "missing_module_of_a_broken_plugin"},
        {"third_party_models": THIRD_PARTY},
    )
    # Named rather than all installed, so the run does not depend on which other models exist;
    # "third_party_missing" is the model the broken plugin would have provided.
    named = ["parabolic_polar", "third_party_polar", "third_party_segfault", "third_party_exit", "third_party_missing"]
    completed = cdadt(*named, "--json", "--jobs", "2", path=path, TMPDIR=str(temporary))
    assert completed.returncode == 1, completed.stderr
    # The workers that died could not remove their working directories: the parent did.
    assert list(temporary.iterdir()) == []
    document = json.loads(completed.stdout)
    models = {entry["model"]: entry for entry in document["models"]}
    assert set(models) == {*named[:-1], "third_party_missing", "(broken = missing_module_of_a_broken_plugin)"}
    assert models["parabolic_polar"]["passed"] and models["third_party_polar"]["passed"]
    assert models["third_party_polar"]["distribution"] == "third-party-models"

    def failure(name):
        entry = models[name]
        assert not entry["passed"]
        return " ".join(c["message"] for c in entry["checks"] if c["status"] == "error")

    assert "was killed by SIGSEGV (signal 11)" in failure("third_party_segfault")
    assert "exited with code 0 before finishing" in failure("third_party_exit")
    assert "1 plugin(s) failed to load" in failure("third_party_missing")
    assert "ModuleNotFoundError" in failure("(broken = missing_module_of_a_broken_plugin)")
    assert document["checks_run"] == sum(len(entry["checks"]) for entry in document["models"])


@pytest.mark.slow
def test_warnings_fail_only_with_strict_and_the_summary_is_a_table(make_distribution):
    path = make_distribution("sweep-claimed", "1.0", {"models": "sweep_claimed"}, {"sweep_claimed": OVER_DECLARED})
    relaxed = cdadt("sweep_claimed", path=path)
    assert relaxed.returncode == 0, relaxed.stdout + relaxed.stderr
    assert "sweep_claimed: sparsity [warning]" in relaxed.stdout
    assert relaxed.stdout.splitlines()[0].split() == [
        "model", "distribution", "passed", "failed", "warning", "skipped", "error", "seconds", "verdict"
    ]  # fmt: skip
    # progress lines when stderr is not a terminal; the polar's variant is the subclass's too
    assert "[1/2] sweep_claimed" in relaxed.stderr and "[2/2] sweep_claimed" in relaxed.stderr
    assert relaxed.stdout.rstrip().endswith(
        f"a plugin's README may state: passes cdadt check (cdadt {__version__}, models API 1.1)"
    )
    # the same warning, now failing: the one check that gives it is enough
    strict = cdadt("sweep_claimed", "--strict", "--only", "sparsity", "--json", path=path)
    assert strict.returncode == 1
    (first, _) = json.loads(strict.stdout)["models"]
    assert first["passed"] is False and [c["status"] for c in first["checks"]] == ["warning"]


def test_an_unknown_model_is_a_failed_model():
    completed = cdadt("no_such_model", "--json")
    assert completed.returncode == 1
    (entry,) = json.loads(completed.stdout)["models"]
    assert "no installed loads model is named 'no_such_model'" in entry["checks"][0]["message"]
    (misspelled,) = json.loads(cdadt("parabolic_polr", "--json").stdout)["models"]
    assert "'parabolic_polr'; did you mean parabolic_polar? installed:" in misspelled["checks"][0]["message"]


def test_list_names_every_check_with_one_line():
    from cdadt.conformance import check_ids

    completed = cdadt("--list")
    assert completed.returncode == 0, completed.stderr
    lines = completed.stdout.splitlines()
    assert [line.split()[0] for line in lines] == list(check_ids())
    assert all(len(line.split(maxsplit=1)) == 2 for line in lines)
    listed = json.loads(cdadt("--list", "--json").stdout)
    assert [entry["check"] for entry in listed] == list(check_ids()) and all(entry["description"] for entry in listed)


@pytest.mark.slow
def test_only_runs_the_named_checks_and_refuses_unknown_ids():
    completed = cdadt("parabolic_polar", "--only", "sparsity,gradient_accuracy", "--json")
    assert completed.returncode == 0, completed.stderr
    for model in json.loads(completed.stdout)["models"]:  # the defaults and the declared variant
        assert [check["check"] for check in model["checks"]] == ["gradient_accuracy", "sparsity"]  # suite order
    table = cdadt("parabolic_polar", "--only", "gradient_accuracy")
    assert "worst errors of the derivative checks" in table.stdout
    assert re.search(r"^parabolic_polar +gradient_accuracy", table.stdout, flags=re.MULTILINE)
    assert "1e-05" in table.stdout
    wrong = cdadt("--only", "gradient_acuracy")
    assert wrong.returncode == 1 and "no check is named 'gradient_acuracy'" in wrong.stderr


UNCHECKED_OPTION = """
from cdadt import hookimpl
from cdadt.models import AeroCoefficients
from cdadt_polar import PolarLoads


class ScaledPolar(PolarLoads):
    model_name = "scaled_polar"
    OPTIONS = {"scale": 1.0}

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=self.options["scale"] * plain.CD)


@hookimpl
def cdadt_models():
    return [ScaledPolar]
"""


@pytest.mark.slow
def test_each_declared_variant_is_a_model_entry_of_its_own_and_option_checks_one_configuration():
    completed = cdadt("viscous_lift", "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    entries = json.loads(completed.stdout)["models"]
    assert [(entry["model"], entry["options"]) for entry in entries] == [
        ("viscous_lift", {}),
        ("viscous_lift", {"factor": 0.25}),
    ]
    configured = cdadt("viscous_lift", "--option", "factor=0.5", "--json")
    assert configured.returncode == 0, configured.stderr
    (entry,) = json.loads(configured.stdout)["models"]
    assert entry["options"] == {"factor": 0.5} and entry["passed"]
    table = cdadt("viscous_lift", "--option", "factor=0.5", "--only", "gradient_accuracy")
    assert "viscous_lift [factor=0.5]" in table.stdout
    assert "evaluations of coefficients() and drag_gradients() per check" in table.stdout
    unknown = cdadt("viscous_lift", "--option", "nope=1", "--json")
    assert unknown.returncode == 1
    assert "viscous_lift has no option 'nope'" in json.loads(unknown.stdout)["models"][0]["checks"][0]["message"]
    malformed = cdadt("viscous_lift", "--option", "factor")
    assert malformed.returncode == 1 and "--option" in malformed.stderr


@pytest.mark.slow
def test_an_option_without_a_declared_variant_fails_only_under_strict(make_distribution):
    path = make_distribution("scaled-polar", "1.0", {"models": "scaled_polar"}, {"scaled_polar": UNCHECKED_OPTION})
    relaxed = cdadt("scaled_polar", "--only", "option_variants", path=path)
    assert relaxed.returncode == 0, relaxed.stdout + relaxed.stderr
    assert "scaled_polar: option_variants [warning]" in relaxed.stdout and "declares no CHECK_OPTIONS" in relaxed.stdout
    strict = cdadt("scaled_polar", "--only", "option_variants", "--strict", path=path)
    assert strict.returncode == 1
    # What a declared variant would have found: at scale 1.1 the gradients are 10 % off.
    scaled = cdadt("scaled_polar", "--option", "scale=1.1", "--only", "gradient_accuracy", "--json", path=path)
    assert scaled.returncode == 1 and "d CD/d" in json.loads(scaled.stdout)["models"][0]["checks"][0]["message"]
