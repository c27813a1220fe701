"""Forward-mode derivatives of code written against an injected array module (numpy only).

:meth:`TrapezoidalPlanform.geometry <cdadt.models.TrapezoidalPlanform.geometry>` takes the
array module it computes with, so that one statement of the wing serves both the solve and its
derivatives. :data:`FORWARD` is such a module: its numbers are :class:`Tangent` objects, each a
value with its derivatives with respect to a few inputs, propagated exactly by the chain rule at
every operation (dual numbers). :func:`jacobian` seeds the inputs and returns every output's
derivatives, so a lattice model gets the Jacobian of its geometry in microseconds, without an
automatic-differentiation library to import or a compiler to warm up.

The derivatives are analytic, not differenced: each operation applies its own derivative rule
to the exact values. The module offers what wing geometry needs (``+ - * /``, integer powers,
indexing, ``sqrt``, ``tan``, ``radians``, ``stack``); anything else raises ``TypeError``.

Examples
--------
>>> from cdadt.models import TrapezoidalPlanform
>>> from cdadt.models.forward import FORWARD, jacobian
>>> def span(numbers):
...     return TrapezoidalPlanform.geometry(*numbers, arrays=FORWARD)["span"]
>>> d_span = jacobian(span, [124.6, 9.45, 25.0, 0.159])  # d span / d (area, AR, sweep, taper)
>>> [round(float(value), 5) for value in d_span]
[0.1377, 1.81557, 0.0, 0.0]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["FORWARD", "Tangent", "jacobian"]


class Tangent:
    """A value and its derivatives with respect to ``n`` inputs.

    Parameters
    ----------
    value : array_like
        The value, of any shape ``S``.
    tangent : array_like
        Its derivatives, shape ``(n, *S)``: ``tangent[i]`` is d value / d input ``i``.
    """

    __slots__ = ("tangent", "value")
    __array_ufunc__ = None  # numpy's operators hand a Tangent operand back to its reflected method

    def __init__(self, value: ArrayLike, tangent: ArrayLike) -> None:
        self.value = np.asarray(value, dtype=float)
        self.tangent = np.asarray(tangent, dtype=float)
        if self.tangent.shape[1:] != self.value.shape:
            raise ValueError(f"tangent of shape {self.tangent.shape} does not fit a value of shape {self.value.shape}")

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the value."""
        return self.value.shape

    @property
    def ndim(self) -> int:
        """Number of dimensions of the value."""
        return self.value.ndim

    def __repr__(self) -> str:
        return f"Tangent(value={self.value!r}, tangent={self.tangent!r})"

    # -- arithmetic: each result's tangent by the rule of its operation ---------------------

    def __neg__(self) -> Tangent:
        return Tangent(-self.value, -self.tangent)

    def __pos__(self) -> Tangent:
        return self

    def __add__(self, other: Any) -> Tangent:
        if isinstance(other, Tangent):
            return _result(self.value + other.value, _lift(self.tangent, other) + _lift(other.tangent, self))
        other = _constant(other)
        return _result(self.value + other, _lift(self.tangent, other))

    def __radd__(self, other: Any) -> Tangent:
        other = _constant(other)
        return _result(other + self.value, _lift(self.tangent, other))

    def __sub__(self, other: Any) -> Tangent:
        if isinstance(other, Tangent):
            return _result(self.value - other.value, _lift(self.tangent, other) - _lift(other.tangent, self))
        other = _constant(other)
        return _result(self.value - other, _lift(self.tangent, other))

    def __rsub__(self, other: Any) -> Tangent:
        other = _constant(other)
        return _result(other - self.value, -_lift(self.tangent, other))

    def __mul__(self, other: Any) -> Tangent:
        if isinstance(other, Tangent):
            tangent = _lift(self.tangent, other) * other.value + self.value * _lift(other.tangent, self)
            return _result(self.value * other.value, tangent)
        other = _constant(other)
        return _result(self.value * other, _lift(self.tangent, other) * other)

    def __rmul__(self, other: Any) -> Tangent:
        other = _constant(other)
        return _result(other * self.value, other * _lift(self.tangent, other))

    def __truediv__(self, other: Any) -> Tangent:
        if isinstance(other, Tangent):
            tangent = _lift(self.tangent, other) / other.value + (-_lift(other.tangent, self) * self.value) * (
                1.0 / (other.value * other.value)
            )
            return _result(self.value / other.value, tangent)
        other = _constant(other)
        return _result(self.value / other, _lift(self.tangent, other) / other)

    def __rtruediv__(self, other: Any) -> Tangent:
        other = _constant(other)
        tangent = (-_lift(self.tangent, other) * other) * (1.0 / (self.value * self.value))
        return _result(other / self.value, tangent)

    def __pow__(self, exponent: Any) -> Tangent:
        if isinstance(exponent, bool) or not isinstance(exponent, int | np.integer):
            raise TypeError(f"a Tangent can be raised to an integer power only, got {exponent!r}")
        power = int(exponent)
        if power == 0:
            return _result(np.ones_like(self.value), np.zeros_like(self.tangent))
        slope = float(power) * (self.value if power == 2 else self.value ** (power - 1))
        return _result(self.value**power, self.tangent * slope)

    def __getitem__(self, index: Any) -> Tangent:
        where = index if isinstance(index, tuple) else (index,)
        return Tangent(self.value[where], self.tangent[(slice(None), *where)])

    def __len__(self) -> int:
        return len(self.value)


