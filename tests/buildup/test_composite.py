"""Drag buildup: the composition rule, its gradients, sparsity, order, workspaces and errors.

Composites of the equation models (parabolic_polar, korn_wave, viscous_lift) run in well under a
second each; the lattice composite's conformance and mission are in test_mission.py.
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys

import numpy as np
import pytest

from cdadt.cases import CaseError, load_case, parse_case
from cdadt.conformance import run_checks
from cdadt.conformance.derivative_checks import check_sparsity, gradient_errors
from cdadt.conformance.differences import GRADIENT_RTOL
from cdadt.conformance.panel import panel_condition, panel_wings
from cdadt.conformance.runner import run_check
from cdadt.conformance.suite import check_ids
from cdadt.models import AerodynamicLoads, CompositeLoads, CompositeWorkspace, LoadsError, compose
from cdadt.models.contract import model_name_problem
from cdadt.plugins import PluginError, compose_installed, get_model
from cdadt_buildup import KornWaveLoads, ViscousLiftLoads
from cdadt_polar import PolarLoads

CD0 = 0.02
E = 0.8


def evaluate(model, wing, condition, cd0=CD0):
    built = model.build(planform=wing, span_efficiency=E, zero_lift_drag=cd0, workspace=model.new_workspace())
    return built.coefficients(condition, wing), built.drag_gradients(condition, wing)


def test_composite_is_a_model_named_by_its_parts_with_the_union_of_dependences():
    model = compose(PolarLoads, KornWaveLoads, ViscousLiftLoads)
    assert issubclass(model, CompositeLoads) and issubclass(model, AerodynamicLoads)
    assert model.model_name == "parabolic_polar+korn_wave+viscous_lift"
    assert model.DRAG_DEPENDS_ON == ("CL", "CD0", "e", "AR", "sweep", "mach")
    assert model.parts() == (PolarLoads, KornWaveLoads, ViscousLiftLoads)
    assert model_name_problem(model) is None
    assert get_model("parabolic_polar+korn_wave+viscous_lift").DRAG_DEPENDS_ON == model.DRAG_DEPENDS_ON
    assert compose(PolarLoads) is PolarLoads


def test_drag_is_the_base_plus_each_increment_above_cd0_and_lift_is_the_base():
    wing = next(panel_wings()).planform
    condition = panel_condition()
    cd0 = np.linspace(0.018, 0.025, len(condition))  # one per point, to catch a scalar-only rule
    model = compose(PolarLoads, KornWaveLoads, ViscousLiftLoads)
    coefficients, gradients = evaluate(model, wing, condition, cd0)
    parts = [evaluate(part, wing, condition, cd0) for part in model.parts()]
    (base, base_gradients), increments = parts[0], parts[1:]
    expected = base.CD + sum(c.CD - cd0 for c, _ in increments)
    np.testing.assert_allclose(coefficients.CD, expected, rtol=1e-15)
    np.testing.assert_array_equal(coefficients.CL, base.CL)
    np.testing.assert_array_equal(coefficients.Cm, base.Cm)
    # The CD0 entry: base + sum(increment - 1); here 1 + (1 - 1) + (1 + K CL^2 - 1).
    expected_cd0 = base_gradients["CD0"] + sum(g["CD0"] - 1.0 for _, g in increments)
    np.testing.assert_allclose(gradients["CD0"], expected_cd0, rtol=1e-15)
    np.testing.assert_allclose(gradients["CD0"], 1.0 + 0.38 * condition.CL**2, rtol=1e-15)
    assert np.any(increments[0][0].CD - cd0 > 1e-4), "the panel must reach the Korn drag rise"


def test_composite_gradients_match_finite_differences():
    errors = gradient_errors(compose(PolarLoads, KornWaveLoads, ViscousLiftLoads))
    assert set(errors) == {"CL", "CD0", "e", "AR", "sweep", "mach"}
    assert max(e.error for e in errors.values()) < GRADIENT_RTOL, errors


def test_a_wrong_sum_rule_fails_the_gradient_check():
    class ForgetsTheMinusOne(compose(PolarLoads, ViscousLiftLoads)):
        def drag_gradients(self, condition, planform):
            gradients = super().drag_gradients(condition, planform)
            gradients["CD0"] = gradients["CD0"] + 1.0  # CD0 counted once per part
            return gradients

    errors = gradient_errors(ForgetsTheMinusOne)
    assert errors["CD0"].error > GRADIENT_RTOL


def test_the_equation_composite_passes_every_check_strictly():
    report = run_checks(get_model("parabolic_polar+korn_wave+viscous_lift"))
    assert report.passed(strict=True), [r for r in report.results if r.status != "passed"]


class MachBlindKorn(KornWaveLoads):
    """Korn's drag moves with Mach, but this variant does not declare it (nor return it)."""

    model_name = "mach_blind_korn"
    DRAG_DEPENDS_ON = ("CL", "CD0", "sweep")

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        del gradients["mach"]
        return gradients


