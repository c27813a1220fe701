# SPDX-License-Identifier: GPL-3.0-or-later
"""vortex_lattice's pitching moment: exact near-field polar, AVL's own neutral point, camber, derivatives."""

import numpy as np
import pytest

from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt_openavl import OpenAVLLoads
from cdadt_openavl.lattice import HalfWing, neutral_points
from cdadt_openavl.lattice.moment import SINE_EDGE, moment_at_lift
from cdadt_openavl.workspace import lattice_inputs

B738 = (124.6, 9.45, 25.0, 0.159)
WINGS = [B738, (20.0, 6.0, 5.0, 1.4), (50.0, 3.0, 35.0, 0.25), (60.0, 18.0, -8.0, 0.4)]


@pytest.fixture(scope="module")
def workspace():
    store = OpenAVLLoads.new_workspace()
    yield store
    store.close()


def _built(model, workspace, wing):
    return model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)


@pytest.mark.parametrize("numbers", WINGS, ids=["b738", "inverse-taper", "low-AR", "high-AR-forward"])
@pytest.mark.parametrize("mach", [0.0, 0.78])
def test_the_near_field_moment_polar_is_exact_at_other_angles(engine, numbers, mach):
    wing = HalfWing(**lattice_inputs(*numbers))
    polar = engine.solve(wing, mach)
    assert abs(polar.moment_square) < 1e-13  # the reference point lies in the wing's plane
    for alpha in (-4.0, 1.5, 4.5, 9.0, 14.0):
        raw = engine.evaluate(wing, mach, alpha)
        cm, _ = polar.near_field_moment(raw["CL"])
        assert abs(cm[0] - raw["Cm"]) < 1e-14, alpha
        assert abs(polar.lift_slope * np.sin(np.radians(alpha)) - raw["CLff"]) < 1e-13


def _avl_neutral_points(numbers, mach, lifts):
    """AVL's own neutral point of the wing alone (optvl's stability derivatives), trimmed to each CL."""
    return neutral_points(HalfWing(**lattice_inputs(*numbers)), mach, lifts, 6, 20)


@pytest.mark.parametrize("mach", [0.0, 0.78])
def test_the_aerodynamic_centre_is_avls_neutral_point_of_the_wing(workspace, mach):
    lifts = np.array([0.3, 0.5, 0.7])
    planform = TrapezoidalPlanform(*B738)
    geometry = TrapezoidalPlanform.geometry(*B738)
    built = _built(OpenAVLLoads, workspace, planform)
    slope = built.moment_gradients(FlightCondition(CL=lifts, mach=mach), planform)["CL"]
    centre = 0.25 - slope  # mean aerodynamic chords aft of the chord's leading edge
    avl = (_avl_neutral_points(B738, mach, lifts) - geometry["mac_leading_edge"]) / geometry["mean_aerodynamic_chord"]
    np.testing.assert_allclose(centre, avl, rtol=0.0, atol=1e-4)
    # it is a local derivative: the lattice's neutral point moves with lift
    assert np.ptp(avl) > 1e-4


def test_the_moment_is_held_beyond_sixty_degrees_and_never_refuses():
    terms = {"lift_slope": 5.0, "lift_cubic": -1.0, "moment_sine": -0.4, "moment_square": 0.0}
    edge_lift = 5.0 * SINE_EDGE - SINE_EDGE**3
    cm, slope, per_term = moment_at_lift(np.array([edge_lift * 1.5, -edge_lift * 3.0, 40.0]), terms)
    edge = -0.4 * SINE_EDGE * np.sqrt(1.0 - SINE_EDGE**2)
    np.testing.assert_allclose(cm, [edge, -edge, edge], rtol=1e-14)
    np.testing.assert_array_equal(slope, 0.0)
    assert np.all(per_term["lift_slope"] == 0.0)


def test_section_camber_adds_the_datcom_moment_and_leaves_the_drag_bit_for_bit(workspace):
    planform = TrapezoidalPlanform(*B738)
    condition = FlightCondition(CL=[0.0, 0.45, 0.6], mach=[0.2, 0.6, 0.78])
    plain = _built(OpenAVLLoads, workspace, planform)
    cambered = _built(OpenAVLLoads.configured(section_cm0=-0.05), workspace, planform)
    first, second = plain.coefficients(condition, planform), cambered.coefficients(condition, planform)
    assert first.CD.tobytes() == second.CD.tobytes()
    wing_cm0, per_ar, per_degree = wing_zero_lift_moment(-0.05, 9.45, 25.0)
    np.testing.assert_allclose(second.Cm - first.Cm, wing_cm0, rtol=1e-12)
    assert first.Cm[0] == 0.0  # a flat lattice has no moment at zero lift
    gradients = [model.moment_gradients(condition, planform) for model in (plain, cambered)]
    np.testing.assert_allclose(gradients[1]["AR"] - gradients[0]["AR"], per_ar, rtol=1e-9)
    np.testing.assert_allclose(gradients[1]["sweep"] - gradients[0]["sweep"], per_degree, rtol=1e-9)
    np.testing.assert_array_equal(gradients[1]["CL"], gradients[0]["CL"])


