"""Discovery: installed models found by name; broken plugins reported, never hiding others."""

import json
import os
import subprocess
import sys
from importlib import metadata

import pytest

from cdadt.plugins import PluginError, get_model, installed_models
from cdadt_polar import PolarLoads

GOOD_MODEL = """
import numpy as np
from cdadt import hookimpl
from cdadt.models import AeroCoefficients, AerodynamicLoads

class {cls}(AerodynamicLoads):
    model_name = "{name}"
    DRAG_DEPENDS_ON = ("CD0",)

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        return cls()

    def coefficients(self, condition, planform):
        return AeroCoefficients(CL=condition.CL, CD=0.02)

    def drag_gradients(self, condition, planform):
        z = np.zeros_like(condition.CL)
        return {{n: z for n in self.GRADIENT_NAMES}}

@hookimpl
def cdadt_models():
    return [{cls}]
"""

BROKEN_HOOKS = {
    "import_fails": ("raise ImportError('no solver here')", "failed to load: ImportError: no solver here"),
    "hook_raises": (
        "from cdadt import hookimpl\n@hookimpl\ndef cdadt_models():\n    raise RuntimeError('licence expired')",
        "cdadt_models() of 'broken = import_fails' raised RuntimeError: licence expired",
    ),
    "no_hook": ("x = 1", "has no @hookimpl cdadt_models()"),
    "not_a_model": (
        "from cdadt import hookimpl\n@hookimpl\ndef cdadt_models():\n    return [dict]",
        "is not an AerodynamicLoads subclass",
    ),
    "not_a_list": (
        "from cdadt import hookimpl\n@hookimpl\ndef cdadt_models():\n    return 42",
        "must return a list of classes, got 42",
    ),
}


def entry_points_in(path):
    return [ep for dist in metadata.distributions(path=[str(path)]) for ep in dist.entry_points if ep.group == "cdadt"]


def test_parabolic_polar_is_installed_and_found_by_name():
    (record,) = [r for r in installed_models() if r.model_name == "parabolic_polar"]
    assert record.status == "ok" and record.error is None
    assert record.distribution == "cdadt-polar" and record.model_class is PolarLoads
    assert record.as_dict()["drag_depends_on"] == ["CL", "CD0", "e", "AR"]
    assert get_model("parabolic_polar") is PolarLoads


def test_unknown_name_lists_the_installed_ones():
    with pytest.raises(
        PluginError,
        match=r"no installed loads model is named 'vortex_latice'; did you mean vortex_lattice\? installed: .*polar",
    ):
        get_model("vortex_latice")


def test_third_party_model_is_found_by_name(make_distribution, monkeypatch):
    path = make_distribution(
        "acme-loads", "2.1", {"acme": "acme_loads"}, {"acme_loads": GOOD_MODEL.format(cls="Acme", name="acme")}
    )
    monkeypatch.syspath_prepend(str(path))
    (record,) = installed_models(entry_points_in(path))
    assert (record.model_name, record.distribution, record.version, record.status) == (
        "acme",
        "acme-loads",
        "2.1",
        "ok",
    )
    assert record.class_path == "acme_loads.Acme"
    assert get_model("acme", entry_points_in(path)).__name__ == "Acme"


@pytest.mark.parametrize("case", sorted(BROKEN_HOOKS))
def test_a_broken_plugin_is_reported_and_hides_nothing(case, make_distribution, monkeypatch):
    source, reason = BROKEN_HOOKS[case]
    module = f"plugin_{case}"
    make_distribution("broken-plugin", "0.1", {"broken": module}, {module: source})
    path = make_distribution(
        "acme-loads", "2.1", {"acme": "acme_ok"}, {"acme_ok": GOOD_MODEL.format(cls="Acme", name="acme")}
    )
    monkeypatch.syspath_prepend(str(path))
    records = {r.distribution: r for r in installed_models(entry_points_in(path))}
    assert records["acme-loads"].status == "ok"
    broken = records["broken-plugin"]
    assert broken.status == "broken" and broken.model_class is None
    assert reason.replace("import_fails", module) in broken.error