def test_an_increment_that_under_declares_fails_the_composite_sparsity_check():
    composite = compose(PolarLoads, MachBlindKorn)
    assert "mach" not in composite.DRAG_DEPENDS_ON
    result = run_check(composite, check_sparsity)
    assert result.status == "failed"
    assert "CD moves with mach" in result.message
    # The honest increment's composite passes the same check.
    assert run_check(compose(PolarLoads, KornWaveLoads), check_sparsity).status == "passed"


@pytest.mark.parametrize("order", list(itertools.permutations((PolarLoads, KornWaveLoads, ViscousLiftLoads))))
def test_three_parts_give_the_same_drag_in_any_order(order):
    wing = next(panel_wings()).planform
    condition = panel_condition()
    reference, reference_gradients = evaluate(compose(PolarLoads, KornWaveLoads, ViscousLiftLoads), wing, condition)
    coefficients, gradients = evaluate(compose(*order), wing, condition)
    np.testing.assert_allclose(coefficients.CD, reference.CD, rtol=1e-14, atol=0.0)
    for name, value in reference_gradients.items():
        np.testing.assert_allclose(gradients[name], value, rtol=1e-13, atol=1e-17, err_msg=name)


def test_each_part_gets_its_own_workspace_and_a_foreign_one_is_refused():
    model = get_model("parabolic_polar+korn_wave")
    first, second = model.new_workspace(), model.new_workspace()
    assert isinstance(first, CompositeWorkspace) and first is not second
    assert first.model_names == ("parabolic_polar", "korn_wave") and first.parts == (None, None)
    wing = next(panel_wings()).planform
    with pytest.raises(LoadsError, match=r"parabolic_polar\+korn_wave needs the workspace .* made for korn_wave"):
        foreign = CompositeWorkspace(("korn_wave",), (None,))
        model.build(planform=wing, span_efficiency=E, zero_lift_drag=CD0, workspace=foreign)
    with pytest.raises(LoadsError, match="got dict"):
        model.build(planform=wing, span_efficiency=E, zero_lift_drag=CD0, workspace={})


def test_options_reach_the_base_through_configured_and_each_increment_before_composing():
    composite = compose(PolarLoads, KornWaveLoads.configured(technology_factor=0.87))
    assert composite.INCREMENTS[0].options["technology_factor"] == 0.87
    with pytest.raises(LoadsError, match="parabolic_polar has no option 'spanwise_panels'"):
        composite.configured(spanwise_panels=30)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("parabolic_polar+nope", r"no installed loads model is named 'nope' in 'parabolic_polar\+nope'"),
        ("parabolic_polar+korn_wave+korn_wave", "'korn_wave' appears more than once"),
        ("parabolic_polar++korn_wave", "has an empty part"),
    ],
)
def test_a_bad_part_is_named(name, message):
    with pytest.raises(PluginError, match=message):
        get_model(name)


def test_a_part_refusing_an_option_is_named():
    with pytest.raises(LoadsError, match="korn_wave has no option 'panels'"):
        compose_installed([("parabolic_polar", {}), ("korn_wave", {"panels": 3})])
    with pytest.raises(LoadsError, match="korn_wave: thickness_to_chord must lie in"):
        compose_installed([("parabolic_polar", {}), ("korn_wave", {"thickness_to_chord": 1.5})])
    with pytest.raises(LoadsError, match="appears more than once"):
        compose(PolarLoads, ViscousLiftLoads, ViscousLiftLoads)


def test_a_plugin_cannot_register_a_plus_name():
    class Plus(PolarLoads):
        model_name = "a+b"

    assert "must be a Python identifier" in model_name_problem(Plus)


# --------------------------------------------------------------------------- case files

BUILDUP_CASE = {
    "model": {
        "name": "parabolic_polar",
        "add": [{"name": "korn_wave", "technology_factor": 0.87}, {"name": "viscous_lift", "factor": 0.4}],
    }
}


def test_case_file_model_add_tables_name_the_increments_and_their_options():
    from cdadt.adapter.solve.study import resolve_model

    case = parse_case(BUILDUP_CASE)
    assert [name for name, _ in case.model.parts] == ["parabolic_polar", "korn_wave", "viscous_lift"]
    model = resolve_model(case.model)
    assert model.model_name == "parabolic_polar+korn_wave+viscous_lift"
    assert model.INCREMENTS[0].options["technology_factor"] == 0.87
    assert model.INCREMENTS[1].options["factor"] == 0.4


