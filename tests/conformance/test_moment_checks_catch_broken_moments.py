"""Every moment check can fail: each broken moment is caught by its check alone, and its corrected twin passes."""

from __future__ import annotations

import numpy as np
import pytest

from cdadt.conformance import run_checks
from cdadt.conformance.coefficient_checks import check_reported_coefficients
from cdadt.conformance.derivative_checks import check_gradient_accuracy, check_sparsity
from cdadt.conformance.moment_checks import (
    check_moment_depends_on,
    check_moment_gradient_accuracy,
    check_moment_gradient_keys,
    check_moment_points_independent,
    check_moment_slope_gradients,
    check_moment_sparsity,
)
from cdadt.models import AeroCoefficients, AerodynamicLoads, contract
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt_polar import PolarLoads

MOMENT_CHECKS = (
    check_moment_depends_on,
    check_moment_gradient_keys,
    check_moment_gradient_accuracy,
    check_moment_sparsity,
    check_moment_points_independent,
    check_moment_slope_gradients,
)
MOMENT_IDS = {"moment_depends_on", "moment_gradient_keys", "moment_gradient_accuracy", "moment_sparsity"} | {
    "moment_points_independent",
    "moment_slope_gradients",
}

# A moment polar with a slope, so that a wrong slope is visible.
Sloped = PolarLoads.configured(cm0=-0.04, x_ac=0.31)


class UnknownMomentName(Sloped):
    """Declares the angle of attack, which is not a name of the vocabulary."""

    model_name = "broken_unknown_moment_name"
    MOMENT_DEPENDS_ON = ("CL", "alpha")


class KnownMomentName(Sloped):
    model_name = "twin_known_moment_name"
    MOMENT_DEPENDS_ON = ("CL",)


class MissingMomentKey(Sloped):
    """Declares CL and returns no gradient for it."""

    model_name = "broken_missing_moment_key"

    def moment_gradients(self, condition, planform):
        return {}


class AllMomentKeys(Sloped):
    model_name = "twin_all_moment_keys"

    def moment_gradients(self, condition, planform):
        return {"CL": super().moment_gradients(condition, planform)["CL"]}


class WrongMomentSlope(Sloped):
    """dCm/dCL 10 % too steep."""

    model_name = "broken_wrong_moment_slope"

    def moment_gradients(self, condition, planform):
        return {"CL": 1.1 * super().moment_gradients(condition, planform)["CL"]}


class RightMomentSlope(Sloped):
    model_name = "twin_right_moment_slope"

    def moment_gradients(self, condition, planform):
        return {"CL": 1.0 * super().moment_gradients(condition, planform)["CL"]}


class _CamberedPolar(Sloped):
    """The polar's moment plus a section moment carried to the wing (depends on AR and sweep)."""

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        cm0, _, _ = wing_zero_lift_moment(-0.05, planform.aspect_ratio, planform.sweep)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD, Cm=plain.Cm + cm0)

    def moment_slope_gradients(self, condition, planform):
        # the camber's moment does not change with lift: the slope moves with nothing
        return {name: np.zeros_like(condition.CL) for name in self.MOMENT_DEPENDS_ON}


class UndeclaredMomentSweep(_CamberedPolar):
    """Cm moves with AR and sweep; only AR is declared."""

    model_name = "broken_undeclared_moment_sweep"
    MOMENT_DEPENDS_ON = ("CL", "AR")

    def moment_gradients(self, condition, planform):
        _, per_ar, _ = wing_zero_lift_moment(-0.05, planform.aspect_ratio, planform.sweep)
        return {**super().moment_gradients(condition, planform), "AR": np.full_like(condition.CL, per_ar)}


class DeclaredMomentSweep(_CamberedPolar):
    model_name = "twin_declared_moment_sweep"
    MOMENT_DEPENDS_ON = ("CL", "AR", "sweep")

    def moment_gradients(self, condition, planform):
        _, per_ar, per_degree = wing_zero_lift_moment(-0.05, planform.aspect_ratio, planform.sweep)
        return {
            "CL": super().moment_gradients(condition, planform)["CL"],
            "AR": np.full_like(condition.CL, per_ar),
            "sweep": np.full_like(condition.CL, per_degree),
        }


class MomentDependsOnPointCount(Sloped):
    """Cm shifts with the number of points evaluated together."""

    model_name = "broken_moment_depends_on_point_count"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD, Cm=plain.Cm + 1e-9 * len(condition))


class MomentIndependentOfPointCount(Sloped):
    model_name = "twin_moment_independent_of_point_count"

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD, Cm=plain.Cm + 1e-9)


class _CurvedMoment(Sloped):
    """A moment polar that bends: Cm gains 0.03 CL², so the aerodynamic centre moves with lift."""

    def coefficients(self, condition, planform):
        plain = super().coefficients(condition, planform)
        return AeroCoefficients(CL=plain.CL, CD=plain.CD, Cm=plain.Cm + 0.03 * condition.CL**2)

    def moment_gradients(self, condition, planform):
        return {"CL": super().moment_gradients(condition, planform)["CL"] + 0.06 * condition.CL}


