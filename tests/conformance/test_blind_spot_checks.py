"""The checks that close the blind spots: mutation, coverage, identity, one report per mistake, physics.

OpenMDAO and the adapter are imported in the tests that use them: the isolation check imports
this module in two processes of its own for every broken model it is run on.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
import pytest

from cdadt.cases import load_case
from cdadt.conformance import run_checks
from cdadt.conformance.adapter_checks import ADAPTER_RTOL, partial_errors
from cdadt.conformance.derivative_checks import unit_hint
from cdadt.conformance.panel import (
    PANEL_RANGES,
    PANEL_SPAN_EFFICIENCY,
    PANEL_ZERO_LIFT_DRAG,
    envelope_wings,
    panel_condition,
    panel_wings,
    random_wings,
)
from cdadt.models import AeroCoefficients, FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt.models.validation import finite_vector
from cdadt_polar import PolarLoads

# ---------------------------------------------------------------- the broken models


class MutatesZeroLiftDrag(PolarLoads):
    """Adds a wave-drag increment into the CD0 array it was handed (``+=``): the caller's own."""

    model_name = "broken_mutates_zero_lift_drag"

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        if isinstance(zero_lift_drag, np.ndarray):
            zero_lift_drag += 0.0005  # the caller's array, in place
        return cls(span_efficiency, zero_lift_drag)


class ClipsLiftInPlace(PolarLoads):
    """Clips the condition's CL in place, which is read-only: it tries to mutate an input."""

    model_name = "broken_clips_lift_in_place"

    def coefficients(self, condition, planform):
        np.clip(condition.CL, 0.0, None, out=condition.CL)
        return super().coefficients(condition, planform)


class ChangesThePlanform(PolarLoads):
    """Rounds the wing's aspect ratio on the object it was handed, around the immutability."""

    model_name = "broken_changes_the_planform"

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        object.__setattr__(planform, "_aspect_ratio", planform.aspect_ratio)  # same value: no visible effect
        object.__setattr__(planform, "_taper", round(planform.taper, 1))
        return cls(span_efficiency, zero_lift_drag)


class IdentityKeyedStore(PolarLoads):
    """Caches the induced-drag factor under ``id(planform)``: another wing can reuse the address."""

    model_name = "broken_identity_keyed_store"

    def __init__(self, span_efficiency, zero_lift_drag=0.0, workspace=None):
        super().__init__(span_efficiency, zero_lift_drag)
        self._workspace = workspace

    @classmethod
    def new_workspace(cls):
        return {}

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        return cls(span_efficiency, zero_lift_drag, workspace)

    def induced_drag_factor(self, planform):
        if self._workspace is None:
            return super().induced_drag_factor(planform)
        key = (id(planform), self._span_efficiency)
        if key not in self._workspace:
            self._workspace[key] = super().induced_drag_factor(planform)
        return self._workspace[key]


class TinyNoise(PolarLoads):
    """Relative noise of 1e-9 on CD: below the eye, above every fine comparison."""

    model_name = "broken_tiny_noise"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        noise = np.random.default_rng().standard_normal(len(condition))
        return AeroCoefficients(CL=plain.CL, CD=plain.CD * (1.0 + 1e-9 * noise))


class SinglePrecision(PolarLoads):
    """Computes the induced drag and its gradients in float32."""

    model_name = "broken_single_precision"

    def coefficients(self, condition, planform):
        k = np.float32(self.induced_drag_factor(planform))
        cd = self._cd0(condition).astype(np.float32) + k * condition.CL.astype(np.float32) ** 2
        return AeroCoefficients(CL=condition.CL, CD=cd)

    def drag_gradients(self, condition, planform):
        return {name: value.astype(np.float32) for name, value in super().drag_gradients(condition, planform).items()}


class Float32Drag(PolarLoads):
    """Gradients in float64, but the drag itself rounded through float32."""

    model_name = "broken_float32_drag"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD.astype(np.float32))


