"""Forward-mode derivatives (cdadt.models.forward): exact rules, numpy's broadcasting, clear refusals."""

import math

import numpy as np
import pytest

from cdadt.models import TrapezoidalPlanform
from cdadt.models.forward import FORWARD, Tangent, jacobian

B738 = (124.6, 9.45, 25.0, 0.159)


def geometry(numbers):
    return TrapezoidalPlanform.geometry(*(numbers[i] for i in range(4)), arrays=FORWARD)


def central_difference(function, point, index, step=1e-6):
    up, down = np.array(point, dtype=float), np.array(point, dtype=float)
    up[index] += step
    down[index] -= step
    return (np.asarray(function(up)) - np.asarray(function(down))) / (2.0 * step)


def test_geometry_jacobian_matches_closed_forms():
    area, aspect_ratio, sweep, taper = B738
    jac = jacobian(geometry, B738)
    span = math.sqrt(area * aspect_ratio)
    assert jac["span"] == pytest.approx([0.5 * span / area, 0.5 * span / aspect_ratio, 0.0, 0.0], rel=1e-14)
    semi_span = span / 2
    d_tip_d_sweep = semi_span * math.radians(1.0) / math.cos(math.radians(sweep)) ** 2
    assert jac["tip_leading_edge"][2] == pytest.approx(d_tip_d_sweep, rel=1e-14)
    assert jac["root_chord"][3] == pytest.approx(-2 * area / (span * (1 + taper) ** 2), rel=1e-14)


@pytest.mark.parametrize("index", range(4))
def test_geometry_jacobian_agrees_with_central_differences(index):
    jac = jacobian(geometry, B738)
    for name in jac:

        def output(x, name=name):
            return TrapezoidalPlanform.geometry(*x)[name]

        assert jac[name][index] == pytest.approx(central_difference(output, B738, index), rel=1e-7, abs=1e-9)


def test_geometry_jacobian_agrees_with_jax():
    jax = pytest.importorskip("jax")
    from jax.experimental import enable_x64

    with enable_x64():
        reference = jax.jacfwd(lambda v: TrapezoidalPlanform.geometry(v[0], v[1], v[2], v[3], arrays=jax.numpy))(
            np.array(B738)
        )
    ours = jacobian(geometry, B738)
    for name, value in reference.items():
        np.testing.assert_allclose(ours[name], np.asarray(value), rtol=1e-14, atol=1e-15)


def test_arrays_broadcast_with_the_input_axis_kept_first():
    stations = np.linspace(0.0, 1.0, 5)
    fractions = np.linspace(0.0, 1.0, 3)

    def grid(v, arrays=FORWARD):
        chord = v[0] + (v[1] - v[0]) * stations  # shape (5,)
        x = fractions[:, None] * chord[None, :]  # numpy array times a Tangent: shape (3, 5)
        return arrays.stack([x, 0.0 * x, x / v[1]], axis=-1)

    point = np.array([6.0, 1.5])
    jac = jacobian(grid, point)
    assert jac.shape == (3, 5, 3, 2)
    for index in range(2):
        expected = central_difference(lambda p: grid(p, np), point, index)
        np.testing.assert_allclose(jac[..., index], expected, rtol=1e-8, atol=1e-8)


def test_rules_of_every_operation():
    def everything(v):
        x, y = v[0], v[1]
        return {
            "sum": 1.0 + x - y + 2.0 - (3.0 - y),
            "product": 2.0 * x * y * 0.5,
            "quotient": x / y / 2.0 + 1.0 / x,
            "powers": x**3 + y**2 + x**0 - x**-1,
            "unary": -FORWARD.sqrt(x) + (+FORWARD.tan(FORWARD.radians(y))),
            "constant": 4.0,
        }

    point = [2.0, 30.0]
    jac = jacobian(everything, point)
    for name in jac:
        for index in range(2):

            def output(p, name=name):
                value = everything(Tangent(np.asarray(p), np.zeros((2, 2))))[name]
                return value.value if isinstance(value, Tangent) else value

            expected = central_difference(output, point, index)
            assert jac[name][index] == pytest.approx(expected, rel=1e-6, abs=1e-9), (name, index)


def test_refuses_what_it_has_no_rule_for():
    x = Tangent(2.0, [1.0])
    with pytest.raises(TypeError, match="integer power only, got 0.5"):
        x**0.5
    with pytest.raises(TypeError, match="cannot be combined with str"):
        x + "1"
    with pytest.raises(TypeError, match="needs at least one Tangent"):
        FORWARD.stack([1.0, 2.0])
    with pytest.raises(ValueError, match="does not fit a value of shape"):
        Tangent([1.0, 2.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="point must be a vector"):
        jacobian(lambda v: v, 1.0)
