"""The ``[trim]`` section of a case file: fly the mission trimmed, the tail balancing the wing's moment.

::

    [trim]
    cg = 0.25                   # CG, mean aerodynamic chords aft of the chord's leading edge
    # cg = [0.12, 0.32]         # or its [forward, aft] range
    tail_span_efficiency = 0.8  # Oswald efficiency of the tail's induced drag
    tail_efficiency = 0.9       # dynamic pressure at the tail over the freestream's
    downwash_gradient = 0.45    # d(epsilon)/d(alpha) at the tail; default: from the wing

The tail's area and arm are the aircraft's (``ac|geom|hstab|S_ref``, sized from its volume
coefficient, and ``ac|geom|hstab|c4_to_wing_c4``), its aspect ratio, quarter-chord sweep and taper
the aircraft data's ``ac|geom|hstab|AR``, ``c4sweep`` and ``taper``. A case without the section
flies untrimmed, exactly as before.

With a ``[forward, aft]`` range the mission is flown at the forward CG, where the tail's download,
and so the trim drag, the fuel and the tail's lift, is largest; the static margin is the aft CG's,
where it is smallest. The input :data:`CG_INPUT` is the forward CG: made a design variable, it
moves the whole range (the wing moving along the fuselage), its travel fixed.

Standard library only, like the rest of :mod:`cdadt.cases`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from cdadt.cases.errors import CaseError

__all__ = ["CG_INPUT", "CG_RANGE", "CG_TRAVEL_INPUT", "TrimSettings", "parse_trim"]

CG_INPUT = "ac|trim|cg_mac"
"""The CG's input in a trimmed analysis, mean aerodynamic chords aft of the chord's leading edge.

A design variable of an ``[optimize]`` section when the case has a ``[trim]`` section.
"""

CG_TRAVEL_INPUT = "ac|trim|cg_travel_mac"
"""The aft CG less the forward one (:data:`CG_INPUT`), mean aerodynamic chords; 0 for one CG."""

CG_RANGE = (-1.0, 2.0)
"""The open interval a CG (``trim.cg``, or a band of :data:`CG_INPUT`) must lie in."""


@dataclass(frozen=True)
class TrimSettings:
    """A validated ``[trim]`` section.

    Attributes
    ----------
    cg : float
        CG in mean aerodynamic chords aft of the chord's leading edge, in ``(-1, 2)``; the
        forward limit when the section gives a range.
    tail_span_efficiency : float
        Oswald efficiency of the tail's induced drag, in ``(0, 1.2]``. Default 0.8.
    tail_efficiency : float
        Dynamic-pressure ratio at the tail, in ``(0, 1.2]``. Default 0.9.
    downwash_gradient : float or None
        The tail's downwash gradient, in ``[0, 1)``; ``None`` computes it from the wing.
    cg_aft : float or None
        The aft limit of a ``[forward, aft]`` range, not forward of ``cg``; ``None`` for one CG.
    """

    cg: float
    tail_span_efficiency: float = 0.8
    tail_efficiency: float = 0.9
    downwash_gradient: float | None = None
    cg_aft: float | None = None

    @property
    def cg_travel(self) -> float:
        """The aft limit less the forward one, mean aerodynamic chords (0 for one CG)."""
        return 0.0 if self.cg_aft is None else self.cg_aft - self.cg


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
        a finite number in its range, a CG range that is not ``[forward, aft]``.
    """
    if not isinstance(table, Mapping):
        raise CaseError(f"trim must be a table, got {table!r}")
    unknown = [key for key in table if key not in _BOUNDS]
    if unknown:
        raise CaseError(f"unknown key 'trim.{unknown[0]}'; allowed here: {', '.join(_BOUNDS)}")
    if "cg" not in table:
        raise CaseError("trim.cg is required: the CG in mean aerodynamic chords aft of the chord's leading edge")
    values: dict[str, Any] = {key: _bounded(key, value) for key, value in table.items() if key != "cg"}
    return TrimSettings(**values, **_cg_range(table["cg"]))


def _cg_range(value: Any) -> dict[str, float]:
    """Return ``cg`` (and ``cg_aft`` for a ``[forward, aft]`` range) of ``trim.cg``."""
    if not isinstance(value, list | tuple):
        return {"cg": _bounded("cg", value)}
    if len(value) != 2:
        raise CaseError(f"trim.cg must be one CG or its [forward, aft] range, got a list of {len(value)}: {value!r}")
    forward, aft = (_bounded("cg", limit) for limit in value)
    if forward > aft:
        raise CaseError(f"trim.cg's range must be [forward, aft], forward first, got {list(value)!r}")
    return {"cg": forward, "cg_aft": aft}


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
