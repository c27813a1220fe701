"""The checks of what a mission flies: each catches its deliberately broken model and passes its twin.

The flown envelope (takeoff lift), between the samples, the phases' shared workspace, the
reported lift, the working directory and a second process, a buildup's parts outside their own
envelopes, and options. The checks new in API 1.1 report a failure as a warning, which
``--strict`` fails.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np
import pytest

from cdadt.conformance import run_check, run_checks
from cdadt.conformance.coefficient_checks import check_reported_coefficients
from cdadt.conformance.composition_checks import check_composition
from cdadt.conformance.derivative_checks import check_gradient_accuracy
from cdadt.conformance.differences import domain
from cdadt.conformance.moment_checks import check_moment_gradient_accuracy
from cdadt.conformance.panel import (
    PANEL_ENVELOPE,
    checked_envelope,
    dynamic_pressure,
    envelope_wings,
    evaluable_envelope,
)
from cdadt.conformance.sandbox_checks import check_isolation
from cdadt.conformance.shared_state_checks import check_shared_state
from cdadt.conformance.suite import INTRODUCED, provisional_note
from cdadt.conformance.variant_checks import check_option_variants
from cdadt.models import AeroCoefficients, LoadsError, compose
from cdadt_buildup import KornWaveLoads, ViscousLiftLoads
from cdadt_polar import PolarLoads

# ---------------------------------------------------------------- the broken models and their twins


class SeparationDragWithoutItsDerivative(PolarLoads):
    """Separation drag past CL 1.0 whose CL derivative the author forgot."""

    model_name = "separation_without_derivative"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        separated = 0.05 * np.maximum(condition.CL - 1.0, 0.0) ** 2
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + separated)


class SeparationDragWithItsDerivative(SeparationDragWithoutItsDerivative):
    """The twin: the same drag, differentiated."""

    model_name = "separation_with_derivative"

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        gradients["CL"] = gradients["CL"] + 0.1 * np.maximum(condition.CL - 1.0, 0.0)
        return gradients


class StepBetweenTheSamples(PolarLoads):
    """A step of 5 drag counts at CL 1.234, a table's row boundary: no panel point or step sees it."""

    model_name = "step_between_the_samples"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + 5e-4 * (condition.CL > 1.234))


class RampBetweenTheSamples(PolarLoads):
    """The twin: the same 5 drag counts as a smooth ramp, differentiated."""

    model_name = "ramp_between_the_samples"

    def _ramp(self, cl):
        return 0.5 * (1.0 + np.tanh((cl - 1.234) / 0.05))

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + 5e-4 * self._ramp(condition.CL))

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        slope = 5e-4 * 0.5 / 0.05 / np.cosh((condition.CL - 1.234) / 0.05) ** 2
        gradients["CL"] = gradients["CL"] + slope
        return gradients


class KeepsTheLastZeroLiftDragInTheWorkspace(ViscousLiftLoads):
    """Builds keep their CD0 in the study's workspace; the gradients read it, whichever phase built last."""

    model_name = "keeps_the_last_cd0_in_the_workspace"

    @classmethod
    def new_workspace(cls):
        return {}

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        built = cls(zero_lift_drag)
        built._store = workspace
        if workspace is not None:
            workspace["zero_lift_drag"] = built._zero_lift_drag
        return built

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        if self._store is not None:
            cd0 = np.broadcast_to(self._store["zero_lift_drag"], condition.CL.shape)
            gradients["CL"] = 2.0 * self.options["factor"] * cd0 * condition.CL
        return gradients


class CapsTheLift(PolarLoads):
    """Reports a lift capped at a CLmax of 1.6 where the mission asks for more (rotation at 1.9)."""

    model_name = "caps_the_lift"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=np.minimum(plain.CL, 1.6), CD=plain.CD)


