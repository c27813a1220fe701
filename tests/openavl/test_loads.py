# SPDX-License-Identifier: GPL-3.0-or-later
"""OpenAVLLoads (vortex_lattice): physics, exact derivatives, options, workspace and errors."""

import math

import numpy as np
import pytest

from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt.plugins import get_model
from cdadt_openavl import LatticeWorkspace, OpenAVLLoads
from cdadt_openavl.lattice import HalfWing
from cdadt_openavl.workspace import lattice_inputs

B738 = {"area": 124.6, "aspect_ratio": 9.45, "sweep": 25.0, "taper": 0.159}
CONDITION = FlightCondition(CL=[0.1, 0.5, 0.8], mach=[0.05, 0.45, 0.78], dynamic_pressure=1e4)


@pytest.fixture(scope="module")
def workspace():
    store = OpenAVLLoads.new_workspace()
    yield store
    store.close()


def build(workspace, wing, zero_lift_drag=0.02, span_efficiency=0.8):
    return OpenAVLLoads.build(
        planform=wing, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace
    )


def test_registered_under_its_name():
    assert get_model("vortex_lattice") is OpenAVLLoads
    assert OpenAVLLoads.DRAG_DEPENDS_ON == ("CL", "CD0", "AR", "sweep", "taper", "mach")


def test_b738_span_efficiency_and_moment(workspace):
    wing = TrapezoidalPlanform(**B738)
    coefficients = build(workspace, wing).coefficients(CONDITION, wing)
    e = CONDITION.CL**2 / (math.pi * wing.aspect_ratio * (coefficients.CD - 0.02))
    assert np.all((0.98 < e) & (e < 1.0))  # an untwisted flat-plate lattice is near-elliptic
    assert np.all(np.diff(coefficients.Cm) < 0)  # nose-down with lift about the quarter MAC of a swept wing
    assert not coefficients.lateral_directional


def test_span_efficiency_offered_is_not_read(workspace):
    wing = TrapezoidalPlanform(**B738)
    cd = [build(workspace, wing, span_efficiency=e).coefficients(CONDITION, wing).CD for e in (0.5, 0.9)]
    np.testing.assert_array_equal(cd[0], cd[1])
    assert np.all(build(workspace, wing).drag_gradients(CONDITION, wing)["e"] == 0.0)


@pytest.mark.parametrize(
    "planform",
    [
        B738,
        {"area": 30.0, "aspect_ratio": 5.0, "sweep": 0.0, "taper": 1.3},
        {"area": 60.0, "aspect_ratio": 12.0, "sweep": 35.0, "taper": 0.3},
    ],
    ids=["b738", "inverse-taper", "swept-high-ar"],
)
@pytest.mark.slow
def test_gradients_match_central_differences(workspace, planform):
    wing = TrapezoidalPlanform(**planform)
    cd0 = np.array([0.02, 0.021, 0.022])
    gradients = build(workspace, wing, cd0).drag_gradients(CONDITION, wing)

    def cd(condition=CONDITION, **change):
        changed = TrapezoidalPlanform(**{**planform, **change})
        return build(workspace, changed, cd0).coefficients(condition, changed).CD

    for name, key in {"area": "area", "AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}.items():
        h = 1e-5 * max(1.0, planform[key])
        fd = (cd(**{key: planform[key] + h}) - cd(**{key: planform[key] - h})) / (2 * h)
        np.testing.assert_allclose(gradients[name], fd, rtol=2e-6, atol=1e-11, err_msg=name)
    for name in ("CL", "mach"):
        attribute = "CL" if name == "CL" else "mach"
        h = 1e-6
        plus = CONDITION.replace(**{attribute: getattr(CONDITION, attribute) + h})
        minus = CONDITION.replace(**{attribute: getattr(CONDITION, attribute) - h})
        np.testing.assert_allclose(gradients[name], (cd(plus) - cd(minus)) / (2 * h), rtol=1e-6, atol=1e-11)
    np.testing.assert_array_equal(gradients["CD0"], np.ones(3))


@pytest.mark.parametrize(
    "planform", [B738, {"area": 30.0, "aspect_ratio": 5.0, "sweep": 0.0, "taper": 1.3}], ids=["b738", "low-ar"]
)
@pytest.mark.slow
def test_drag_and_its_mach_derivative_match_a_direct_solve_at_any_mach(workspace, planform):
    # Between the Mach samples the reported CD must be the lattice's own (within 1e-6) and dCD/dM
    # its exact derivative (within 1e-4 of the derivative's scale; pointwise relative error is
    # meaningless where dk/dM changes sign, near Mach 0.86 on the B738 wing). Measured: 5e-11 and
    # 2e-5 on the B738 wing; the natural spline through the former 7 samples gave 3e-7 and 7e-2
    # there, 2e-6 and 2e-1 on the low-AR wing.
    wing = TrapezoidalPlanform(**planform)
    machs = np.array([0.04, 0.15, 0.26, 0.4, 0.55, 0.6, 0.7, 0.78, 0.8, 0.84, 0.86, 0.87, 0.88, 0.895])
    cl = np.full(machs.size, 0.8)
    condition = FlightCondition(CL=cl, mach=machs)
    model = build(workspace, wing, zero_lift_drag=0.02)
    cd = model.coefficients(condition, wing).CD
    slope = model.drag_gradients(condition, wing)["mach"]

    half = HalfWing(**lattice_inputs(*wing.key))
    exact_cd, exact_slope = [], []
    for mach, lift in zip(machs, cl, strict=True):
        polar = workspace.engine.solve_with_derivatives(half, mach, moments=False)
        offset = lift - polar.CLminD
        d_mach = {term: polar.partials[term]["mach"] for term in ("CDmin", "k", "CLminD")}
        exact_cd.append(0.02 + polar.drag(lift))
        exact_slope.append(d_mach["CDmin"] + d_mach["k"] * offset**2 - 2.0 * polar.k * offset * d_mach["CLminD"])
    exact_cd, exact_slope = np.array(exact_cd), np.array(exact_slope)
    assert np.max(np.abs(cd - exact_cd)) < 1e-6
    scale = np.max(np.abs(exact_slope))
    assert scale > 1e-4  # Mach really moves the drag
    assert np.max(np.abs(slope - exact_slope)) < 1e-4 * scale


def test_drag_at_fixed_shape_is_scale_invariant_so_area_is_not_declared(workspace):
    # Induced CD of a lattice depends on shape, not size: why "area" is not in DRAG_DEPENDS_ON.
    small, large = TrapezoidalPlanform(**{**B738, "area": 50.0}), TrapezoidalPlanform(**B738)
    np.testing.assert_allclose(
        build(workspace, small).coefficients(CONDITION, small).CD,
        build(workspace, large).coefficients(CONDITION, large).CD,
        rtol=1e-12,
    )
    assert "area" not in OpenAVLLoads.DRAG_DEPENDS_ON
    assert np.all(build(workspace, large).drag_gradients(CONDITION, large)["area"] == 0.0)


def test_mach_outside_the_samples_is_a_loads_error(workspace):
    wing = TrapezoidalPlanform(**B738)
    with pytest.raises(LoadsError, match=r"Mach 0.95 is outside the solved range \[0.0, 0.9\]"):
        build(workspace, wing).coefficients(FlightCondition(CL=0.5, mach=0.95), wing)
    narrow = OpenAVLLoads.configured(mach_samples=(0.2, 0.5))
    with pytest.raises(LoadsError, match="outside the solved range"):
        narrow.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace).coefficients(
            FlightCondition(CL=0.5, mach=0.1), wing
        )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"chordwise_panels": 0}, "chordwise_panels must be >= 1"),
        ({"spanwise_panels": 501}, "exceeds optvl's strip limit"),
        ({"chordwise_panels": 26, "spanwise_panels": 200}, "exceeds the cap of 2000 vortices"),
        ({"mach_samples": (0.5, 0.3)}, "strictly increasing"),
        (
            {"mach_samples": (0.0, 0.5, 0.95)},
            r"mach_samples must be at least 2 strictly increasing Mach numbers in \[0, 0.9\], got",
        ),
        ({"spanwise_panels": 2.5}, "must be an integer"),
    ],
)
def test_bad_options_are_refused_before_any_solve(options, message):
    with pytest.raises(LoadsError, match=message):
        OpenAVLLoads.configured(**options)


