"""OpenAeroStructLoads (openaerostruct): physics, exact derivatives, options, workspace and errors.

Most tests use a 2 x 6 mesh alone (no extrapolation), where a geometry with derivatives costs
~1 s; the physics is the same at every mesh size (the default is checked by ``cdadt check`` and
the mission tests). The extrapolation to the converged mesh has tests of its own
(``test_extrapolation.py``).
"""

import numpy as np
import pytest

from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt.plugins import get_model
from cdadt_oas import OASWorkspace, OpenAeroStructLoads
from cdadt_oas.loads import ALPHAS_DEG
from cdadt_oas.mesh import wing_mesh

B738 = {"area": 124.6, "aspect_ratio": 9.45, "sweep": 25.0, "taper": 0.159}
CONDITION = FlightCondition(CL=[0.1, 0.5, 0.8], mach=[0.05, 0.45, 0.78], dynamic_pressure=1e4)
COARSE = OpenAeroStructLoads.configured(chordwise_panels=2, spanwise_panels=6, mesh_extrapolation=False)


@pytest.fixture(scope="module")
def workspace():
    return OpenAeroStructLoads.new_workspace()


def build(workspace, wing, zero_lift_drag=0.02, span_efficiency=0.8, model=COARSE):
    return model.build(
        planform=wing, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace
    )


def test_registered_under_its_name_and_declares_mach_only_with_prandtl_glauert():
    assert get_model("openaerostruct") is OpenAeroStructLoads
    assert OpenAeroStructLoads.DRAG_DEPENDS_ON == ("CL", "CD0", "AR", "sweep", "taper", "mach")
    assert COARSE.DRAG_DEPENDS_ON == ("CL", "CD0", "AR", "sweep", "taper", "mach")
    incompressible = OpenAeroStructLoads.configured(compressible=False)
    assert incompressible.DRAG_DEPENDS_ON == ("CL", "CD0", "AR", "sweep", "taper")


def test_incompressible_drag_does_not_move_with_mach_and_prandtl_glauert_does(workspace):
    wing = TrapezoidalPlanform(**B738)
    incompressible = COARSE.configured(compressible=False)
    slow, fast = FlightCondition(CL=0.5, mach=0.1), FlightCondition(CL=0.5, mach=0.8)
    flat = build(workspace, wing, model=incompressible)
    assert flat.coefficients(slow, wing).CD == flat.coefficients(fast, wing).CD
    assert "mach" not in flat.drag_gradients(slow, wing)
    pg = build(workspace, wing)
    assert abs(pg.coefficients(fast, wing).CD - pg.coefficients(slow, wing).CD) > 1e-4


def test_mesh_is_the_planform(workspace):
    wing = TrapezoidalPlanform(**B738)
    mesh = wing_mesh(*wing.key, 3, 8, "cosine")
    assert mesh.shape == (4, 9, 3)
    chords = mesh[-1, :, 0] - mesh[0, :, 0]
    widths = np.diff(mesh[0, :, 1])
    projected = 2.0 * np.sum(widths * 0.5 * (chords[1:] + chords[:-1]))
    assert projected == pytest.approx(wing.area, rel=1e-12)
    assert mesh[0, 0, 1] == pytest.approx(-wing.span / 2) and mesh[0, -1, 1] == 0.0
    assert chords[0] == pytest.approx(wing.tip_chord) and chords[-1] == pytest.approx(wing.root_chord)
    quarter = mesh[0, :, 0] + 0.25 * chords  # the quarter-chord line carries the stated sweep
    assert np.degrees(np.arctan2(quarter[0] - quarter[-1], wing.span / 2)) == pytest.approx(25.0)
    assert np.all(mesh[:, :, 2] == 0.0)


