"""Every check can fail: each deliberately broken model is caught by its check, and only by it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cdadt.conformance import run_checks
from cdadt.conformance.adapter_checks import partials_problems
from cdadt.models import AeroCoefficients, AerodynamicLoads
from cdadt_polar import PolarLoads


class WrongDerivative(PolarLoads):
    """d CD / d AR is 10 % too large."""

    model_name = "broken_wrong_derivative"

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        gradients["AR"] = 1.1 * gradients["AR"]
        return gradients


class UnderDeclared(PolarLoads):
    """The drag depends on AR, and the gradient says so, but DRAG_DEPENDS_ON leaves it out."""

    model_name = "broken_under_declared"
    DRAG_DEPENDS_ON = ("CL", "CD0", "e")


class UndeclaredMach(PolarLoads):
    """A compressibility factor on CD0 that moves the drag with Mach, without declaring ``mach``."""

    model_name = "broken_undeclared_mach"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + 0.2 * condition.mach**2 * self._cd0(condition))

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        gradients["CD0"] = 1.0 + 0.2 * condition.mach**2
        return gradients


class OverDeclared(PolarLoads):
    """Declares sweep, which the polar never reads."""

    model_name = "broken_over_declared"
    DRAG_DEPENDS_ON = (*PolarLoads.DRAG_DEPENDS_ON, "sweep")


class ReplacedWorkspace(PolarLoads):
    """Keeps ``workspace or {}``: the caller's empty store is falsy, so it is swapped for a new one."""

    model_name = "broken_replaced_workspace"

    @classmethod
    def new_workspace(cls):
        return {}

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        built = cls(span_efficiency, zero_lift_drag)
        built._workspace = workspace or {}
        return built


_ONE_STORE_FOR_EVERY_STUDY = {}  # deliberately the module-level state the house rules forbid


class SharedWorkspace(PolarLoads):
    """Hands every study the same store."""

    model_name = "broken_shared_workspace"

    @classmethod
    def new_workspace(cls):
        return _ONE_STORE_FOR_EVERY_STUDY


class LengthMismatch(PolarLoads):
    """Returns the first point only, whatever the condition's length."""

    model_name = "broken_length_mismatch"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL[:1], CD=plain.CD[:1])


class OverriddenDrag(PolarLoads):
    """drag replaced after class creation (class creation itself refuses an override)."""

    model_name = "broken_overridden_drag"


OverriddenDrag.drag = lambda self, condition, planform: AerodynamicLoads.drag(self, condition, planform)


class WrongDrag(PolarLoads):
    """drag replaced by one inconsistent with CD."""

    model_name = "broken_wrong_drag"


WrongDrag.drag = lambda self, condition, planform: 2.0 * AerodynamicLoads.drag(self, condition, planform)


class NanOnBadInput(PolarLoads):
    """No validation: e = 0 divides by zero, e = NaN gives NaN gradients."""

    model_name = "broken_nan_on_bad_input"

    def __init__(self, span_efficiency, zero_lift_drag=0.0):
        self._span_efficiency = float(span_efficiency)
        self._zero_lift_drag = np.atleast_1d(np.asarray(zero_lift_drag, dtype=float))

    def induced_drag_factor(self, planform):
        return 1.0 / (math.pi * self._span_efficiency * planform.aspect_ratio)


class NonDeterministic(PolarLoads):
    """Adds noise of 1e-14 relative to CD: invisible to every tolerance, not to a bitwise comparison."""

    model_name = "broken_non_deterministic"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        noise = np.random.default_rng().standard_normal(len(condition))
        return AeroCoefficients(CL=plain.CL, CD=plain.CD * (1.0 + 1e-14 * noise))


class ClaimsAnInstalledName(PolarLoads):
    """A different class under the name cdadt-polar already registers."""

    model_name = "parabolic_polar"


class NineGradientNames(PolarLoads):
    """Changes GRADIENT_NAMES, which the adapter relies on."""

    model_name = "broken_gradient_names"
    GRADIENT_NAMES = (*PolarLoads.GRADIENT_NAMES, "twist")


class UnknownDependence(PolarLoads):
    """Declares a name that is neither a gradient name nor Mach or altitude."""

    model_name = "broken_unknown_dependence"
    DRAG_DEPENDS_ON = (*PolarLoads.DRAG_DEPENDS_ON, "alpha")


class BuildsAnotherClass(PolarLoads):
    """build returns the parent class, losing whatever the subclass carries (its options)."""

    model_name = "broken_builds_another_class"

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        return PolarLoads(span_efficiency, zero_lift_drag)


class DependsOnPointCount(PolarLoads):
    """CD shifts with the number of points evaluated together."""

    model_name = "broken_depends_on_point_count"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD + 1e-9 * len(condition))


class MissingGradient(PolarLoads):
    """Leaves taper out of drag_gradients because it is zero anyway."""

    model_name = "broken_missing_gradient"

    def drag_gradients(self, condition, planform):
        gradients = super().drag_gradients(condition, planform)
        del gradients["taper"]
        return gradients