@pytest.mark.parametrize(
    ("attributes", "reason"),
    [
        ('model_name = ""', "model_name must be a non-empty string"),
        ('model_name = "vortex-lattice"', "model_name must be a Python identifier, got 'vortex-lattice'"),
        ('model_name = "bad"\n    DRAG_DEPENDS_ON = ("CL", "reynolds")', "DRAG_DEPENDS_ON names ['reynolds']"),
        ('model_name = "bad"\n    GRADIENT_NAMES = ("CL",)', "GRADIENT_NAMES must be"),
    ],
)
def test_invalid_model_classes_are_broken_with_the_reason(attributes, reason, make_distribution, monkeypatch):
    source = GOOD_MODEL.format(cls="Bad", name="bad").replace(
        'model_name = "bad"\n    DRAG_DEPENDS_ON = ("CD0",)', attributes
    )
    module = f"bad_loads_{abs(hash(attributes))}"  # fresh per case: sys.modules would reuse one
    path = make_distribution("bad-loads", "1.0", {"bad": module}, {module: source})
    monkeypatch.syspath_prepend(str(path))
    (record,) = installed_models(entry_points_in(path))
    assert record.status == "broken" and reason in record.error


def test_unimplemented_abstract_methods_are_reported(make_distribution, monkeypatch):
    source = GOOD_MODEL.format(cls="Half", name="half").replace("def drag_gradients", "def _drag_gradients")
    path = make_distribution("half-loads", "1.0", {"half": "half_loads"}, {"half_loads": source})
    monkeypatch.syspath_prepend(str(path))
    (record,) = installed_models(entry_points_in(path))
    assert record.status == "broken" and "does not implement drag_gradients" in record.error
    with pytest.raises(PluginError, match="'half' cannot be used: .*does not implement drag_gradients"):
        get_model("half", entry_points_in(path))


def test_two_distributions_claiming_one_name_are_both_named(make_distribution, monkeypatch):
    make_distribution(
        "first-loads", "1.0", {"first": "first_loads"}, {"first_loads": GOOD_MODEL.format(cls="A", name="twin")}
    )
    path = make_distribution(
        "second-loads", "3.0", {"second": "second_loads"}, {"second_loads": GOOD_MODEL.format(cls="B", name="twin")}
    )
    monkeypatch.syspath_prepend(str(path))
    records = installed_models(entry_points_in(path))
    assert [r.status for r in records] == ["broken", "broken"]
    with pytest.raises(
        PluginError, match="registered by more than one distribution: first-loads 1.0 and second-loads 3.0"
    ):
        get_model("twin", entry_points_in(path))


def run_cdadt(*args, pythonpath=None):
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(pythonpath), env.get("PYTHONPATH")]))
    return subprocess.run([sys.executable, "-m", "cdadt", *args], capture_output=True, text=True, env=env, timeout=120)


def test_cli_models_json_lists_polar_ok():
    result = run_cdadt("models", "--json")
    assert result.returncode == 0, result.stderr
    records = json.loads(result.stdout)
    (polar,) = [r for r in records if r["model_name"] == "parabolic_polar"]
    assert polar == {
        "model_name": "parabolic_polar",
        "role": "complete",
        "distribution": "cdadt-polar",
        "version": polar["version"],
        "license": "MIT",
        "requires_api": [1, 1],
        "class": "cdadt_polar.polar.PolarLoads",
        "drag_depends_on": ["CL", "CD0", "e", "AR"],
        "status": "ok",
        "error": None,
    }