class SweepPerRadian(PolarLoads):
    """A sweep term whose derivative is per radian, though the API's sweep is in degrees."""

    model_name = "broken_sweep_per_radian"
    DRAG_DEPENDS_ON = (*PolarLoads.DRAG_DEPENDS_ON, "sweep")

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + 0.002 * np.sin(np.radians(planform.sweep)))

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        gradients["sweep"] = np.full_like(condition.CL, 0.002 * np.cos(np.radians(planform.sweep)))
        return gradients


class RoundedDrag(PolarLoads):
    """Correct, but its CD is rounded to 11 significant digits (as a table or a text file would)."""

    model_name = "rounded_drag"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        rounded = np.array([float(f"{value:.10e}") for value in plain.CD])
        return AeroCoefficients(CL=plain.CL, CD=rounded)


class BroadcastsCD0(PolarLoads):
    """Never checks the length of CD0: a wrong length is refused only by numpy's broadcasting error."""

    model_name = "broken_broadcasts_cd0"

    def _cd0(self, condition):
        return self._zero_lift_drag


class TaperBump(PolarLoads):
    """A drag term near taper 1 whose derivative is left out: wrong only around a rectangular wing."""

    model_name = "broken_taper_bump"
    DRAG_DEPENDS_ON = (*PolarLoads.DRAG_DEPENDS_ON, "taper")

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        bump = 0.002 * math.exp(-(((planform.taper - 1.02) / 0.05) ** 2))
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + bump)


class UnguardedCorrelation(PolarLoads):
    """Raymer's straight-wing Oswald estimate with no range: e < 0 beyond AR of about 45."""

    model_name = "broken_unguarded_correlation"
    DRAG_DEPENDS_ON = ("CL", "CD0", "AR")

    @staticmethod
    def oswald(aspect_ratio):
        e = 1.78 * (1.0 - 0.045 * aspect_ratio**0.68) - 0.64
        return e, -1.78 * 0.045 * 0.68 * aspect_ratio ** (0.68 - 1.0)

    def induced_drag_factor(self, planform):
        return 1.0 / (np.pi * self.oswald(planform.aspect_ratio)[0] * planform.aspect_ratio)

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        aspect_ratio = planform.aspect_ratio
        e, de_dar = self.oswald(aspect_ratio)
        induced = self.induced_drag_factor(planform) * condition.CL**2
        gradients["e"] = np.zeros_like(condition.CL)
        gradients["AR"] = -induced * (1.0 / aspect_ratio + de_dar / e)
        return gradients


class EnvelopedCorrelation(UnguardedCorrelation):
    """The same correlation, stating the range it is valid in."""

    model_name = "enveloped_correlation"
    ENVELOPE = MappingProxyType({"AR": (2.0, 40.0)})


class RefusesHighAspectRatio(PolarLoads):
    """Refuses AR above 12, as a fitted correlation should; states no envelope."""

    model_name = "refuses_high_aspect_ratio"

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        if planform.aspect_ratio > 12.0:
            raise LoadsError(f"aspect ratio {planform.aspect_ratio!r} is outside the fitted range 2 to 12")
        return cls(span_efficiency, zero_lift_drag)


class RefusesHighAspectRatioWithEnvelope(RefusesHighAspectRatio):
    """The same refusal, with the range stated as the envelope."""

    model_name = "refuses_high_aspect_ratio_enveloped"
    ENVELOPE = MappingProxyType({"AR": (2.0, 12.0)})


class BadEnvelope(PolarLoads):
    """An envelope with its bounds the wrong way round and an unknown name."""

    model_name = "broken_envelope"
    ENVELOPE = MappingProxyType({"AR": (12.0, 2.0)})


# ---------------------------------------------------------------- the tests


def outcome(model):
    results = run_checks(model).results
    return (
        {r.check for r in results if r.status in ("failed", "error")},
        {r.check for r in results if r.status == "warning"},
        {r.check: r for r in results},
    )


