"""The models API: value classes, validation, the AerodynamicLoads contract and its options."""

import math
import subprocess
import sys

import numpy as np
import pytest

from cdadt.models import (
    AeroCoefficients,
    AerodynamicLoads,
    FlightCondition,
    LoadsError,
    TrapezoidalPlanform,
    WingSection,
)

B738 = {"area": 124.6, "aspect_ratio": 9.45, "sweep": 25.0, "taper": 0.159}


class Minimal(AerodynamicLoads):
    """A constant-CD model, enough to exercise the base class."""

    model_name = "minimal"
    DRAG_DEPENDS_ON = ("CD0",)
    OPTIONS = {"panels": 4, "scale": 1.0, "samples": (0.0, 0.5), "fast": False}

    def __init__(self, cd0):
        self.cd0 = cd0

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        return cls(zero_lift_drag)

    def coefficients(self, condition, planform):
        return AeroCoefficients(CL=condition.CL, CD=self.cd0 * self.options["scale"])

    def drag_gradients(self, condition, planform):
        zeros = np.zeros_like(condition.CL)
        return {name: (np.ones_like(zeros) if name == "CD0" else zeros) for name in self.GRADIENT_NAMES}


# --- AeroCoefficients ------------------------------------------------------------------------


def test_coefficients_broadcast_scalars_and_default_zero_moments():
    coefficients = AeroCoefficients(CL=[0.1, 0.2, 0.3], CD=0.02)
    assert len(coefficients) == 3
    np.testing.assert_array_equal(coefficients.CD, [0.02] * 3)
    np.testing.assert_array_equal(coefficients.Cm, np.zeros(3))
    assert coefficients.NAMES == ("CL", "CD", "CY", "Cl", "Cm", "Cn")
    assert not coefficients.lateral_directional


def test_coefficients_report_lateral_directional_loads():
    assert AeroCoefficients(CL=0.5, CD=0.02, Cn=1e-4).lateral_directional


def test_coefficients_refuse_different_lengths():
    with pytest.raises(ValueError, match="common length"):
        AeroCoefficients(CL=[0.1, 0.2], CD=[0.02, 0.02, 0.02])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_coefficients_refuse_non_finite_values(bad):
    with pytest.raises(LoadsError, match="CD must be finite"):
        AeroCoefficients(CL=[0.1, 0.2], CD=[0.02, bad])


def test_coefficients_are_read_only():
    coefficients = AeroCoefficients(CL=[0.1], CD=[0.02])
    with pytest.raises(ValueError):
        coefficients.CD[0] = 1.0


# --- FlightCondition -------------------------------------------------------------------------


def test_condition_broadcasts_defaults_to_many_points():
    condition = FlightCondition(CL=np.linspace(0, 1, 11), mach=0.78)
    assert len(condition) == 11
    np.testing.assert_array_equal(condition.altitude, np.zeros(11))
    np.testing.assert_array_equal(condition.mach, np.full(11, 0.78))


def test_condition_refuses_different_lengths():
    with pytest.raises(ValueError, match="CL=3, mach=2"):
        FlightCondition(CL=[0.1, 0.2, 0.3], mach=[0.5, 0.6])


@pytest.mark.parametrize("name", FlightCondition.NAMES)
def test_condition_refuses_nan_naming_the_quantity(name):
    values = {"CL": 0.5, "mach": 0.5, "altitude": 1000.0, "dynamic_pressure": 1e4, name: [1.0, math.nan]}
    with pytest.raises(ValueError, match=f"{name} must be finite, got nan at index 1"):
        FlightCondition(**values)


@pytest.mark.parametrize("name", ["mach", "dynamic_pressure"])
def test_condition_refuses_negative_mach_and_pressure(name):
    with pytest.raises(ValueError, match=f"{name} must not be negative"):
        FlightCondition(**{"CL": 0.5, "mach": 0.5, name: -1.0})


def test_condition_indexing_and_replace():
    condition = FlightCondition(CL=[0.1, 0.2], mach=[0.3, 0.4], dynamic_pressure=1e4)
    assert condition[1].CL.tolist() == [0.2]
    assert condition.replace(mach=0.5).mach.tolist() == [0.5, 0.5]
    with pytest.raises(TypeError, match="no quantity"):
        condition.replace(speed=1.0)


# --- TrapezoidalPlanform ---------------------------------------------------------------------


def test_b738_wing_dimensions():
    wing = TrapezoidalPlanform(**B738)
    assert wing.span == pytest.approx(math.sqrt(124.6 * 9.45), rel=1e-15)
    assert wing.root_chord == pytest.approx(2 * 124.6 / (wing.span * 1.159), rel=1e-15)
    assert wing.tip_chord == pytest.approx(0.159 * wing.root_chord, rel=1e-15)
    # area recovered from the trapezoid
    assert wing.span * (wing.root_chord + wing.tip_chord) / 2 == pytest.approx(124.6, rel=1e-14)