def test_cli_end_to_end_with_a_third_party_and_a_broken_plugin(make_distribution):
    make_distribution(
        "acme-loads", "2.1", {"acme": "acme_e2e"}, {"acme_e2e": GOOD_MODEL.format(cls="Acme", name="acme")}
    )
    path = make_distribution(
        "broken-plugin", "0.1", {"broken": "broken_e2e"}, {"broken_e2e": "raise ImportError('gone')"}
    )
    result = run_cdadt("models", "--json", pythonpath=path)
    assert result.returncode == 1
    records = {r["distribution"]: r for r in json.loads(result.stdout)}
    assert records["acme-loads"]["model_name"] == "acme" and records["acme-loads"]["status"] == "ok"
    assert records["cdadt-polar"]["status"] == "ok"
    assert records["broken-plugin"]["status"] == "broken" and "ImportError: gone" in records["broken-plugin"]["error"]

    table = run_cdadt("models", pythonpath=path)
    assert table.returncode == 1
    assert "acme" in table.stdout and "parabolic_polar" in table.stdout and "broken" in table.stdout
    assert "cdadt: broken plugin broken-plugin" in table.stderr and "Traceback" not in table.stderr


def test_cli_duplicate_names_fail_naming_both(make_distribution):
    make_distribution(
        "first-loads", "1.0", {"first": "first_dup"}, {"first_dup": GOOD_MODEL.format(cls="A", name="twin")}
    )
    path = make_distribution(
        "second-loads", "3.0", {"second": "second_dup"}, {"second_dup": GOOD_MODEL.format(cls="B", name="twin")}
    )
    result = run_cdadt("models", "--json", pythonpath=path)
    assert result.returncode == 1
    errors = [r["error"] for r in json.loads(result.stdout) if r["model_name"] == "twin"]
    assert len(errors) == 2 and all("first-loads 1.0 and second-loads 3.0" in e for e in errors)


def test_cli_version_and_errors_are_one_line(monkeypatch, capsys):
    from cdadt import __version__, cli

    assert run_cdadt("--version").stdout.strip() == f"cdadt {__version__}"

    def explode():
        raise PluginError("metadata is unreadable")

    monkeypatch.setattr("cdadt.plugins.installed_models", explode)
    assert cli.main(["models"]) == 1
    assert capsys.readouterr().err == "cdadt: error: metadata is unreadable\n"
    with pytest.raises(PluginError):
        cli.main(["--debug", "models"])


@pytest.fixture
def fresh_discovery():
    """Discovery forgotten before and after: a test that changes what is installed leaves no trace."""
    from cdadt.plugins import refresh_installed_models

    refresh_installed_models()
    yield refresh_installed_models
    refresh_installed_models()


def test_the_installed_entry_points_are_read_once_per_process(fresh_discovery, monkeypatch):
    import cdadt.plugins as plugins

    reads = []
    real = plugins._group_entry_points
    monkeypatch.setattr(plugins, "_group_entry_points", lambda: reads.append(1) or real())
    first = installed_models()
    assert installed_models() == first and get_model("parabolic_polar") is PolarLoads
    assert len(reads) == 1
    fresh_discovery()
    assert installed_models() == first and len(reads) == 2


def test_a_refresh_finds_a_distribution_installed_meanwhile_and_a_broken_one_stays_reported(
    fresh_discovery, make_distribution, monkeypatch
):
    before = {r.model_name for r in installed_models()}
    make_distribution("broken-plugin", "0.1", {"broken": "plugin_broken"}, {"plugin_broken": "raise ImportError('x')"})
    path = make_distribution(
        "acme-loads", "2.1", {"acme": "acme_ok"}, {"acme_ok": GOOD_MODEL.format(cls="Acme", name="acme")}
    )
    monkeypatch.syspath_prepend(str(path))
    assert "acme" not in {r.model_name for r in installed_models()}  # read before it was installed
    fresh_discovery()
    for _ in range(2):  # read once, then from what was read: the broken one each time
        records = {r.distribution: r for r in installed_models()}
        assert records["acme-loads"].status == "ok" and records["broken-plugin"].status == "broken"
        assert "failed to load: ImportError: x" in records["broken-plugin"].error
    assert get_model("acme").__name__ == "Acme"
    assert before < {r.model_name for r in installed_models()}
