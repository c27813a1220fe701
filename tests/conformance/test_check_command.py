"""``cdadt check`` end to end: real worker processes, a third-party distribution, crashes reported."""

from __future__ import annotations

import json
import os
import subprocess
import sys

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


def cdadt(*args, path=None):
    env = dict(os.environ)
    if path is not None:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(path), env.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, "-m", "cdadt", "check", *args], capture_output=True, text=True, env=env, check=False
    )


def test_check_parabolic_polar_json_passes_with_the_documented_shape():
    completed = cdadt("parabolic_polar", "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    document = json.loads(completed.stdout)
    assert set(document) == {"checks_run", "models", "provenance"}
    # What a plugin's README may state: the cdadt and models API the suite passed on.
    assert document["provenance"]["cdadt"] and document["provenance"]["models_api"] == "1.1"
    (plugin,) = document["provenance"]["plugins"]
    assert (plugin["distribution"], plugin["models"]) == ("cdadt-polar", ["parabolic_polar"])
    assert completed.stderr.count("passes cdadt check") == 0  # the line is the table's, never beside JSON
    (model,) = document["models"]
    assert set(model) == {"model", "distribution", "passed", "checks"}
    assert (model["model"], model["distribution"], model["passed"]) == ("parabolic_polar", "cdadt-polar", True)
    assert document["checks_run"] == len(model["checks"]) >= 16
    for check in model["checks"]:
        assert set(check) == {"check", "status", "message", "seconds", "worst_error", "tolerance"}
        assert check["status"] == "passed" and isinstance(check["seconds"], float)
    measured = {check["check"]: check for check in model["checks"] if check["tolerance"] is not None}
    assert set(measured) == {"gradient_accuracy", "moment_gradient_accuracy", "adapter_partials"}
    for check in measured.values():
        assert 0.0 <= check["worst_error"] < check["tolerance"] == 1e-5


def test_crashing_models_are_reported_and_the_others_still_run(make_distribution):
    path = make_distribution(
        "third-party-models",
        "1.0",
        {"models": "third_party_models", "broken": "missing_module_of_a_broken_plugin"},
        {"third_party_models": THIRD_PARTY},
    )
    # Named rather than all installed, so the run does not depend on which other models exist;
    # "third_party_missing" is the model the broken plugin would have provided.
    named = ["parabolic_polar", "third_party_polar", "third_party_segfault", "third_party_exit", "third_party_missing"]
    completed = cdadt(*named, "--json", "--jobs", "2", path=path)
    assert completed.returncode == 1, completed.stderr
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


def test_warnings_fail_only_with_strict_and_the_summary_is_a_table(make_distribution):
    path = make_distribution("sweep-claimed", "1.0", {"models": "sweep_claimed"}, {"sweep_claimed": OVER_DECLARED})
    relaxed = cdadt("sweep_claimed", path=path)
    assert relaxed.returncode == 0, relaxed.stdout + relaxed.stderr
    assert "sweep_claimed: sparsity [warning]" in relaxed.stdout
    assert relaxed.stdout.splitlines()[0].split() == [
        "model", "distribution", "passed", "failed", "warning", "skipped", "error", "seconds", "verdict"
    ]  # fmt: skip
    assert "[1/1] sweep_claimed: passed" in relaxed.stderr  # progress lines when stderr is not a terminal
    assert relaxed.stdout.rstrip().endswith(
        f"a plugin's README may state: passes cdadt check (cdadt {__version__}, models API 1.1)"
    )
    strict = cdadt("sweep_claimed", "--strict", "--json", path=path)
    assert strict.returncode == 1
    assert json.loads(strict.stdout)["models"][0]["passed"] is False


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


def test_only_runs_the_named_checks_and_refuses_unknown_ids():
    completed = cdadt("parabolic_polar", "--only", "sparsity,gradient_accuracy", "--json")
    assert completed.returncode == 0, completed.stderr
    (model,) = json.loads(completed.stdout)["models"]
    assert [check["check"] for check in model["checks"]] == ["gradient_accuracy", "sparsity"]  # suite order
    table = cdadt("parabolic_polar", "--only", "gradient_accuracy")
    assert "worst errors of the derivative checks" in table.stdout
    assert "parabolic_polar  gradient_accuracy" in table.stdout and "1e-05" in table.stdout
    wrong = cdadt("--only", "gradient_acuracy")
    assert wrong.returncode == 2 and "no check is named 'gradient_acuracy'" in wrong.stderr