class NoisyMomentOnSlenderWings(PolarLoads):
    """A pitching moment with noise from a randomised solver, on wings above AR 15 only."""

    model_name = "noisy_moment_on_slender_wings"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        noise = np.random.default_rng().standard_normal(len(condition)) * 1e-9 if planform.aspect_ratio > 15 else 0.0
        return AeroCoefficients(CL=plain.CL, CD=plain.CD, Cm=-0.1 + noise)


class WritesAScratchFileHere(PolarLoads):
    """Writes its solver deck into the working directory."""

    model_name = "writes_a_scratch_file_here"

    def coefficients(self, condition, planform):
        with open("polar_deck.txt", "w") as deck:
            deck.write(repr(planform.key))
        return super().coefficients(condition, planform)


SCRATCH = os.path.join(tempfile.gettempdir(), "cdadt-test-shared-scratch.txt")


class SharesAScratchFileBetweenProcesses(PolarLoads):
    """Solves through a scratch file of a fixed name in the temporary directory: two processes clobber it."""

    model_name = "shares_a_scratch_file"

    def induced_drag_factor(self, planform):
        with open(SCRATCH, "w") as deck:
            deck.write(repr(super().induced_drag_factor(planform)))
        time.sleep(0.2)  # the solve, between writing its input and reading its output
        with open(SCRATCH) as deck:
            return float(deck.read())


class WrongBeyondItsEnvelope(ViscousLiftLoads):
    """Stated valid to CL 1.2, and its extra term beyond that is not differentiated: its own run never looks."""

    model_name = "wrong_beyond_its_envelope"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        extra = 0.02 * np.maximum(condition.CL - 1.2, 0.0) ** 2
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + extra)


class UncheckedScale(PolarLoads):
    """An option that scales CD but not its gradients, with no configuration declared to check it at."""

    model_name = "unchecked_scale"
    OPTIONS = {"scale": 1.0}

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=self.options["scale"] * plain.CD)


class CheckedScale(UncheckedScale):
    """The twin: the gradients scaled too, and a configuration declared."""

    model_name = "checked_scale"
    OPTIONS = {"scale": 1.0}
    CHECK_OPTIONS = ({"scale": 1.1},)

    def drag_gradients(self, condition, planform):
        scale = self.options["scale"]
        return {name: scale * value for name, value in super().drag_gradients(condition, planform).items()}


class MisspeltVariant(CheckedScale):
    """CHECK_OPTIONS names an option the model does not have."""

    model_name = "misspelt_variant"
    CHECK_OPTIONS = ({"scales": 1.1},)


def outcome(model):
    """Return (checks that failed or errored, checks that warned, messages) for ``model``."""
    results = run_checks(model).results
    return (
        {r.check for r in results if r.status in ("failed", "error")},
        {r.check for r in results if r.status == "warning"},
        {r.check: r.message for r in results},
    )


# ---------------------------------------------------------------- the flown envelope


def test_the_panel_spans_the_flown_envelope_and_an_envelope_narrows_it():
    assert PANEL_ENVELOPE["CL"] == (-0.3, 2.2) and PANEL_ENVELOPE["mach"] == (0.0, 0.9)
    assert PANEL_ENVELOPE["altitude"] == (0.0, 13000.0)
    for wing in envelope_wings(PolarLoads):  # dynamic pressures that belong to the Mach numbers and altitudes
        condition = wing.condition
        expected = dynamic_pressure(condition.mach, condition.altitude)
        np.testing.assert_allclose(condition.dynamic_pressure, expected, rtol=0.01, atol=10.0)
    for wing in envelope_wings(ViscousLiftLoads):
        assert np.all((wing.condition.CL >= 0.0) & (wing.condition.CL <= 1.2))


@pytest.mark.slow
def test_separation_drag_without_its_derivative_fails_at_takeoff_lift_and_its_twin_passes():
    failed, _, messages = outcome(SeparationDragWithoutItsDerivative)
    assert {"gradient_accuracy", "adapter_partials"} <= failed, messages
    assert "d CD/d CL is off" in messages["gradient_accuracy"] and "(CL 2.2," in messages["gradient_accuracy"]
    failed, warned, messages = outcome(SeparationDragWithItsDerivative)
    assert not failed and not warned, messages