def test_mean_aerodynamic_chord_matches_its_integral_definition():
    wing = TrapezoidalPlanform(**B738)
    y = np.linspace(0.0, wing.span / 2, 200001)
    chord = wing.root_chord + (wing.tip_chord - wing.root_chord) * y / (wing.span / 2)
    mac = np.trapz(chord**2, y) / np.trapz(chord, y)
    assert wing.mean_aerodynamic_chord == pytest.approx(mac, rel=1e-9)


def test_sections_put_the_sweep_on_the_quarter_chord():
    wing = TrapezoidalPlanform(**B738)
    root, tip = wing.sections()
    assert isinstance(root, WingSection) and (root.x, root.y, root.z) == (0.0, 0.0, 0.0)
    quarter_chord_run = (tip.x + tip.chord / 4) - (root.x + root.chord / 4)
    assert math.degrees(math.atan2(quarter_chord_run, tip.y)) == pytest.approx(25.0, rel=1e-13)
    assert tip.y == pytest.approx(wing.span / 2)


def test_reference_point_is_the_quarter_mac():
    wing = TrapezoidalPlanform(**B738)
    geometry = wing.geometry(*wing.key)
    x, y, z = wing.reference_point()
    assert (y, z) == (0.0, 0.0)
    # the MAC's leading edge lies on the leading-edge line at the MAC station
    assert x == pytest.approx(
        geometry["tip_leading_edge"] * geometry["mac_y"] / geometry["semi_span"] + wing.mean_aerodynamic_chord / 4
    )


def test_inverse_taper_is_allowed():
    wing = TrapezoidalPlanform(area=20.0, aspect_ratio=6.0, taper=1.5)
    assert wing.tip_chord > wing.root_chord


@pytest.mark.parametrize("name", ["area", "aspect_ratio", "taper"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_planform_refuses_bad_numbers_naming_them(name, bad):
    with pytest.raises(ValueError, match=rf"{name} must be (positive|finite), got {bad!r}"):
        TrapezoidalPlanform(**{**B738, name: bad})


@pytest.mark.parametrize("bad", [90.0, -95.0, math.nan])
def test_planform_refuses_impossible_sweep(bad):
    with pytest.raises(ValueError, match="sweep"):
        TrapezoidalPlanform(**{**B738, "sweep": bad})


def test_planform_refuses_non_numbers():
    with pytest.raises(ValueError, match="area must be a finite number, got 'big'"):
        TrapezoidalPlanform(area="big", aspect_ratio=9.0)


def test_planforms_compare_and_hash_by_their_four_numbers():
    assert TrapezoidalPlanform(**B738) == TrapezoidalPlanform(**B738)
    assert len({TrapezoidalPlanform(**B738), TrapezoidalPlanform(**B738)}) == 1
    assert TrapezoidalPlanform(**B738) != TrapezoidalPlanform(**{**B738, "taper": 0.2})


def test_geometry_runs_on_jax_tracers():
    jax = pytest.importorskip("jax")
    jax.config.update("jax_enable_x64", True)
    jnp = jax.numpy

    def span(area, aspect_ratio):
        return TrapezoidalPlanform.geometry(area, aspect_ratio, 25.0, 0.159, arrays=jnp)["span"]

    d_span_d_area = jax.jacfwd(span, argnums=0)(124.6, 9.45)
    assert float(d_span_d_area) == pytest.approx(0.5 * math.sqrt(9.45 / 124.6), rel=1e-12)
    tip_x = jax.jacfwd(lambda s: TrapezoidalPlanform.geometry(124.6, 9.45, s, 0.159, arrays=jnp)["tip_leading_edge"])
    semi_span = math.sqrt(124.6 * 9.45) / 2
    assert float(tip_x(25.0)) == pytest.approx(semi_span * math.radians(1) / math.cos(math.radians(25)) ** 2, rel=1e-12)


def test_wing_section_validates():
    with pytest.raises(ValueError, match="chord must be positive"):
        WingSection(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="x must be finite"):
        WingSection(math.nan, 0.0, 0.0, 1.0)


# --- AerodynamicLoads ------------------------------------------------------------------------


def test_overriding_drag_is_refused_at_class_creation():
    with pytest.raises(TypeError, match="overrides AerodynamicLoads.drag"):

        class Cheat(Minimal):
            def drag(self, condition, planform):
                return 0.0


def test_drag_is_cd_times_q_times_area():
    wing = TrapezoidalPlanform(**B738)
    condition = FlightCondition(CL=[0.4, 0.5], mach=0.7, dynamic_pressure=[1e4, 2e4])
    model = Minimal.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02)
    np.testing.assert_allclose(model.drag(condition, wing), 0.02 * np.array([1e4, 2e4]) * 124.6, rtol=1e-15)


def test_abstract_model_cannot_be_instantiated():
    class Incomplete(AerodynamicLoads):
        model_name = "incomplete"

    with pytest.raises(TypeError):
        Incomplete()


def test_default_workspace_is_none_and_gradient_names_are_the_seven():
    assert Minimal.new_workspace() is None
    assert AerodynamicLoads.GRADIENT_NAMES == ("CL", "CD0", "e", "area", "AR", "sweep", "taper")
    assert AerodynamicLoads.OPTIONAL_GRADIENT_NAMES == ("mach", "altitude")
    assert AerodynamicLoads.DRAG_DEPENDS_ON == AerodynamicLoads.GRADIENT_NAMES


def test_configured_changes_options_on_a_subclass_only():
    configured = Minimal.configured(panels=8, scale=2, samples=[0.1, 0.2])
    assert issubclass(configured, Minimal) and configured.model_name == "minimal"
    assert dict(configured.options) == {"panels": 8, "scale": 2.0, "samples": (0.1, 0.2), "fast": False}
    assert Minimal.options["panels"] == 4
    assert Minimal.configured() is Minimal


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"pannels": 8}, "minimal has no option 'pannels'; its options are: fast, panels, samples, scale"),
        ({"panels": 8.5}, "option 'panels' of minimal must be an integer, got 8.5"),
        ({"panels": True}, "option 'panels' of minimal must be an integer"),
        ({"scale": "big"}, "option 'scale' of minimal must be a number"),
        ({"samples": "0.1"}, "option 'samples' of minimal must be a list of numbers"),
        ({"fast": 1}, "option 'fast' of minimal must be true or false"),
    ],
)
def test_configured_refuses_unknown_or_mistyped_options(changes, message):
    with pytest.raises(LoadsError, match=message.replace("(", r"\(")):
        Minimal.configured(**changes)