@pytest.mark.slow
def test_moment_gradients_cost_three_more_adjoints_only_when_asked(workspace):
    planform = TrapezoidalPlanform(124.0, 9.4, 24.0, 0.16)  # a geometry no other test solves
    condition = FlightCondition(CL=[0.5], mach=[0.6])
    built = _built(OpenAVLLoads, workspace, planform)
    built.drag_gradients(condition, planform)
    key = (planform.key, (6, 20), tuple(OpenAVLLoads.options["mach_samples"]))
    assert workspace._planforms.get(key, derivatives=True).moment_gradients is None
    built.moment_gradients(condition, planform)
    entry = workspace._planforms.get(key, derivatives=True)
    assert entry.moment_gradients is not None and entry.planform_gradients is not None
    built.drag_gradients(condition, planform)
    assert workspace._planforms.get(key, derivatives=True) is entry  # the richer solve serves the drag too


def test_a_buildup_reports_the_lattices_moment(workspace):
    from cdadt.models import compose
    from cdadt.plugins import get_model

    buildup = compose(OpenAVLLoads, get_model("korn_wave"))
    assert buildup.MOMENT_DEPENDS_ON == OpenAVLLoads.MOMENT_DEPENDS_ON
    planform = TrapezoidalPlanform(*B738)
    condition = FlightCondition(CL=[0.3, 0.6], mach=[0.5, 0.78])
    built = _built(buildup, buildup.new_workspace(), planform)
    alone = _built(OpenAVLLoads, workspace, planform)
    cm = [model.coefficients(condition, planform).Cm for model in (built, alone)]
    np.testing.assert_array_equal(cm[0], cm[1])
    together, single = built.moment_gradients(condition, planform), alone.moment_gradients(condition, planform)
    assert set(together) == set(OpenAVLLoads.MOMENT_DEPENDS_ON)
    for name in together:
        np.testing.assert_array_equal(together[name], single[name])
    slope_together = built.moment_slope_gradients(condition, planform)
    slope_single = alone.moment_slope_gradients(condition, planform)
    for name in slope_single:
        np.testing.assert_array_equal(slope_together[name], slope_single[name])


def test_the_moment_slopes_derivatives_match_central_differences_of_the_slope(workspace, fd_error):
    from cdadt_openavl.lattice import chebyshev_samples

    coarse = OpenAVLLoads.configured(
        chordwise_panels=4, spanwise_panels=10, mach_samples=chebyshev_samples(0.0, 0.9, 5), section_cm0=-0.03
    )
    numbers = dict(zip(("area", "AR", "sweep", "taper"), B738, strict=True))
    condition = FlightCondition(CL=[0.2, 0.5, 0.8], mach=[0.3, 0.6, 0.78])

    def slope(wing=numbers, at=condition):
        planform = TrapezoidalPlanform(*wing.values())
        return _built(coarse, workspace, planform).moment_gradients(at, planform)["CL"]

    planform = TrapezoidalPlanform(*B738)
    analytic = _built(coarse, workspace, planform).moment_slope_gradients(condition, planform)
    assert set(analytic) == set(coarse.MOMENT_DEPENDS_ON)
    value = slope()
    for name in analytic:
        if name in ("CL", "mach"):
            step = 1e-5
            field = {"CL": "CL", "mach": "mach"}[name]
            up = slope(at=condition.replace(**{field: getattr(condition, field) + step}))
            down = slope(at=condition.replace(**{field: getattr(condition, field) - step}))
        else:
            step = 1e-5 * max(1.0, abs(numbers[name]))
            up = slope(wing={**numbers, name: numbers[name] + step})
            down = slope(wing={**numbers, name: numbers[name] - step})
        fd = (up - down) / (2.0 * step)
        scale = max(np.max(np.abs(fd)), 1e-3 * np.max(np.abs(value)))
        assert fd_error(analytic[name], fd, value, step, rtol=1e-5, scale=scale) < 1e-5, name