def test_each_check_reports_its_evaluations_and_the_report_its_coverage():
    report = run_checks(PolarLoads)
    by_check = {result.check: result for result in report.results}
    assert by_check["gradient_accuracy"].evaluations > 0 and by_check["gradient_accuracy"].points > 0
    assert by_check["concrete_subclass"].evaluations == 0 and by_check["concrete_subclass"].coverage == {}
    coverage = report.coverage
    assert coverage["CL"][0] <= -0.3 and coverage["CL"][1] >= 2.2
    assert coverage["mach"][0] == 0.0 and 0.9 <= coverage["mach"][1] < 1.0  # the probes of bad_input left out
    assert coverage["altitude"][1] >= 13000.0
    assert report.points == sum(result.points for result in report.results)
    record = by_check["gradient_accuracy"].as_dict()
    assert {"evaluations", "points", "coverage"} <= set(record)


# ---------------------------------------------------------------- between the samples


@pytest.mark.slow
def test_a_step_between_the_samples_fails_between_samples_only_and_a_smooth_ramp_passes():
    failed, warned, messages = outcome(StepBetweenTheSamples)
    assert not failed and warned == {"between_samples"}, messages
    message = messages["between_samples"]
    assert "d CD/d CL integrated along CL 0.8 to 1.5" in message and "CD changes by" in message
    assert "a step or table in CD" in message and "new in API 1.1" in message
    failed, warned, messages = outcome(RampBetweenTheSamples)
    assert not failed and not warned, messages


# ---------------------------------------------------------------- shared state, reported coefficients


def test_a_zero_lift_drag_kept_in_the_workspace_fails_shared_state_and_the_plain_model_passes():
    failed, warned, messages = outcome(KeepsTheLastZeroLiftDragInTheWorkspace)
    assert not failed and warned == {"shared_state"}, messages
    assert "when its workspace is shared with the other phases" in messages["shared_state"]
    assert "gradient CL differs" in messages["shared_state"]
    assert run_check(ViscousLiftLoads, check_shared_state).status == "passed"


@pytest.mark.parametrize(
    ("model", "phrase"),
    [(CapsTheLift, "coefficients().CL is 1.6 where the condition asks for"), (NoisyMomentOnSlenderWings, "Cm")],
    ids=["CapsTheLift", "NoisyMomentOnSlenderWings"],
)
@pytest.mark.slow
def test_a_lift_other_than_asked_and_a_noisy_moment_fail_reported_coefficients(model, phrase):
    failed, warned, messages = outcome(model)
    assert not failed and warned == {"reported_coefficients"}, messages
    assert phrase in messages["reported_coefficients"]
    assert run_check(PolarLoads, check_reported_coefficients).status == "passed"


# ---------------------------------------------------------------- isolation