# --- import boundaries -------------------------------------------------------------------------


def _modules_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print(' '.join(sorted(m.split('.')[0] for m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    return set(out.split())


def test_models_import_numpy_only():
    loaded = _modules_after("import cdadt.models, cdadt.models.contract, cdadt.models.validation")
    assert "numpy" in loaded
    assert not loaded & {"openmdao", "openconcept", "optvl", "jax", "scipy", "pluggy", "matplotlib"}


def test_import_cdadt_loads_no_plugin():
    loaded = _modules_after("import cdadt")
    assert not loaded & {"cdadt_polar", "numpy", "pluggy", "openmdao"}


# The value classes take real numbers only, refusing by name what numpy would coerce.
NOT_REAL = ["0.5", b"1", True, np.bool_(False), 1 + 2j, np.complex128(0.5), None, [0.5, True], [0.5, "x"], 10**400]


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_planform_refuses_strings_bools_and_complex_numbers(bad):
    with pytest.raises(ValueError, match="taper must be a finite number, got"):
        TrapezoidalPlanform(**{**B738, "taper": bad})


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_condition_refuses_strings_bools_and_complex_numbers(bad):
    with pytest.raises(ValueError, match="mach must be numeric, got"):
        FlightCondition(CL=0.5, mach=bad)


@pytest.mark.parametrize("bad", NOT_REAL, ids=repr)
def test_coefficients_refuse_strings_bools_and_complex_numbers(bad):
    with pytest.raises(LoadsError, match="CD must be numeric, got"):
        AeroCoefficients(CL=0.5, CD=bad)


def test_value_classes_still_take_ints_numpy_scalars_and_arrays():
    assert TrapezoidalPlanform(area=np.float32(124.6), aspect_ratio=9, sweep=np.int64(25), taper=0.159).sweep == 25.0
    condition = FlightCondition(CL=np.array([0.4, 0.5]), mach=[0, 1])
    assert condition.mach.dtype == float and list(condition.mach) == [0.0, 1.0]


# Finite positive numbers whose geometry overflows are refused by name, not OverflowError.
@pytest.mark.parametrize(
    "changes", [{"taper": 1e300}, {"area": 1e300, "aspect_ratio": 1e300}, {"area": 1e-320, "aspect_ratio": 1e-10}]
)
def test_planform_with_overflowing_geometry_is_a_named_value_error(changes):
    with pytest.raises(ValueError, match="has no finite wing geometry"):
        TrapezoidalPlanform(**{**B738, **changes})