class Abstract(AerodynamicLoads):
    """Implements nothing."""

    model_name = "broken_abstract"


def outcome(model):
    """Return (checks that failed or errored, checks that warned) for ``model``."""
    results = run_checks(model).results
    return (
        {r.check for r in results if r.status in ("failed", "error")},
        {r.check for r in results if r.status == "warning"},
        {r.check: r.message for r in results},
    )


def test_parabolic_polar_passes_every_check_without_warning():
    results = run_checks(PolarLoads).results
    assert {r.status for r in results} == {"passed"}, [r for r in results if r.status != "passed"]


# The adapter check installs the model and runs check_partials, so a wrong model derivative is a
# wrong adapter partial too, and its integral between the samples is wrong: all three belong to
# the derivative family (between_samples, new in API 1.1, reports as a warning).
@pytest.mark.parametrize(
    ("model", "failing", "warning", "phrase"),
    [
        (WrongDerivative, {"gradient_accuracy", "adapter_partials"}, {"between_samples"}, "d CD/d AR is off by"),
        (UnderDeclared, {"sparsity"}, set(), "drag_gradients()['AR']"),
        (UndeclaredMach, {"sparsity"}, set(), "CD moves with mach"),
        (OverDeclared, set(), {"sparsity"}, "over-declared"),
        (ReplacedWorkspace, {"workspace"}, set(), "_workspace = dict"),
        (SharedWorkspace, {"workspace"}, set(), "same object twice"),
        (LengthMismatch, {"coefficients_shape"}, set(), "returned 1 points for a condition of 8"),
        (OverriddenDrag, {"drag_not_overridden"}, set(), "drag is replaced"),
        (NanOnBadInput, {"bad_input"}, set(), "ZeroDivisionError"),
        (NonDeterministic, {"determinism"}, set(), "changed the bits"),
        (ClaimsAnInstalledName, {"model_name"}, set(), "already used by cdadt_polar.polar.PolarLoads"),
        (NineGradientNames, {"gradient_names"}, set(), "GRADIENT_NAMES must be"),
        (UnknownDependence, {"drag_depends_on"}, set(), "names ['alpha']"),
        (BuildsAnotherClass, {"build"}, set(), "returned PolarLoads, not an instance of BuildsAnotherClass"),
        (DependsOnPointCount, {"points_independent"}, set(), "point 0 evaluated within the whole condition"),
        (MissingGradient, {"gradient_keys"}, set(), "drag_gradients() has no 'taper'"),
    ],
    ids=lambda value: value.__name__ if isinstance(value, type) else None,
)
@pytest.mark.slow
def test_each_broken_model_is_caught_by_its_check_only(model, failing, warning, phrase):
    failed, warned, messages = outcome(model)
    assert failed == failing, messages
    assert warned == warning, messages
    assert any(phrase in messages[check] for check in failing | warning), messages


def test_nan_gradients_on_bad_input_are_named():
    _, _, messages = outcome(NanOnBadInput)
    assert "span_efficiency=nan: drag_gradients returned a non-finite" in messages["bad_input"]


def test_a_wrong_drag_override_also_fails_the_drag_force_check():
    failed, _, messages = outcome(WrongDrag)
    assert failed == {"drag_not_overridden", "drag_force"}, messages


def test_a_length_mismatch_makes_dependent_checks_skip_not_fail():
    results = {r.check: r for r in run_checks(LengthMismatch).results}
    assert results["gradient_accuracy"].status == "skipped"
    assert "coefficients_shape" in results["gradient_accuracy"].message


class _Comparison:
    def __init__(self, declared, sparse=True, analytic=None, estimate=None):
        self.declared, self.sparse = declared, sparse
        self.analytic = None if analytic is None else np.asarray(analytic, dtype=float)
        self.finite_differences = (np.asarray(estimate if estimate is not None else [[0.0]], dtype=float),)


def test_adapter_judgement_catches_missing_extra_dense_and_wrong_partials():
    comparisons = {
        "a": _Comparison(True, analytic=[[1.0]], estimate=[[1.0]]),
        "b": _Comparison(False),
        "c": _Comparison(True, analytic=[[1.0]], estimate=[[1.0]]),
        "d": _Comparison(True, sparse=False, analytic=[[2.0]], estimate=[[1.0]]),
    }
    problems = partials_problems(comparisons, {"a", "b", "d"}, {name: 1.0 for name in "abcd"}, 1e-3)
    text = "; ".join(problems)
    assert "with respect to b, which DRAG_DEPENDS_ON implies" in text
    assert "with respect to c is declared, but DRAG_DEPENDS_ON does not imply it" in text
    assert "respect to d is declared dense" in text
    assert "d drag/d d is off by" in text
    assert "d drag/d a" not in text


def test_an_abstract_class_fails_the_concrete_subclass_check():
    failed, _, messages = outcome(Abstract)
    assert "concrete_subclass" in failed
    assert "does not implement build, coefficients, drag_gradients" in messages["concrete_subclass"]