def test_a_plus_name_and_add_tables_combine_and_a_repeat_is_refused_naming_it():
    case = parse_case({"model": {"name": "parabolic_polar+korn_wave", "add": [{"name": "viscous_lift"}]}})
    assert [name for name, _ in case.model.parts] == ["parabolic_polar", "korn_wave", "viscous_lift"]
    with pytest.raises(CaseError, match="'korn_wave' appears more than once"):
        parse_case({"model": {"name": "parabolic_polar+korn_wave", "add": [{"name": "korn_wave"}]}})


@pytest.mark.parametrize(
    ("model", "message"),
    [
        ({"name": "parabolic_polar", "add": {"name": "korn_wave"}}, "model.add must be an array of tables"),
        ({"name": "parabolic_polar", "add": [{"factor": 0.3}]}, r"model.add\[0\] has no name"),
        ({"name": "parabolic_polar", "add": [{"name": "a+b"}]}, r"model.add\[0\].name must be one model name"),
        ({"name": "parabolic_polar+"}, "model.name must be a model name, or model names joined by"),
    ],
)
def test_malformed_model_add_is_a_case_error(model, message):
    with pytest.raises(CaseError, match=message):
        parse_case({"model": model})


def test_study_names_the_part_that_is_missing_or_refuses_an_option():
    from cdadt.adapter.solve.study import resolve_model

    bad_option = parse_case({"model": {"name": "parabolic_polar", "add": [{"name": "korn_wave", "kappa": 1.0}]}})
    with pytest.raises(CaseError, match="model: korn_wave has no option 'kappa'"):
        resolve_model(bad_option.model)
    missing = parse_case({"model": {"name": "parabolic_polar", "add": [{"name": "wave"}]}})
    with pytest.raises(CaseError, match=r"model: no installed loads model is named 'wave' in 'parabolic_polar\+wave'"):
        resolve_model(missing.model)


def test_the_model_flag_names_the_whole_model(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('[model]\nname = "parabolic_polar"\n[[model.add]]\nname = "korn_wave"\n')
    assert [n for n, _ in load_case(path).model.parts] == ["parabolic_polar", "korn_wave"]
    assert [n for n, _ in load_case(path, model="parabolic_polar").model.parts] == ["parabolic_polar"]
    flagged = load_case(path, model="parabolic_polar+viscous_lift")
    assert [n for n, _ in flagged.model.parts] == ["parabolic_polar", "viscous_lift"]


def test_the_shipped_buildup_case_names_the_lattice_composite():
    from importlib import resources

    case = load_case(str(resources.files("cdadt.cases").joinpath("b738_buildup.toml")))
    assert "+".join(name for name, _ in case.model.parts) == "vortex_lattice+korn_wave+viscous_lift"


# --------------------------------------------------------------------------- cdadt check


def cdadt(*args):
    return subprocess.run(
        [sys.executable, "-m", "cdadt", *args], capture_output=True, text=True, timeout=300, check=False
    )


@pytest.mark.slow
def test_cdadt_check_checks_a_composite_in_its_worker():
    out = cdadt("check", "parabolic_polar+viscous_lift", "--json", "--strict")
    assert out.returncode == 0, out.stdout + out.stderr
    (record,) = json.loads(out.stdout)["models"]
    assert record["model"] == "parabolic_polar+viscous_lift"
    assert record["distribution"] == "cdadt-polar+cdadt-buildup"
    assert record["passed"] and len(record["checks"]) == len(check_ids())


def test_cdadt_check_names_the_missing_part_of_a_composite():
    out = cdadt("check", "parabolic_polar+nope", "--json")
    assert out.returncode == 1
    (record,) = json.loads(out.stdout)["models"]
    assert record["checks"][0]["status"] == "error"
    assert "no installed loads model is named 'nope'" in record["checks"][0]["message"]


def test_the_envelope_is_where_every_part_is_valid():
    class Narrow(KornWaveLoads):
        model_name = "narrow_korn"
        ENVELOPE = {"CL": (0.2, 2.0), "mach": (0.0, 0.9)}

    composite = compose(PolarLoads, ViscousLiftLoads, Narrow)
    assert dict(composite.ENVELOPE) == {"CL": (0.2, 1.2), "mach": (0.0, 0.9)}

    class Disjoint(KornWaveLoads):
        model_name = "disjoint_korn"
        ENVELOPE = {"CL": (1.5, 2.0)}

    with pytest.raises(LoadsError, match="no common CL range"):
        compose(PolarLoads, ViscousLiftLoads, Disjoint)