@pytest.mark.parametrize(
    ("model", "failing", "warning", "phrase"),
    [
        (MutatesZeroLiftDrag, {"input_mutation"}, set(), "build changed zero_lift_drag"),
        (ClipsLiftInPlace, {"input_mutation"}, set(), "coefficients tried to write into an input"),
        (ChangesThePlanform, {"input_mutation"}, set(), "build changed the planform"),
        (IdentityKeyedStore, {"workspace"}, set(), "the model keys entries by object identity: a key of workspace"),
        (TinyNoise, {"determinism"}, set(), "changed the bits"),
        (SinglePrecision, {"double_precision"}, set(), "float32"),
        (Float32Drag, {"double_precision"}, set(), "is a float32 number: CD is computed in float32"),
        (
            SweepPerRadian,
            {"gradient_accuracy", "adapter_partials"},
            {"between_samples"},
            "per radian instead of per degree?",
        ),
        (BroadcastsCD0, {"bad_input"}, set(), "numpy's own ValueError"),
        (TaperBump, {"gradient_accuracy"}, set(), "d CD/d taper is off by"),
        (UnguardedCorrelation, set(), {"physical_drag"}, "below CD0 on wing aspect_ratio=200"),
        (BadEnvelope, {"envelope"}, set(), "lowest <= highest"),
    ],
    ids=lambda value: value.__name__ if isinstance(value, type) else None,
)
@pytest.mark.slow
def test_each_new_defect_is_caught_by_its_check_only(model, failing, warning, phrase):
    failed, warned, results = outcome(model)
    messages = {name: result.message for name, result in results.items()}
    assert failed == failing, messages
    assert warned == warning, messages
    assert all(phrase in messages[check] for check in failing | warning), messages


@pytest.mark.slow
def test_a_noisy_model_is_one_report_and_the_others_name_determinism():
    _, _, results = outcome(TinyNoise)
    dependent = [r for r in results.values() if r.status == "skipped"]
    assert dependent, "the noise no longer reaches any fine comparison: the test lost its point"
    for result in dependent:
        assert "check determinism" in result.message, result
        assert "store" not in result.message.split("would have said")[0], result
    assert list(results).index("determinism") < list(results).index("workspace")


def test_a_write_attempt_is_reported_once():
    _, _, results = outcome(ClipsLiftInPlace)
    skipped = [r for r in results.values() if r.status == "skipped"]
    assert skipped and all("check input_mutation" in r.message for r in skipped)


def test_the_adapter_hands_the_model_a_read_only_copy_of_cd0():
    import openmdao.api as om

    from cdadt.adapter import AerodynamicLoadsComp

    seen = []

    class Spy(PolarLoads):
        model_name = "spy"

        @classmethod
        def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
            seen.append(zero_lift_drag)
            return super().build(
                planform=planform, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace
            )

    problem = om.Problem(reports=False)
    problem.model.add_subsystem("loads", AerodynamicLoadsComp(num_nodes=3, model=Spy), promotes=["*"])
    problem.setup(check=False)
    problem.set_val("CD0", [0.02, 0.021, 0.022])
    problem.run_model()
    (given,) = seen
    assert not given.flags.writeable
    assert not np.shares_memory(given, problem.model.loads._inputs["CD0"])


def test_a_mutating_model_cannot_change_the_mission_input():
    import openmdao.api as om

    from cdadt.adapter import AerodynamicLoadsComp

    problem = om.Problem(reports=False)
    component = AerodynamicLoadsComp(num_nodes=2, model=MutatesZeroLiftDrag)
    problem.model.add_subsystem("loads", component, promotes=["*"])
    problem.setup(check=False)
    problem.set_val("CD0", [0.02, 0.02])
    with pytest.raises(ValueError, match="read-only"):
        problem.run_model()
    np.testing.assert_array_equal(problem.get_val("CD0"), [0.02, 0.02])


def test_validation_helpers_and_value_classes_hand_out_frozen_copies():
    given = np.array([0.02, 0.03])
    vector = finite_vector("zero_lift_drag", given)
    assert not np.shares_memory(vector, given) and not vector.flags.writeable
    condition = FlightCondition(CL=[0.1, 0.2], mach=0.5)
    with pytest.raises(AttributeError, match="immutable"):
        condition._values = {}
    with pytest.raises(TypeError):
        condition._values["CL"] = np.zeros(2)
    wing = TrapezoidalPlanform(area=30.0, aspect_ratio=8.0)
    with pytest.raises(AttributeError, match="immutable"):
        wing._taper = 0.5