def _constant(other: Any) -> np.ndarray:
    """Return a constant operand as a float array, refusing what has no derivative rule here."""
    if isinstance(other, bool) or not isinstance(other, int | float | np.ndarray | np.number):
        raise TypeError(f"a Tangent cannot be combined with {type(other).__name__}")
    return np.asarray(other, dtype=float)


def _lift(tangent: np.ndarray, partner: Any) -> np.ndarray:
    """Give ``tangent`` the leading singleton axes its value needs to broadcast against ``partner``.

    The input axis comes first, so a value of fewer dimensions than its partner needs singleton
    axes between the input axis and its own, where numpy's broadcasting would otherwise put them
    in front of the input axis.
    """
    missing = np.ndim(partner.value if isinstance(partner, Tangent) else partner) - (tangent.ndim - 1)
    if missing <= 0:
        return tangent
    return tangent.reshape(tangent.shape[:1] + (1,) * missing + tangent.shape[1:])


def _result(value: np.ndarray, tangent: np.ndarray) -> Tangent:
    """Return the Tangent of ``value``, its tangent broadcast to the value's full shape."""
    value = np.asarray(value, dtype=float)
    return Tangent(value, np.broadcast_to(tangent, tangent.shape[:1] + value.shape))


def _as_tangent(item: Any, inputs: int) -> Tangent:
    if isinstance(item, Tangent):
        return item
    value = _constant(item)
    return Tangent(value, np.zeros((inputs, *value.shape)))


def sqrt(x: Tangent) -> Tangent:
    """Square root."""
    root = np.sqrt(x.value)
    return _result(root, x.tangent * (0.5 / root))


def tan(x: Tangent) -> Tangent:
    """Tangent of an angle in radians."""
    value = np.tan(x.value)
    return _result(value, x.tangent * (1.0 + value * value))


def radians(x: Tangent) -> Tangent:
    """Degrees to radians."""
    return _result(np.radians(x.value), x.tangent * (math.pi / 180.0))


def stack(items: Sequence[Any], axis: int = 0) -> Tangent:
    """Join values of one shape along a new axis, as :func:`numpy.stack`; constants have zero derivatives."""
    inputs = {item.tangent.shape[0] for item in items if isinstance(item, Tangent)}
    if len(inputs) != 1:
        raise TypeError("stack needs at least one Tangent, all with respect to the same inputs")
    (count,) = inputs
    tangents = [_as_tangent(item, count) for item in items]
    value = np.stack([t.value for t in tangents], axis=axis)
    tangent_axis = axis + 1 if axis >= 0 else axis
    return Tangent(value, np.stack([t.tangent for t in tangents], axis=tangent_axis))


FORWARD = SimpleNamespace(sqrt=sqrt, tan=tan, radians=radians, stack=stack)
"""The array module of :class:`Tangent` numbers, to pass as ``arrays=`` (see :func:`jacobian`)."""


def jacobian(function: Callable[[Tangent], Any], point: ArrayLike) -> Any:
    """Return the exact Jacobian of ``function`` at ``point``, by forward-mode propagation.

    Parameters
    ----------
    function : callable
        Takes a vector of ``n`` numbers (a :class:`Tangent`; index it for each number) and
        returns an array, or a dict of arrays, computed with :data:`FORWARD` and ordinary
        arithmetic.
    point : array_like, shape (n,)
        Where to differentiate.

    Returns
    -------
    numpy.ndarray or dict of numpy.ndarray
        For each output of shape ``S``, its derivatives of shape ``(*S, n)`` (the layout of
        ``jax.jacfwd``); an output that does not depend on the inputs gets zeros.
    """
    values = np.asarray(point, dtype=float)
    if values.ndim != 1:
        raise ValueError(f"point must be a vector, got shape {values.shape}")
    seed = Tangent(values, np.eye(len(values)))
    result = function(seed)

    def derivatives(output: Any) -> np.ndarray:
        output = _as_tangent(output, len(values))
        return np.moveaxis(np.array(output.tangent, dtype=float), 0, -1)

    if isinstance(result, dict):
        return {name: derivatives(output) for name, output in result.items()}
    return derivatives(result)
