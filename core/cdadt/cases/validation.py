"""Validation of case sections: keys, numbers and units, every refusal a :class:`CaseError` naming the key.

Each section of a case (the aircraft, the mission, ``[optimize]``, ``[sweep]``, a band) reads its
raw TOML through these functions, so that one kind of mistake gets one message wherever it is
made: ``unknown key 'mission.rnage_nmi'; allowed here: ...``, ``solver.maxiter must be an
integer from 1 to 1000, got 0``.

Units. :mod:`cdadt.cases` imports the standard library only, so whether a unit string exists and
fits a quantity is decided by a :class:`UnitTools` the caller hands in (:mod:`cdadt.adapter`
hands in OpenMDAO's unit tools). What is checked, and what the messages say, is stated here once:
:func:`check_units` for one unit string, :func:`check_case_units` for a case's aircraft values,
:func:`check_band` for a band of an aircraft input (units and physical range).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Protocol

from cdadt.cases.errors import CaseError
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.limits import AIRCRAFT_LIMITS

if TYPE_CHECKING:
    from cdadt.cases.case import Case

__all__ = [
    "UnitTools",
    "check_band",
    "check_case_units",
    "check_in_range",
    "check_keys",
    "check_units",
    "integer",
    "number",
    "positive",
    "require_table",
    "string",
    "unit_string",
]


def check_keys(where: str, table: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    """Refuse the first key of ``table`` not in ``allowed``, naming it dotted (``where.key``)."""
    for key in table:
        if key not in allowed:
            dotted = f"{where}.{key}" if where else key
            raise CaseError(f"unknown key {dotted!r}; allowed here: {', '.join(allowed)}")


def require_table(key: str, value: Any) -> Mapping[str, Any]:
    """Return ``value`` if it is a table; refuse it by ``key`` otherwise."""
    if not isinstance(value, Mapping):
        raise CaseError(f"{key} must be a table, got {_shown(value)}")
    return value


def string(key: str, value: Any) -> str:
    """Return ``value`` if it is a string."""
    if not isinstance(value, str):
        raise CaseError(f"{key} must be a string, got {_shown(value)}")
    return value


def number(key: str, value: Any) -> float:
    """Return ``value`` as a float if it is a finite number (a bool is not a number)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CaseError(f"{key} must be a number, got {_shown(value)}")
    try:
        converted = float(value)
    except OverflowError:  # an integer beyond a float's range
        raise CaseError(f"{key} must be finite, got an integer of {len(str(abs(value)))} digits") from None
    if not math.isfinite(converted):
        raise CaseError(f"{key} must be finite, got {converted!r}")
    return converted


def positive(key: str, value: Any) -> float:
    """Return ``value`` if it is a finite number above zero."""
    converted = number(key, value)
    if converted <= 0.0:
        raise CaseError(f"{key} must be positive, got {converted!r}")
    return converted


def integer(key: str, value: Any, *, minimum: int = 1, maximum: int | None = None, why: str = "") -> int:
    """Return ``value`` if it is an integer from ``minimum`` to ``maximum`` (a float or bool is not).

    ``why`` ends the message (a reason for the upper limit, say).
    """
    whole = isinstance(value, int) and not isinstance(value, bool)
    if whole and value >= minimum and (maximum is None or value <= maximum):
        return value
    if maximum is not None:
        allowed = f"an integer from {minimum} to {maximum}"
    elif minimum == 1:
        allowed = "a positive integer"
    elif minimum == 0:
        allowed = "a non-negative integer"
    else:
        allowed = f"an integer of at least {minimum}"
    raise CaseError(f"{key} must be {allowed}, got {_shown(value)}{f' ({why})' if why else ''}")


def unit_string(key: str, value: Any) -> str | None:
    """Return ``value`` if it is ``None`` or a non-empty string (whether it names a unit: :func:`check_units`)."""
    if value is None:
        return None
    if not isinstance(value, str) or not value.strip():
        raise CaseError(f"{key} must be a non-empty unit string, got {_shown(value)}")
    return value


class UnitTools(Protocol):
    """What :func:`check_units` needs to know about units; :mod:`cdadt.adapter` gives OpenMDAO's."""

    name: str
    """Whose unit names these are, for the message about an unknown one (``"OpenMDAO"``)."""

    def valid(self, units: str) -> bool:
        """Whether ``units`` names a unit."""

    def compatible(self, units: str, expected: str) -> bool:
        """Whether a value in ``units`` can be converted to ``expected``."""

    def convert(self, value: float, units: str, expected: str) -> float:
        """Return ``value`` in ``units`` converted to ``expected``."""


def check_units(key: str, units: str | None, expected: str | None, tools: UnitTools) -> None:
    """Refuse ``units`` for a quantity whose analysis units are ``expected`` (``None``: dimensionless).

    ``units`` ``None`` means the quantity's own units, always allowed.
    """
    if units is None or units == expected:
        return
    if expected is None:
        raise CaseError(f"{key} is dimensionless and takes no units, got {units!r}")
    if not tools.valid(units):
        raise CaseError(f"{key}: {units!r} is not a unit {tools.name} knows")
    if not tools.compatible(units, expected):
        raise CaseError(f"{key}: {units!r} cannot be converted to {expected!r}")


def check_in_range(key: str, name: str, value: float, units: str | None, tools: UnitTools | None) -> None:
    """Refuse ``value`` (in ``units``) of aircraft input ``name`` outside its physical range."""
    expected = AIRCRAFT_INPUTS[name]
    converted = value
    if units is not None and units != expected:
        if tools is None:
            return  # checked by the caller who has unit tools, after converting
        converted = float(tools.convert(value, units, expected))  # type: ignore[arg-type]
    problem = AIRCRAFT_LIMITS[name].problem(key, converted, expected)
    if problem:
        raise CaseError(problem if units is None or units == expected else f"{problem}, from {value!r} {units}")


def check_band(key: str, name: str, values: tuple[float, ...], units: str | None, tools: UnitTools | None) -> None:
    """Refuse a band of aircraft input ``name``: units that do not fit, a value outside its physical range.

    ``values`` are the band's bounds (or its explicit values), in ``units`` (``None``: the
    input's analysis units). Without ``tools`` only values in the analysis units are checked;
    the caller with unit tools checks the rest.
    """
    expected = AIRCRAFT_INPUTS[name]
    if tools is not None:
        check_units(f"{key}.units" if units is not None else key, units, expected, tools)
    elif units is not None and expected is None:
        raise CaseError(f"{key}.units: {name} is dimensionless and takes no units, got {units!r}")
    for value in values:
        # An optimizer evaluates the bounds themselves; a sweep flies them.
        check_in_range(key, name, value, units, tools)


def check_case_units(case: Case, tools: UnitTools) -> None:
    """Refuse the first aircraft value of ``case`` whose units do not fit or whose converted value is impossible.

    A value in the analysis's units was held to its physical range when the case was read; one
    in other units is converted here and held to the same range.
    """
    for section, quantities in (("aircraft", case.aircraft), ("overrides", case.overrides)):
        for name, quantity in quantities.items():
            key = f"{case.source}: {section}.{name}"
            check_units(key, quantity.units, AIRCRAFT_INPUTS[name], tools)
            check_in_range(key, name, quantity.value, quantity.units, tools)


def _shown(value: Any) -> str:
    """``repr(value)``, cut short: a refused value may be a 5,000-element list or a huge table."""
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:60]}... ({type(value).__name__} of {len(text)} characters)"