def test_the_panel_covers_taper_one_the_b738_wing_and_random_wings_in_range():
    wings = {wing.label: wing.planform for wing in panel_wings()}
    assert wings["rectangular"].taper == 1.0
    aircraft = load_case().aircraft_inputs()
    b738 = tuple(aircraft[f"ac|geom|wing|{name}"].value for name in ("S_ref", "AR", "c4sweep", "taper"))
    assert wings["B738"].key == b738
    drawn = list(random_wings())
    assert len(drawn) >= 4 and [w.label for w in drawn] == [w.label for w in random_wings()]  # seeded
    for wing in drawn:
        numbers = dict(zip(("area", "AR", "sweep", "taper"), wing.planform.key, strict=True))
        for name, value in numbers.items():
            low, high = PANEL_RANGES[name]
            assert low <= value <= high, (name, value)
        low, high = PANEL_RANGES["mach"]
        assert np.all((wing.condition.mach >= low) & (wing.condition.mach <= high))
        assert not np.array_equal(wing.condition.mach, panel_condition().mach)
    tapers = sorted(w.planform.taper for w in envelope_wings())
    assert any(0.5 < taper < 0.95 for taper in tapers), tapers  # the gap the fixed wings left


def test_the_panel_respects_a_stated_envelope():
    enveloped = RefusesHighAspectRatioWithEnvelope
    assert all(wing.planform.aspect_ratio <= 12.0 for wing in envelope_wings(enveloped))
    assert "high_AR" not in {wing.label for wing in panel_wings(enveloped)}

    class SlowOnly(PolarLoads):
        model_name = "slow_only"
        ENVELOPE = {"mach": (0.0, 0.5), "CL": (0.1, 1.0)}

    for wing in envelope_wings(SlowOnly):
        assert np.all(wing.condition.mach <= 0.5) and np.all(wing.condition.CL >= 0.1)


@pytest.mark.slow
def test_a_model_refusing_outside_its_stated_envelope_passes():
    failed, _, results = outcome(RefusesHighAspectRatio)
    assert failed, "without an envelope the refusal on the AR 18 wing is an error"
    failed, warned, results = outcome(RefusesHighAspectRatioWithEnvelope)
    assert not failed and not warned, {name: r.message for name, r in results.items() if r.status != "passed"}


@pytest.mark.slow
def test_a_stated_envelope_keeps_the_physics_check_inside_it():
    failed, warned, results = outcome(EnvelopedCorrelation)
    assert not failed and not warned, {name: r.message for name, r in results.items() if r.status != "passed"}


def test_unit_hint_names_both_directions_and_nothing_else():
    assert "per radian instead of per degree?" in unit_hint(57.3, 1.0)
    assert "1/57.3" in unit_hint(1.0, 57.3)
    assert "per radian" in unit_hint(-0.0174533, 1.0)
    assert unit_hint(1.1, 1.0) == "" and unit_hint(0.0, 1.0) == ""


@pytest.mark.slow
def test_the_adapter_step_study_passes_a_rounded_drag_that_one_step_fails():
    from cdadt.adapter.conformance_partials import compare_drag_partials

    wing = next(panel_wings()).planform
    condition = panel_condition()[1:4]
    references = {"ac|aero|polar|e": 0.8, "CD0": 0.02, "fltcond|CL": 0.8, "ac|geom|wing|AR": 9.45}
    floor = 1e-4 * 10400.0 * wing.area

    def worst(steps):
        comparisons = compare_drag_partials(
            RoundedDrag,
            wing,
            condition,
            span_efficiency=PANEL_SPAN_EFFICIENCY,
            zero_lift_drag=PANEL_ZERO_LIFT_DRAG,
            relative_steps=steps,
        )
        return max(error for error, _, _ in partial_errors(comparisons, set(references), references, floor).values())

    assert worst((1e-6,)) > ADAPTER_RTOL  # what the single step of before reported
    failed, warned, results = outcome(RoundedDrag)
    assert not failed and not warned, {name: r.message for name, r in results.items() if r.status != "passed"}


