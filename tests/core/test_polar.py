"""cdadt-polar's PolarLoads: the equation, its derivatives and its refusals."""

import math

import numpy as np
import pytest

from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt_polar import PolarLoads

WING = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
CONDITION = FlightCondition(CL=np.linspace(-0.2, 1.2, 8), mach=0.5, dynamic_pressure=1.2e4)


def test_drag_coefficient_is_the_parabolic_polar():
    model = PolarLoads.build(planform=WING, span_efficiency=0.801, zero_lift_drag=0.018)
    expected = 0.018 + CONDITION.CL**2 / (math.pi * 0.801 * 9.45)
    np.testing.assert_allclose(model.coefficients(CONDITION, WING).CD, expected, rtol=1e-15)
    assert model.induced_drag_factor(WING) == pytest.approx(1 / (math.pi * 0.801 * 9.45), rel=1e-15)
    assert not model.coefficients(CONDITION, WING).lateral_directional


def test_gradients_match_central_differences():
    cd0 = np.linspace(0.015, 0.03, len(CONDITION))
    base = dict(span_efficiency=0.801, zero_lift_drag=cd0)
    gradients = PolarLoads.build(planform=WING, **base).drag_gradients(CONDITION, WING)
    assert set(gradients) == set(PolarLoads.GRADIENT_NAMES)

    def cd(e=0.801, zero_lift_drag=cd0, aspect_ratio=9.45, cl=CONDITION.CL):
        wing = TrapezoidalPlanform(124.6, aspect_ratio, 25.0, 0.159)
        model = PolarLoads.build(planform=wing, span_efficiency=e, zero_lift_drag=zero_lift_drag)
        return model.coefficients(FlightCondition(CL=cl, mach=0.5), wing).CD

    h = 1e-6
    fd = {
        "CL": (cd(cl=CONDITION.CL + h) - cd(cl=CONDITION.CL - h)) / (2 * h),
        "CD0": (cd(zero_lift_drag=cd0 + h) - cd(zero_lift_drag=cd0 - h)) / (2 * h),
        "e": (cd(e=0.801 + h) - cd(e=0.801 - h)) / (2 * h),
        "AR": (cd(aspect_ratio=9.45 + h) - cd(aspect_ratio=9.45 - h)) / (2 * h),
    }
    for name, value in fd.items():
        np.testing.assert_allclose(gradients[name], value, rtol=1e-7, atol=1e-12, err_msg=name)
    for name in ("area", "sweep", "taper"):
        assert np.all(gradients[name] == 0.0) and gradients[name].shape == CONDITION.CL.shape


def test_vector_zero_lift_drag_must_match_the_condition():
    model = PolarLoads(span_efficiency=0.8, zero_lift_drag=[0.02, 0.02, 0.02])
    with pytest.raises(LoadsError, match="zero_lift_drag has 3 values for a condition of 8 points"):
        model.coefficients(CONDITION, WING)


@pytest.mark.parametrize("bad", [0.0, -0.5, math.nan, math.inf])
def test_non_positive_span_efficiency_is_a_loads_error(bad):
    with pytest.raises(LoadsError, match="span_efficiency must be"):
        PolarLoads.build(planform=WING, span_efficiency=bad, zero_lift_drag=0.02)


def test_non_finite_zero_lift_drag_is_a_loads_error():
    with pytest.raises(LoadsError, match="zero_lift_drag must be finite"):
        PolarLoads(span_efficiency=0.8, zero_lift_drag=[0.02, math.nan])


def test_workspace_is_ignored_and_none():
    assert PolarLoads.new_workspace() is None
    sentinel = object()
    model = PolarLoads.build(planform=WING, span_efficiency=0.8, zero_lift_drag=0.02, workspace=sentinel)
    assert model.span_efficiency == 0.8 and model.zero_lift_drag.tolist() == [0.02]