def test_polar_meets_openaerostruct_at_the_angle_that_gives_the_lift(workspace):
    # The even polar through three angles against OpenAeroStruct solved at other angles.
    wing = TrapezoidalPlanform(**B738)
    model = COARSE.configured(compressible=False)
    mesh = wing_mesh(*wing.key, 2, 6, "uniform")
    solver = workspace.engine.solver(mesh.shape, False)
    direct = solver.solve(mesh, 0.0, (1.0, 2.5, 6.0, 10.0, 14.0), derivatives=False)
    fitted = build(workspace, wing, zero_lift_drag=0.0, model=model).coefficients(
        FlightCondition(CL=direct.CL, mach=0.0), wing
    )
    np.testing.assert_allclose(fitted.CD, direct.CD, rtol=1e-6, atol=0.0)  # measured: 2e-7 at 4 x 12
    assert direct.CL[-1] > 1.1  # the check reaches beyond the cruise lift (14 deg, beyond the 12 deg sample)


def test_span_efficiency_offered_is_not_read(workspace):
    wing = TrapezoidalPlanform(**B738)
    cd = [build(workspace, wing, span_efficiency=e).coefficients(CONDITION, wing).CD for e in (0.5, 0.9)]
    np.testing.assert_array_equal(cd[0], cd[1])
    assert np.all(build(workspace, wing).drag_gradients(CONDITION, wing)["e"] == 0.0)


@pytest.mark.parametrize(
    "planform",
    [B738, {"area": 30.0, "aspect_ratio": 5.0, "sweep": 0.0, "taper": 1.3}],
    ids=["b738", "inverse-taper"],
)
def test_gradients_match_central_differences(workspace, planform):
    wing = TrapezoidalPlanform(**planform)
    cd0 = np.array([0.02, 0.021, 0.022])
    gradients = build(workspace, wing, cd0).drag_gradients(CONDITION, wing)

    def cd(condition=CONDITION, **change):
        changed = TrapezoidalPlanform(**{**planform, **change})
        return build(workspace, changed, cd0).coefficients(condition, changed).CD

    for name, key in {"AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}.items():
        h = 1e-5 * max(1.0, planform[key])
        fd = (cd(**{key: planform[key] + h}) - cd(**{key: planform[key] - h})) / (2 * h)
        np.testing.assert_allclose(gradients[name], fd, rtol=2e-6, atol=1e-11, err_msg=name)
    for name in ("CL", "mach"):
        h = 1e-6
        plus = CONDITION.replace(**{name: getattr(CONDITION, name) + h})
        minus = CONDITION.replace(**{name: getattr(CONDITION, name) - h})
        np.testing.assert_allclose(gradients[name], (cd(plus) - cd(minus)) / (2 * h), rtol=1e-6, atol=1e-11)
    np.testing.assert_array_equal(gradients["CD0"], np.ones(3))


def test_a_wrong_planform_gradient_would_be_caught(workspace):
    # The comparison above is not vacuous: 0.1 % off in dCD/dAR exceeds its tolerance.
    wing = TrapezoidalPlanform(**B738)
    analytic = build(workspace, wing).drag_gradients(CONDITION, wing)["AR"]
    h = 1e-5 * 9.45
    up, down = (TrapezoidalPlanform(**{**B738, "aspect_ratio": 9.45 + s}) for s in (h, -h))
    fd = build(workspace, up).coefficients(CONDITION, up).CD - build(workspace, down).coefficients(CONDITION, down).CD
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(1.001 * analytic, fd / (2 * h), rtol=2e-6, atol=1e-11)


def test_drag_at_fixed_shape_is_scale_invariant_so_area_is_not_declared(workspace):
    small, large = TrapezoidalPlanform(**{**B738, "area": 50.0}), TrapezoidalPlanform(**B738)
    np.testing.assert_allclose(
        build(workspace, small).coefficients(CONDITION, small).CD,
        build(workspace, large).coefficients(CONDITION, large).CD,
        rtol=1e-10,
    )
    assert "area" not in OpenAeroStructLoads.DRAG_DEPENDS_ON
    assert np.all(build(workspace, large).drag_gradients(CONDITION, large)["area"] == 0.0)


def test_one_nested_problem_per_mesh_size_reused_across_geometries():
    workspace = OpenAeroStructLoads.new_workspace()
    condition = FlightCondition(CL=[0.3, 0.6], mach=[0.2, 0.7])
    for area in (100.0, 120.0, 140.0):
        wing = TrapezoidalPlanform(**{**B738, "area": area})
        build(workspace, wing).coefficients(condition, wing)
    solver = workspace.engine.solver((3, 7, 3), True)
    assert workspace.engine.sizes == ((2, 6, True),)
    solves = workspace.solves
    wing = TrapezoidalPlanform(**{**B738, "area": 120.0})
    build(workspace, wing).coefficients(condition.replace(CL=[0.4, 0.5]), wing)  # a stored geometry
    assert workspace.solves == solves
    assert workspace.engine.solver((3, 7, 3), True) is solver
    wide = COARSE.configured(spanwise_panels=8)
    build(workspace, wing, model=wide).coefficients(condition, wing)
    assert workspace.engine.sizes == ((2, 6, True), (2, 8, True))


def test_mach_outside_the_samples_is_a_loads_error(workspace):
    wing = TrapezoidalPlanform(**B738)
    with pytest.raises(LoadsError, match=r"openaerostruct: Mach 0.95 is outside the solved range \[0.0, 0.9\]"):
        build(workspace, wing).coefficients(FlightCondition(CL=0.5, mach=0.95), wing)
    with pytest.raises(LoadsError, match="Mach 1.0 is not subsonic"):
        build(workspace, wing, model=COARSE.configured(compressible=False)).drag_gradients(
            FlightCondition(CL=0.5, mach=1.0), wing
        )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"chordwise_panels": 0}, "chordwise_panels must be >= 1"),
        ({"chordwise_panels": 40, "spanwise_panels": 60}, "exceeds the cap of 2000 panels"),
        ({"spacing": "sine"}, r"spacing must be one of \('cosine', 'uniform'\)"),
        ({"mach_samples": (0.5, 0.3)}, "strictly increasing"),
        ({"mach_samples": (0.5,)}, "at least two"),
        ({"mach_samples": (0.0, 0.5, 0.95)}, r"mach_samples must lie in \[0, 0.9\]"),
        ({"spanwise_panels": 2.5}, "must be an integer"),
        ({"compressible": 1}, "must be true or false"),
    ],
)
def test_bad_options_are_refused_before_any_solve(options, message):
    with pytest.raises(LoadsError, match=message):
        OpenAeroStructLoads.configured(**options)