def test_a_passing_derivative_check_reports_its_worst_error():
    results = {r.check: r for r in run_checks(PolarLoads).results}
    for name in ("gradient_accuracy", "adapter_partials"):
        result = results[name]
        assert result.status == "passed"
        assert result.tolerance == 1e-5 and 0.0 <= result.worst_error < result.tolerance
        assert result.message.startswith("worst error ") and "tolerance 1e-05" in result.message
    assert results["sparsity"].worst_error is None and results["sparsity"].message == ""


def test_a_mission_reports_where_it_leaves_the_envelope():
    from cdadt.adapter.solve.study import Study, envelope_warnings

    study = Study(load_case(settings=["mission.num_nodes=3"]))  # set up, never flown: any size will do
    problem = study.setup()
    problem.final_setup()

    class NarrowPolar(PolarLoads):
        model_name = "narrow_polar"
        ENVELOPE = {"AR": (2.0, 9.0), "mach": (0.0, 0.7), "taper": (0.1, 1.0)}

    problem.set_val("mission.cruise.fltcond|M", 0.78)  # not flown: the set-up values are read as they stand
    left = envelope_warnings(NarrowPolar, problem)
    assert len(left) == 2, left  # the wing's AR 9.45 and the Mach numbers; the taper is inside
    assert left[0].startswith("AR up to 9.45 (valid 2 to 9, at 1 point(s))")
    assert left[1].startswith("mach up to ") and "(valid 0 to 0.7," in left[1]
    assert envelope_warnings(PolarLoads, problem) == []


class MutatesLater(PolarLoads):
    """Keeps the CD0 array of one build and adds to it in the next: no call changes its own input."""

    model_name = "broken_mutates_later"

    @classmethod
    def new_workspace(cls):
        return {}

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        if workspace is not None:
            kept = workspace.get("kept")
            if isinstance(kept, np.ndarray) and kept.flags.writeable:
                kept += 0.0005
            workspace["kept"] = zero_lift_drag
        return cls(span_efficiency, zero_lift_drag)


class TextKeyedStore(IdentityKeyedStore):
    """The identity store again, its key spelt as text."""

    model_name = "broken_text_keyed_store"

    def induced_drag_factor(self, planform):
        if self._workspace is None:
            return PolarLoads.induced_drag_factor(self, planform)
        return self._workspace.setdefault(f"wing-{id(planform)}", PolarLoads.induced_drag_factor(self, planform))


class ClassLevelIdentityCache(PolarLoads):
    """No workspace: a class-level dict keyed by id(planform), the module-level state the rules forbid."""

    model_name = "broken_class_level_identity_cache"
    _CACHE: dict = {}  # the defect under test

    def induced_drag_factor(self, planform):
        return self._CACHE.setdefault((id(planform), self._span_efficiency), super().induced_drag_factor(planform))


@pytest.mark.parametrize(
    ("model", "check", "phrase"),
    [
        (MutatesLater, "input_mutation", "handed to an earlier build"),
        (TextKeyedStore, "workspace", "spells id(a planform)"),
        (ClassLevelIdentityCache, "workspace", "ClassLevelIdentityCache._CACHE"),
    ],
    ids=["MutatesLater", "TextKeyedStore", "ClassLevelIdentityCache"],
)
@pytest.mark.slow
def test_later_mutation_and_an_identity_spelt_as_text_are_caught(model, check, phrase):
    failed, warned, results = outcome(model)
    assert failed == {check} and not warned, {name: r.message for name, r in results.items() if r.status != "passed"}
    assert phrase in results[check].message


@pytest.mark.slow
def test_a_flown_mission_outside_the_envelope_says_so():
    from cdadt.adapter.solve.study import Study

    class NarrowPolar(PolarLoads):
        model_name = "narrow_polar"
        ENVELOPE = {"mach": (0.0, 0.7)}

    lines = []
    # The class a case would name, without installing it; 3 nodes: the cruise at Mach 0.78 all the same.
    result = Study(load_case(settings=["mission.num_nodes=3"]), model=NarrowPolar, progress=lines.append).run()
    assert result.converged
    (left,) = result.envelope_warnings
    assert left.startswith("mach up to 0.78") and "(valid 0 to 0.7," in left
    assert f"warning: outside narrow_polar's envelope: {left}" in lines
