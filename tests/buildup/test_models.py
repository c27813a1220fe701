"""korn_wave and viscous_lift: the equations, their smoothness, refusals, and OpenAeroStruct's Korn."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from cdadt.conformance import run_checks
from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt_buildup import KornWaveLoads, ViscousLiftLoads
from cdadt_buildup.korn import CRITICAL_MACH_OFFSET

ROOT = Path(__file__).resolve().parents[2]
B738 = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)


def korn(**options):
    model = KornWaveLoads.configured(**options)
    return model.build(planform=B738, span_efficiency=0.8, zero_lift_drag=0.0)


def test_korn_equation_by_hand():
    cos = np.cos(np.radians(25.0))
    cl = 0.5
    expected_mdd = 0.95 / cos - 0.12 / cos**2 - cl / (10.0 * cos**3)
    condition = FlightCondition(CL=cl, mach=[0.7, 0.8])
    built = korn()
    assert built.drag_divergence_mach(condition, B738) == pytest.approx(expected_mdd, rel=1e-15)
    critical = expected_mdd - (0.1 / 80.0) ** (1.0 / 3.0)
    expected = 20.0 * np.maximum(np.array([0.7, 0.8]) - critical, 0.0) ** 4
    np.testing.assert_allclose(built.wave_drag(condition, B738), expected, rtol=1e-14)
    assert built.wave_drag(condition, B738)[0] == 0.0 and built.wave_drag(condition, B738)[1] > 5e-4


def test_the_slope_is_exactly_one_tenth_at_the_drag_divergence_mach():
    built = korn()
    mdd = float(built.drag_divergence_mach(FlightCondition(CL=0.5, mach=0.0), B738)[0])
    slope = built.drag_gradients(FlightCondition(CL=0.5, mach=mdd), B738)["mach"]
    assert slope == pytest.approx(0.1, rel=1e-12)
    assert CRITICAL_MACH_OFFSET == pytest.approx((0.1 / 80.0) ** (1.0 / 3.0))


def test_the_rise_is_c3_at_the_critical_mach():
    # Value, slope and curvature vanish from above as from below; the step in the third derivative
    # of 20 x^4 (480 x) also vanishes, only the fourth (480) jumps.
    built = korn()
    mdd = float(built.drag_divergence_mach(FlightCondition(CL=0.5, mach=0.0), B738)[0])
    critical = mdd - CRITICAL_MACH_OFFSET
    h = 1e-3
    above = built.wave_drag(FlightCondition(CL=0.5, mach=[critical + h]), B738)[0]
    assert above == pytest.approx(20.0 * h**4, rel=1e-6)
    slopes = built.drag_gradients(FlightCondition(CL=0.5, mach=[critical - h, critical + h]), B738)["mach"]
    assert slopes[0] == 0.0 and slopes[1] == pytest.approx(80.0 * h**3, rel=1e-6)


def test_options_change_the_drag_divergence_mach_as_the_equation_says():
    condition = FlightCondition(CL=0.5, mach=0.0)
    cos = np.cos(np.radians(25.0))
    base = korn().drag_divergence_mach(condition, B738)[0]
    assert korn(technology_factor=0.87).drag_divergence_mach(condition, B738)[0] == pytest.approx(base - 0.08 / cos)
    assert korn(thickness_to_chord=0.10).drag_divergence_mach(condition, B738)[0] == pytest.approx(base + 0.02 / cos**2)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"technology_factor": 0.0}, "technology_factor must be positive"),
        ({"thickness_to_chord": 0.0}, r"thickness_to_chord must lie in \(0, 1\)"),
        ({"thickness_to_chord": 1.0}, r"thickness_to_chord must lie in \(0, 1\)"),
    ],
)
def test_korn_refuses_impossible_options(options, message):
    with pytest.raises(LoadsError, match=message):
        KornWaveLoads.configured(**options)


def test_korn_refuses_supersonic_mach_by_name():
    with pytest.raises(LoadsError, match=r"korn_wave: Mach 1.2 is not subsonic"):
        korn().coefficients(FlightCondition(CL=0.5, mach=[0.8, 1.2]), B738)


def test_viscous_lift_by_hand_and_its_option():
    condition = FlightCondition(CL=[0.0, 0.5, 1.0], mach=0.78)
    built = ViscousLiftLoads.build(planform=B738, span_efficiency=0.8, zero_lift_drag=[0.02, 0.02, 0.03])
    np.testing.assert_allclose(built.coefficients(condition, B738).CD, [0.02, 0.0219, 0.03 * 1.38])
    gradients = built.drag_gradients(condition, B738)
    np.testing.assert_allclose(gradients["CL"], [0.0, 2 * 0.38 * 0.02 * 0.5, 2 * 0.38 * 0.03])
    np.testing.assert_allclose(gradients["CD0"], [1.0, 1.095, 1.38])
    assert ViscousLiftLoads.configured(factor=0.2).options["factor"] == 0.2
    with pytest.raises(LoadsError, match="factor must be a finite number not below 0"):
        ViscousLiftLoads.configured(factor=-0.1)


@pytest.mark.parametrize("model", [KornWaveLoads, ViscousLiftLoads], ids=lambda m: m.model_name)
def test_each_increment_passes_the_conformance_suite_strictly(model):
    report = run_checks(model)
    assert report.passed(strict=True), [r for r in report.results if r.status != "passed"]


def test_the_plugin_imports_no_engine():
    engines = {"openmdao", "openconcept", "optvl", "jax", "jaxlib", "openavl", "openaerostruct"}
    for path in sorted((ROOT / "plugins" / "cdadt-buildup").rglob("*.py")):
        roots = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.module:
                roots.add(node.module.split(".")[0])
        assert not roots & engines, path


# --------------------------------------------------------------------------- OpenAeroStruct


def oas_wave_drag(planform, cl, mach, t_over_c, symmetry=False, points=21):
    """OpenAeroStruct's WaveDrag on the trapezoid's mesh, its geometry from VLMGeometry."""
    om = pytest.importorskip("openmdao.api")
    from openaerostruct.aerodynamics.geometry import VLMGeometry
    from openaerostruct.aerodynamics.wave_drag import WaveDrag

    g = TrapezoidalPlanform.geometry(planform.area, planform.aspect_ratio, planform.sweep, planform.taper)
    y = np.linspace(-g["semi_span"], 0.0 if symmetry else g["semi_span"], points)
    fraction = np.abs(y) / g["semi_span"]
    mesh = np.zeros((2, points, 3))
    mesh[0, :, 0] = g["tip_leading_edge"] * fraction
    mesh[1, :, 0] = mesh[0, :, 0] + g["root_chord"] + (g["tip_chord"] - g["root_chord"]) * fraction
    mesh[:, :, 1] = y
    surface = {"name": "wing", "mesh": mesh, "symmetry": symmetry, "S_ref_type": "projected", "with_wave": True}
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("geometry", VLMGeometry(surface=surface), promotes=["*"])
    problem.model.add_subsystem("wave", WaveDrag(surface=surface), promotes=["*"])
    problem.setup()
    problem.set_val("def_mesh", mesh)
    problem.set_val("t_over_c", np.full(points - 1, t_over_c))
    values = []
    for lift, number in zip(cl, mach, strict=True):
        problem.set_val("CL", lift)
        problem.set_val("Mach_number", number)
        problem.run_model()
        values.append(float(problem.get_val("CDw").item()))
    return np.array(values)


def test_korn_wave_equals_openaerostruct_on_the_same_wing():
    pytest.importorskip("openaerostruct")
    cl = np.array([0.0, 0.3, 0.5, 0.5, 0.7, 0.8, 0.5])
    mach = np.array([0.85, 0.80, 0.70, 0.80, 0.78, 0.86, 0.90])
    ours = korn().wave_drag(FlightCondition(CL=cl, mach=mach), B738)
    theirs = oas_wave_drag(B738, cl, mach, 0.12)
    assert np.count_nonzero(ours) >= 5 and ours[2] == 0.0  # the grid straddles M_crit
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-18)
    # OpenAeroStruct doubles CDw on a half-span (symmetric) mesh, a known defect of its WaveDrag.
    np.testing.assert_allclose(oas_wave_drag(B738, cl, mach, 0.12, symmetry=True), 2.0 * theirs, rtol=1e-12)