def test_a_wing_the_mesh_cannot_resolve_is_a_loads_error(workspace):
    steep = TrapezoidalPlanform(**{**B738, "sweep": 85.0})
    with pytest.raises(LoadsError, match=r"openaerostruct: leading-edge sweep 85.\d+ deg exceeds"):
        build(workspace, steep).coefficients(CONDITION, steep)


def test_workspace_is_kept_and_another_models_store_is_refused_by_name(workspace):
    from cdadt_openavl import LatticeWorkspace, OpenAVLLoads

    wing = TrapezoidalPlanform(**B738)
    assert build(workspace, wing).workspace is workspace
    assert isinstance(build(None, wing).workspace, OASWorkspace)
    lattice_store = OpenAVLLoads.new_workspace()
    try:
        with pytest.raises(
            LoadsError,
            match="openaerostruct needs the workspace from its own new_workspace"
            r"\(\), got LatticeWorkspace",
        ):
            build(lattice_store, wing)
        with pytest.raises(LoadsError, match=r"vortex_lattice needs the workspace .*got OASWorkspace"):
            OpenAVLLoads.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)
        assert isinstance(lattice_store, LatticeWorkspace)
    finally:
        lattice_store.close()


def test_the_fit_needs_lift_rising_with_incidence():
    assert ALPHAS_DEG == tuple(sorted(ALPHAS_DEG)) and ALPHAS_DEG[0] > 0.0


WAVE = COARSE.configured(with_wave=True)
TRANSONIC = FlightCondition(CL=[0.3, 0.5, 0.7, 0.5], mach=[0.6, 0.78, 0.8, 0.85])


def test_wave_drag_is_opt_in_and_adds_openaerostructs_korn_drag(workspace):
    wing = TrapezoidalPlanform(**B738)
    assert OpenAeroStructLoads.options["with_wave"] is False
    assert COARSE.configured(compressible=False, with_wave=True).DRAG_DEPENDS_ON[-1] == "mach"
    without = build(workspace, wing).coefficients(TRANSONIC, wing).CD
    with_wave = build(workspace, wing, model=WAVE).coefficients(TRANSONIC, wing).CD
    added = with_wave - without
    assert added[0] == 0.0  # below the critical Mach number
    assert np.all(added[1:] > 1e-5) and added[3] > added[1]  # drag rises with Mach past Mcrit
    thin = build(workspace, wing, model=WAVE.configured(thickness_to_chord=0.09)).coefficients(TRANSONIC, wing).CD
    assert np.all(thin <= with_wave) and thin[3] < with_wave[3]


