"""openaerostruct's pitching moment: the odd moment polar, its chord, its derivatives and the camber option."""

import numpy as np
import pytest

from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt_oas import OpenAeroStructLoads
from cdadt_oas.engine import AeroSolver
from cdadt_oas.loads import ALPHAS_DEG
from cdadt_oas.mesh import moment_reference, wing_mesh

B738 = (124.6, 9.45, 25.0, 0.159)
COARSE = OpenAeroStructLoads.configured(
    chordwise_panels=2, spanwise_panels=6, mach_samples=(0.0, 0.9), mesh_extrapolation=False
)
ALONE = OpenAeroStructLoads.configured(mesh_extrapolation=False)  # the default mesh, not extrapolated


@pytest.fixture(scope="module")
def workspace():
    store = OpenAeroStructLoads.new_workspace()
    yield store
    store.close()


def _built(model, workspace, wing):
    return model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)


@pytest.mark.parametrize("mach", [0.0, 0.75])
def test_the_moment_polar_meets_openaerostructs_moment_between_and_beyond_the_samples(workspace, mach):
    wing = TrapezoidalPlanform(*B738)
    options = ALONE.options
    mesh = wing_mesh(*B738, options["chordwise_panels"], options["spanwise_panels"], options["spacing"])
    reference = moment_reference(*B738, options["spanwise_panels"], options["spacing"])
    direct = AeroSolver(mesh.shape, True).solve(mesh, mach, (2.0, 6.0, 10.0), False, reference[:3])
    model = _built(ALONE, workspace, wing)  # mach is a sample of the default options
    cm = model.coefficients(FlightCondition(CL=direct.CL, mach=mach), wing).Cm
    np.testing.assert_allclose(cm, direct.CM * reference[3], rtol=0.0, atol=1e-6 * np.abs(cm).max())
    assert abs(reference[3] - 1.0) < 2e-3  # OpenAeroStruct's strip-wise chord against the planform's


@pytest.mark.slow
def test_the_aerodynamic_centre_is_aft_of_the_quarter_chord_near_the_lattices(workspace):
    from cdadt_openavl import OpenAVLLoads

    wing = TrapezoidalPlanform(*B738)
    condition = FlightCondition(CL=[0.3, 0.5, 0.7], mach=0.5)
    centre = 0.25 - _built(OpenAeroStructLoads, workspace, wing).moment_gradients(condition, wing)["CL"]
    lattice = OpenAVLLoads.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02)
    avl = 0.25 - lattice.moment_gradients(condition, wing)["CL"]
    assert np.all(centre > 0.3)
    np.testing.assert_allclose(centre, avl, atol=0.02)


def test_the_moment_derivative_is_right_at_every_angle_not_only_the_first():
    # OpenAeroStruct 2.12 accumulates the partials of its dimensional M from one linearization to
    # the next; the model reads CM, whose partials are replaced each time.
    numbers = (16.0, 8.0, 10.0, 0.5)
    mesh = wing_mesh(*numbers, 2, 6, "uniform")
    reference = moment_reference(*numbers, 6, "uniform")[:3]
    solver = AeroSolver(mesh.shape, True)
    solved = solver.solve(mesh, 0.3, ALPHAS_DEG, True, reference, True)
    step, index = 1e-6, 7
    moved = [mesh.copy().ravel() for _ in range(2)]
    moved[0][index] += step
    moved[1][index] -= step
    high, low = (solver.solve(m.reshape(mesh.shape), 0.3, ALPHAS_DEG, False, reference).CM for m in moved)
    np.testing.assert_allclose(solved.dCM_dmesh[:, index], (high - low) / (2 * step), rtol=1e-6)


def test_section_camber_adds_the_datcom_moment_and_leaves_the_drag_bit_for_bit(workspace):
    wing = TrapezoidalPlanform(*B738)
    condition = FlightCondition(CL=[0.0, 0.4, 0.7], mach=[0.1, 0.5, 0.8])
    plain = _built(COARSE, workspace, wing)
    cambered = _built(COARSE.configured(section_cm0=-0.05), workspace, wing)
    first, second = plain.coefficients(condition, wing), cambered.coefficients(condition, wing)
    assert first.CD.tobytes() == second.CD.tobytes()
    assert first.Cm[0] == 0.0
    np.testing.assert_allclose(second.Cm - first.Cm, wing_zero_lift_moment(-0.05, 9.45, 25.0)[0], rtol=1e-12)


def test_the_moment_declares_mach_exactly_when_compressible():
    assert OpenAeroStructLoads.MOMENT_DEPENDS_ON == ("CL", "AR", "sweep", "taper", "mach")
    incompressible = OpenAeroStructLoads.configured(compressible=False, with_wave=True)
    assert incompressible.MOMENT_DEPENDS_ON == ("CL", "AR", "sweep", "taper")
    assert "mach" in incompressible.DRAG_DEPENDS_ON  # the wave drag moves with Mach, the moment does not