class StraightMomentSlope(_CurvedMoment):
    """Says the slope does not change with lift (the straight polar's zero), where it does."""

    model_name = "broken_straight_moment_slope"


class BentMomentSlope(_CurvedMoment):
    model_name = "twin_bent_moment_slope"

    def moment_slope_gradients(self, condition, planform):
        return {"CL": np.full_like(condition.CL, 0.06)}


class NoMoments(PolarLoads):
    """A model that offers no moment gradients: valid, and every moment check but one skips it."""

    model_name = "without_moment_gradients"
    MOMENT_DEPENDS_ON = ()


# The drag's checks first, in one run, as cdadt check runs them: the moment checks then read the
# evaluations the run shares (each wing's, each perturbed wing's), and must still catch every mistake.
SHARING_RUN = (check_reported_coefficients, check_gradient_accuracy, check_sparsity, *MOMENT_CHECKS)


def _statuses(model, checks=MOMENT_CHECKS):
    return {result.check: result for result in run_checks(model, checks).results}


@pytest.mark.parametrize(
    ("broken", "twin", "failing", "phrase"),
    [
        (UnknownMomentName, KnownMomentName, "moment_depends_on", "names ['alpha']"),
        (MissingMomentKey, AllMomentKeys, "moment_gradient_keys", "moment_gradients() has no 'CL'"),
        (WrongMomentSlope, RightMomentSlope, "moment_gradient_accuracy", "d Cm/d CL is off by"),
        (UndeclaredMomentSweep, DeclaredMomentSweep, "moment_sparsity", "Cm moves with sweep"),
        (MomentDependsOnPointCount, MomentIndependentOfPointCount, "moment_points_independent", "evaluated alone"),
        (StraightMomentSlope, BentMomentSlope, "moment_slope_gradients", "d(dCm/dCL)/d CL is off by"),
    ],
    ids=lambda value: value.__name__ if isinstance(value, type) else None,
)
@pytest.mark.parametrize("checks", [MOMENT_CHECKS, SHARING_RUN], ids=["moment checks", "after the drag's"])
def test_each_broken_moment_is_caught_by_its_check_only_and_its_twin_passes(broken, twin, failing, phrase, checks):
    found = _statuses(broken, checks)
    failed = {check for check, result in found.items() if result.status in ("failed", "error", "warning")}
    assert failed == {failing}, found
    assert phrase in found[failing].message, found[failing].message
    assert {result.status for result in _statuses(twin, checks).values()} == {"passed"}, _statuses(twin, checks)


def test_the_moment_differences_reuse_the_drag_differences_of_the_same_run():
    # Same wings, same steps: the moment's differences read the coefficients the drag's evaluated.
    alone = _statuses(Sloped, (check_moment_gradient_accuracy,))["moment_gradient_accuracy"]
    shared = _statuses(Sloped, (check_gradient_accuracy, check_moment_gradient_accuracy))["moment_gradient_accuracy"]
    assert alone.status == shared.status == "passed"
    assert alone.evaluations > 0 and shared.evaluations == 0
    assert shared.worst_error == alone.worst_error


def test_a_model_without_moment_gradients_is_valid_and_skipped_with_the_reason():
    assert contract.contract_problems(NoMoments) == []
    found = _statuses(NoMoments)
    assert found["moment_depends_on"].status == "passed"
    for check in MOMENT_IDS - {"moment_depends_on"}:
        assert found[check].status == "skipped", found[check]
        assert "offers no pitching-moment gradients" in found[check].message
    assert "offers no pitching-moment gradients" in contract.moment_support_problem(NoMoments)
    assert "without_moment_gradients" in contract.moment_support_problem(NoMoments)


def test_a_model_without_moment_slope_gradients_is_skipped_by_the_slope_check_with_the_reason():
    class SlopeOnly(Sloped):
        model_name = "without_moment_slope_gradients"
        moment_slope_gradients = AerodynamicLoads.moment_slope_gradients

    found = _statuses(SlopeOnly)
    assert found["moment_slope_gradients"].status == "skipped"
    assert "offers no derivatives of its moment slope" in found["moment_slope_gradients"].message
    assert {result.status for check, result in found.items() if check != "moment_slope_gradients"} == {"passed"}


def test_declaring_moments_without_the_method_is_a_contract_problem():
    class DeclaresOnly(AerodynamicLoads):
        model_name = "declares_only"
        MOMENT_DEPENDS_ON = ("CL",)

        @classmethod
        def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
            return cls()

        def coefficients(self, condition, planform):
            return AeroCoefficients(CL=condition.CL, CD=0.02 + 0 * condition.CL)

        def drag_gradients(self, condition, planform):
            return {name: 0 * condition.CL for name in self.GRADIENT_NAMES}

    (problem,) = contract.contract_problems(DeclaresOnly)
    assert "does not implement moment_gradients" in problem
    assert contract.moment_support_problem(DeclaresOnly) == problem


def test_the_default_moment_gradients_refuse_by_name():
    from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform

    wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45)
    built = NoMoments.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02)
    with pytest.raises(LoadsError, match="without_moment_gradients offers no pitching-moment gradients"):
        AerodynamicLoads.moment_gradients(built, FlightCondition(CL=0.5, mach=0.5), wing)
