"""The Richardson extrapolation of openaerostruct's drag to the converged mesh (the default).

Fast tests on the smallest mesh it takes (4 x 4, from 2 x 2 and 3 x 3); the accuracy of the
shipped default against the converged value is a slow test (the reference solves 12 x 36 and
16 x 48, ~30 s).
"""

import numpy as np
import pytest

from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt_oas import OpenAeroStructLoads
from cdadt_oas.extrapolation import LEVELS, mesh_levels

B738 = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
CONDITION = FlightCondition(CL=[0.1, 0.5, 0.8], mach=[0.05, 0.45, 0.78])
SMALL = OpenAeroStructLoads.configured(chordwise_panels=4, spanwise_panels=4, mach_samples=(0.0, 0.5, 0.9))


def build(model, workspace, wing=B738):
    return model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.0, workspace=workspace)


def alone(chordwise, spanwise):
    return SMALL.configured(chordwise_panels=chordwise, spanwise_panels=spanwise, mesh_extrapolation=False)


def test_the_default_extrapolates_from_half_three_quarters_and_all_of_its_panels():
    assert OpenAeroStructLoads.options["mesh_extrapolation"] is True
    assert mesh_levels(4, 12, True) == ((2.0, 2, 6), (-9.0, 3, 9), (8.0, 4, 12))
    assert mesh_levels(4, 12, False) == ((1.0, 4, 12),)
    assert sum(weight for _, weight in LEVELS) == 1.0  # a converged drag is left as it is


def test_drag_and_gradients_are_the_same_combination_of_the_meshes_alone():
    workspace = OpenAeroStructLoads.new_workspace()
    extrapolated = build(SMALL, workspace)
    cd = extrapolated.coefficients(CONDITION, B738).CD
    gradients = extrapolated.drag_gradients(CONDITION, B738)
    solves = workspace.solves
    parts = [(weight, build(alone(c, s), workspace)) for weight, c, s in mesh_levels(4, 4, True)]
    assert workspace.solves == solves  # each mesh was solved and stored as it is on its own
    assert workspace.engine.sizes == ((2, 2, True), (3, 3, True), (4, 4, True))
    combined = sum(weight * part.coefficients(CONDITION, B738).CD for weight, part in parts)
    np.testing.assert_allclose(cd, combined, rtol=1e-13, atol=0.0)
    part_gradients = [(weight, part.drag_gradients(CONDITION, B738)) for weight, part in parts]
    for name in ("CL", "AR", "sweep", "taper", "mach"):
        expected = sum(weight * g[name] for weight, g in part_gradients)
        np.testing.assert_allclose(gradients[name], expected, rtol=1e-12, atol=1e-15, err_msg=name)
    np.testing.assert_array_equal(gradients["CD0"], np.ones(3))


def test_extrapolated_gradients_match_central_differences():
    workspace = OpenAeroStructLoads.new_workspace()
    gradients = build(SMALL, workspace).drag_gradients(CONDITION, B738)
    for name, index in (("AR", 1), ("sweep", 2), ("taper", 3)):
        numbers = list(B738.key)
        h = 1e-5 * max(1.0, numbers[index])
        cds = []
        for step in (h, -h):
            changed = list(numbers)
            changed[index] += step
            wing = TrapezoidalPlanform(*changed)
            cds.append(build(SMALL, workspace, wing).coefficients(CONDITION, wing).CD)
        np.testing.assert_allclose(gradients[name], (cds[0] - cds[1]) / (2 * h), rtol=2e-6, atol=1e-11, err_msg=name)


def test_a_mesh_the_levels_cannot_divide_is_refused_with_the_way_out():
    with pytest.raises(LoadsError, match=r"multiples of 4 .* got 6 x 18; .* set mesh_extrapolation = false"):
        OpenAeroStructLoads.configured(chordwise_panels=6, spanwise_panels=18)
    assert OpenAeroStructLoads.configured(chordwise_panels=6, spanwise_panels=18, mesh_extrapolation=False)


@pytest.mark.slow
def test_the_default_span_efficiency_is_within_one_percent_of_the_converged_value():
    # Converged value: the meshes 12 x 36 and 16 x 48 alone, extrapolated in 1/panels (first order).
    machs = (0.0, 0.78)
    condition = FlightCondition(CL=[0.5, 0.5], mach=list(machs))
    workspace = OpenAeroStructLoads.new_workspace()

    def efficiency(**options):
        model = OpenAeroStructLoads.configured(mach_samples=machs, **options)
        cd = build(model, workspace).coefficients(condition, B738).CD
        return 0.25 / (np.pi * B738.aspect_ratio * cd)

    fine = {n: efficiency(chordwise_panels=n, spanwise_panels=3 * n, mesh_extrapolation=False) for n in (12, 16)}
    converged = (16 * fine[16] - 12 * fine[12]) / 4
    default_alone = efficiency(mesh_extrapolation=False)
    assert np.all(default_alone / converged - 1.0 > 0.05)  # 7 % and 8.6 %: the error extrapolation removes
    np.testing.assert_allclose(efficiency(), converged, rtol=0.01)