def test_options_change_the_lattice(workspace):
    wing = TrapezoidalPlanform(**B738)
    coarse = OpenAVLLoads.configured(chordwise_panels=2, spanwise_panels=8)
    cd_default = build(workspace, wing).coefficients(CONDITION, wing).CD
    cd_coarse = coarse.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)
    assert not np.array_equal(cd_coarse.coefficients(CONDITION, wing).CD, cd_default)
    assert (2, 8) in workspace.engine.densities and (6, 20) in workspace.engine.densities


def test_workspace_is_kept_and_a_foreign_one_refused(workspace):
    wing = TrapezoidalPlanform(**B738)
    assert build(workspace, wing).workspace is workspace
    assert isinstance(build(None, wing).workspace, LatticeWorkspace)
    with pytest.raises(LoadsError, match="needs the workspace from its own new_workspace"):
        build({"polars": {}}, wing)


def _rss_mb():
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


@pytest.mark.slow
def test_memory_stays_flat_over_500_geometry_changes():
    # The one memory test: optvl never frees a solver, so one per density must serve every geometry.
    model = OpenAVLLoads.configured(mach_samples=(0.0, 0.8))
    workspace = model.new_workspace()
    rng = np.random.default_rng(3)

    def step(i):
        # a new geometry and new Mach numbers every step: the solver is updated in place for both
        condition = FlightCondition(CL=[0.3, 0.6], mach=0.8 * rng.random(2))
        wing = TrapezoidalPlanform(
            100 + 40 * rng.random(), 7 + 4 * rng.random(), 30 * rng.random(), 0.15 + 0.3 * rng.random()
        )
        loads = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)
        loads.coefficients(condition, wing)
        if i % 50 == 0:
            loads.drag_gradients(condition, wing)

    for i in range(5):
        step(i)  # imports, the solver, JAX's compiled Jacobian
    start = _rss_mb()
    for i in range(500):
        step(i)
    growth = _rss_mb() - start
    assert workspace.engine.densities == ((6, 20),)
    assert growth < 50.0, f"resident memory grew {growth:.1f} MB over 500 geometries"
    workspace.close()


def test_a_burst_of_values_only_wings_keeps_the_wing_solved_with_derivatives():
    workspace = LatticeWorkspace(cache_size=0, planforms=2)  # no engine cache: the store alone answers
    try:
        options = OpenAVLLoads.options
        wing = TrapezoidalPlanform(124.6, 9.45, 25.0, 0.159)
        first = workspace.solved(wing, options, derivatives=True)
        for aspect_ratio in (8.0, 8.5, 9.0):
            workspace.solved(TrapezoidalPlanform(124.6, aspect_ratio, 25.0, 0.159), options, derivatives=False)
        assert workspace.solved(wing, options, derivatives=True) is first
        assert workspace.solved(wing, options, derivatives=False) is first
        assert len(workspace) == 3
    finally:
        workspace.close()