def test_a_file_written_in_the_working_directory_fails_isolation_and_is_not_left_there(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run_check(WritesAScratchFileHere, check_isolation)
    assert result.status == "warning" and "created 'polar_deck.txt' in the working directory" in result.message
    assert list(tmp_path.iterdir()) == []  # the caller's directory stays as it was
    assert run_check(PolarLoads, check_isolation).status == "passed"


@pytest.mark.slow
def test_two_processes_sharing_a_scratch_file_fail_isolation():
    result = run_check(SharesAScratchFileBetweenProcesses, check_isolation)
    assert result.status == "warning", result.message
    # Either answer of the race: the other process's number, or an empty file read half-written.
    assert "at once" in result.message and "a scratch file of a fixed name" in result.message


def test_isolation_skips_the_two_processes_for_a_class_no_process_can_import():
    class DefinedInAFunction(PolarLoads):
        model_name = "defined_in_a_function"

    result = run_check(DefinedInAFunction, check_isolation)
    assert result.status == "skipped" and "define the model class at module level" in result.message


# ---------------------------------------------------------------- composition


def test_a_part_wrong_beyond_its_own_envelope_fails_the_buildup_naming_the_part():
    assert run_check(WrongBeyondItsEnvelope, check_gradient_accuracy).status == "passed"  # its own run: CL <= 1.2
    buildup = compose(PolarLoads, WrongBeyondItsEnvelope)
    assert "CL" not in checked_envelope(buildup)  # the union: the polar is valid everywhere
    result = run_check(buildup, check_composition)
    assert result.status == "warning", result.message
    assert "part wrong_beyond_its_envelope: d CD/d CL is off" in result.message
    assert "outside its own ENVELOPE" in result.message
    assert run_check(buildup, check_gradient_accuracy).status == "failed"
    assert run_check(compose(PolarLoads, ViscousLiftLoads), check_composition).status == "passed"


class RefusesBeyondMachNine(PolarLoads):
    """A cambered polar that, like the lattice at its last Mach sample, refuses beyond Mach 0.9."""

    model_name = "refuses_beyond_mach_nine"
    OPTIONS = {"cm0": -0.04, "x_ac": 0.31}
    ENVELOPE = {"mach": (0.0, 0.9)}

    def coefficients(self, condition, planform):
        if np.any(condition.mach > 0.9):
            raise LoadsError(f"Mach {condition.mach.max()!r} is outside the solved range [0, 0.9]")
        return super().coefficients(condition, planform)


def test_a_buildups_differences_step_inward_where_a_part_would_refuse():
    buildup = compose(RefusesBeyondMachNine, KornWaveLoads)  # the wave part bounds no Mach
    assert "mach" not in checked_envelope(buildup) and evaluable_envelope(buildup)["mach"] == (0.0, 0.9)
    assert domain(buildup, "mach") == (0.0, 0.9)
    assert any(np.any(wing.condition.mach == 0.9) for wing in envelope_wings(buildup))  # a point at the edge
    result = run_check(buildup, check_moment_gradient_accuracy)
    assert result.status == "passed", result.message


# ---------------------------------------------------------------- options


def test_an_option_without_a_declared_variant_warns_and_a_declared_one_is_checked():
    result = run_check(UncheckedScale, check_option_variants)
    assert result.status == "warning" and "declares no CHECK_OPTIONS" in result.message
    # What the variant would have caught: the configured model's gradients do not scale.
    assert run_check(UncheckedScale.configured(scale=1.1), check_gradient_accuracy).status == "failed"
    assert run_check(CheckedScale, check_option_variants).status == "passed"
    assert run_check(CheckedScale.configured(scale=1.1), check_gradient_accuracy).status == "passed"
    misspelt = run_check(MisspeltVariant, check_option_variants)
    assert misspelt.status == "warning" and "names ['scales']" in misspelt.message
    assert run_check(PolarLoads, check_option_variants).status == "passed"  # no options, nothing to declare


def test_the_shipped_models_with_options_declare_variants_their_configured_accepts():
    from cdadt_buildup import KornWaveLoads
    from cdadt_openavl import OpenAVLLoads

    for model in (KornWaveLoads, ViscousLiftLoads, OpenAVLLoads):
        assert model.CHECK_OPTIONS and run_check(model, check_option_variants).status == "passed"


# ---------------------------------------------------------------- the new checks warn for one minor release


def test_every_new_check_is_listed_and_warns_until_the_next_minor_version():
    assert set(INTRODUCED) == {
        "option_variants",
        "shared_state",
        "reported_coefficients",
        "between_samples",
        "composition",
        "isolation",
        "moment_depends_on",
        "moment_gradient_keys",
        "moment_gradient_accuracy",
        "moment_sparsity",
        "moment_points_independent",
        "moment_slope_gradients",
    }
    assert "a warning until 1.2" in provisional_note("between_samples")
    assert provisional_note("gradient_accuracy") == ""