def test_wave_drag_gradients_match_central_differences(workspace):
    planform = B738
    wing = TrapezoidalPlanform(**planform)
    gradients = build(workspace, wing, model=WAVE).drag_gradients(TRANSONIC, wing)

    def cd(condition=TRANSONIC, **change):
        changed = TrapezoidalPlanform(**{**planform, **change})
        return build(workspace, changed, model=WAVE).coefficients(condition, changed).CD

    for name, key in {"AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}.items():
        h = 1e-5 * max(1.0, planform[key])
        fd = (cd(**{key: planform[key] + h}) - cd(**{key: planform[key] - h})) / (2 * h)
        np.testing.assert_allclose(gradients[name], fd, rtol=2e-6, atol=1e-11, err_msg=name)
    for name in ("CL", "mach"):
        h = 1e-6
        plus = TRANSONIC.replace(**{name: getattr(TRANSONIC, name) + h})
        minus = TRANSONIC.replace(**{name: getattr(TRANSONIC, name) - h})
        np.testing.assert_allclose(gradients[name], (cd(plus) - cd(minus)) / (2 * h), rtol=1e-6, atol=1e-11)


def test_thickness_outside_its_range_is_refused():
    with pytest.raises(LoadsError, match=r"thickness_to_chord must be in \(0, 0.5\), got 0.0"):
        OpenAeroStructLoads.configured(thickness_to_chord=0.0)


def test_mesh_jacobian_is_the_derivative_of_the_mesh():
    from cdadt_oas.mesh import mesh_jacobian

    wing = TrapezoidalPlanform(**B738)
    jacobian = mesh_jacobian(wing, 3, 5, "cosine")
    numbers = np.array(wing.key)
    for column in range(4):
        h = 1e-6 * max(1.0, abs(numbers[column]))
        up, down = numbers.copy(), numbers.copy()
        up[column] += h
        down[column] -= h
        fd = (wing_mesh(*up, 3, 5, "cosine") - wing_mesh(*down, 3, 5, "cosine")).ravel() / (2 * h)
        np.testing.assert_allclose(jacobian[:, column], fd, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(jacobian[2::3], 0.0)  # z stays 0: the mesh is flat whatever the planform


def test_the_polar_in_powers_of_cl_squared_is_the_lagrange_polar():
    from cdadt_oas.polar import even_polar, power_coefficients, powers

    cl_samples, cd_samples = np.array([0.35, 0.7, 1.05]), np.array([0.004, 0.0171, 0.0402])
    cl = np.linspace(0.0, 1.3, 14)
    value, slope = even_polar(cl_samples, cd_samples, cl)
    power, power_slope = powers(cl, 3)
    coefficients = power_coefficients(cl_samples, cd_samples)
    np.testing.assert_allclose(power @ coefficients, value, rtol=1e-12, atol=1e-17)
    np.testing.assert_allclose(power_slope @ coefficients, slope, rtol=1e-12, atol=1e-17)


def test_a_burst_of_values_only_wings_keeps_the_wing_solved_with_derivatives():
    model = OpenAeroStructLoads.configured(
        chordwise_panels=2, spanwise_panels=2, mesh_extrapolation=False, mach_samples=(0.0, 0.9)
    )
    workspace = OASWorkspace(planforms=2)
    wing = TrapezoidalPlanform(**B738)
    build(workspace, wing, model=model).drag_gradients(CONDITION, wing)
    for aspect_ratio in (8.0, 8.5, 9.0):  # finite-difference or line-search wings: values only
        other = TrapezoidalPlanform(**{**B738, "aspect_ratio": aspect_ratio})
        build(workspace, other, model=model).coefficients(CONDITION, other)
    solves = workspace.solves
    build(workspace, wing, model=model).drag_gradients(CONDITION, wing)
    assert workspace.solves == solves
