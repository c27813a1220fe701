"""The ``[trim]`` section of a case file: fly the mission trimmed, the tail balancing the wing's moment.

::

    [trim]
    cg = 0.25                   # CG, mean aerodynamic chords aft of the chord's leading edge
    tail_span_efficiency = 0.8  # Oswald efficiency of the tail's induced drag
    tail_efficiency = 0.9       # dynamic pressure at the tail over the freestream's
    downwash_gradient = 0.45    # d(epsilon)/d(alpha) at the tail; default: from the wing

The tail's area and arm are the aircraft's (``ac|geom|hstab|S_ref``, sized from its volume
coefficient, and ``ac|geom|hstab|c4_to_wing_c4``), its aspect ratio, quarter-chord sweep and taper
the aircraft data's ``ac|geom|hstab|AR``, ``c4sweep`` and ``taper``. A case without the section
flies untrimmed, exactly as before. Standard library only, like the rest of :mod:`cdadt.cases`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from cdadt.cases.errors import CaseError

__all__ = ["CG_INPUT", "CG_RANGE", "TrimSettings", "parse_trim"]

CG_INPUT = "ac|trim|cg_mac"
"""The CG's input in a trimmed analysis, mean aerodynamic chords aft of the chord's leading edge.

A design variable of an ``[optimize]`` section when the case has a ``[trim]`` section.
"""

CG_RANGE = (-1.0, 2.0)
"""The open interval a CG (``trim.cg``, or a band of :data:`CG_INPUT`) must lie in."""


@dataclass(frozen=True)
class TrimSettings:
    """A validated ``[trim]`` section.

    Attributes
    ----------
    cg : float
        CG in mean aerodynamic chords aft of the chord's leading edge, in ``(-1, 2)``.
    tail_span_efficiency : float
        Oswald efficiency of the tail's induced drag, in ``(0, 1.2]``. Default 0.8.
    tail_efficiency : float
        Dynamic-pressure ratio at the tail, in ``(0, 1.2]``. Default 0.9.
    downwash_gradient : float or None
        The tail's downwash gradient, in ``[0, 1)``; ``None`` computes it from the wing.
    """

    cg: float
    tail_span_efficiency: float = 0.8
    tail_efficiency: float = 0.9
    downwash_gradient: float | None = None


_BOUNDS = {
    "cg": (*CG_RANGE, False, False),
    "tail_span_efficiency": (0.0, 1.2, False, True),
    "tail_efficiency": (0.0, 1.2, False, True),
    "downwash_gradient": (0.0, 1.0, True, False),
}


def parse_trim(table: Any) -> TrimSettings:
    """Validate a raw ``[trim]`` table.

    Raises
    ------
    CaseError
        Naming the key and what is allowed: an unknown key, a missing ``cg``, a value that is not
        a finite number in its range.
    """
    if not isinstance(table, Mapping):
        raise CaseError(f"trim must be a table, got {table!r}")
    unknown = [key for key in table if key not in _BOUNDS]
    if unknown:
        raise CaseError(f"unknown key 'trim.{unknown[0]}'; allowed here: {', '.join(_BOUNDS)}")
    if "cg" not in table:
        raise CaseError("trim.cg is required: the CG in mean aerodynamic chords aft of the chord's leading edge")
    values = {key: _bounded(key, value) for key, value in table.items()}
    return TrimSettings(**values)


def _bounded(key: str, value: Any) -> float:
    low, high, low_closed, high_closed = _BOUNDS[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CaseError(f"trim.{key} must be a finite number, got {value!r}")
    number = float(value)
    above = number >= low if low_closed else number > low
    below = number <= high if high_closed else number < high
    if not (above and below):
        interval = f"{'[' if low_closed else '('}{low:g}, {high:g}{']' if high_closed else ')'}"
        raise CaseError(f"trim.{key} must lie in {interval}, got {number!r}")
    return number
