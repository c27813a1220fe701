"""What a flown mission handed its loads model: the condition, zero-lift drag and wing of every node.

Read from the problem's :class:`~cdadt.adapter.mission.component.AerodynamicLoadsComp` instances, one per
phase, takeoff phases included, so a check (``cdadt check --case``, ``cdadt run --check``) can
evaluate the model exactly where the mission flew it. The Mach number and dynamic pressure are
taken as the component hands them to the model (their magnitudes).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.utils.units import convert_units

from cdadt.adapter.mission.component import AerodynamicLoadsComp
from cdadt.cases import Case
from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.schema import DYNAMIC_PRESSURE, NODE_INPUTS, WING_INPUTS

__all__ = ["FlownConditions", "FlownPhase", "flown_conditions", "wing_corners"]

_WING_NUMBERS = {  # aircraft input -> (TrapezoidalPlanform field, the units it is stated in)
    WING_INPUTS["area"][0]: ("area", "m**2"),
    WING_INPUTS["AR"][0]: ("aspect_ratio", None),
    WING_INPUTS["sweep"][0]: ("sweep", "deg"),
    WING_INPUTS["taper"][0]: ("taper", None),
}


@dataclass(frozen=True)
class FlownPhase:
    """One phase as its loads model saw it.

    Attributes
    ----------
    name : str
        The phase (``v0v1``, ``rotate``, ``climb``, ...).
    condition : FlightCondition
        Every node's CL, Mach, altitude (m) and dynamic pressure (Pa).
    zero_lift_drag : numpy.ndarray
        Every node's CD0 (the takeoff phases' with flaps and gear).
    """

    name: str
    condition: FlightCondition
    zero_lift_drag: np.ndarray


@dataclass(frozen=True)
class FlownConditions:
    """The wing, span efficiency and phases of a flown mission."""

    planform: TrapezoidalPlanform
    span_efficiency: float
    phases: tuple[FlownPhase, ...]

    def every_node(self) -> tuple[FlightCondition, np.ndarray]:
        """Return every phase's nodes as one condition, and their zero-lift drags."""
        names = FlightCondition.NAMES
        joined = {name: np.concatenate([phase.condition.as_dict()[name] for phase in self.phases]) for name in names}
        return FlightCondition(**joined), np.concatenate([phase.zero_lift_drag for phase in self.phases])


def _value(problem: om.Problem, name: str, units: str | None) -> np.ndarray:
    return np.atleast_1d(np.array(problem.get_val(name, units=units), dtype=float))


def flown_conditions(problem: om.Problem) -> FlownConditions:
    """Return what every loads component of ``problem`` (a run study's) was last handed.

    Raises
    ------
    ValueError
        If the problem has no :class:`AerodynamicLoadsComp`.
    """
    components = list(problem.model.system_iter(recurse=True, typ=AerodynamicLoadsComp))
    if not components:
        raise ValueError("the problem has no AerodynamicLoadsComp: nothing was flown with a loads model")
    phases = []
    for component in components:
        path = component.pathname
        parts = path.split(".")
        name = parts[1] if parts[0] == "mission" and len(parts) > 2 else path
        node = {key: _value(problem, f"{path}.{variable}", units) for key, (variable, units) in NODE_INPUTS.items()}
        q = np.abs(_value(problem, f"{path}.{DYNAMIC_PRESSURE}", "Pa"))
        condition = FlightCondition(
            CL=node["CL"], mach=np.abs(node["mach"]), altitude=node["altitude"], dynamic_pressure=q
        )
        phases.append(FlownPhase(name, condition, node["CD0"]))
    first = components[0].pathname
    wing = {
        key: float(_value(problem, f"{first}.{variable}", units)[0]) for key, (variable, units) in WING_INPUTS.items()
    }
    planform = TrapezoidalPlanform(wing["area"], wing["AR"], wing["sweep"], wing["taper"])
    return FlownConditions(planform, wing["e"], tuple(phases))


def _band_range(band: Any) -> tuple[float, float] | None:
    """Return the lowest and highest value a design band or sweep band spans."""
    if getattr(band, "values", None) is not None:
        return min(band.values), max(band.values)
    if band.lower is None or band.upper is None:
        return None
    return float(band.lower), float(band.upper)


def wing_corners(case: Case, planform: TrapezoidalPlanform) -> tuple[tuple[str, TrapezoidalPlanform], ...]:
    """Return the corners of the case's ``[optimize]`` design and ``[sweep]`` bands over the wing numbers.

    Each section's banded wing numbers (area, aspect ratio, quarter-chord sweep, taper) at every
    combination of their lowest and highest value, the other numbers those of ``planform``;
    ``(label, planform)`` pairs, a corner two sections share given once. Bands of other inputs
    move the mission, not the wing, and are not corners.
    """
    sections: list[tuple[str, Mapping[str, Any]]] = []
    if case.optimize is not None:
        sections.append(("[optimize]", case.optimize.design))
    if case.sweep is not None:
        sections.append(("[sweep]", {band.name: band for band in case.sweep.bands}))
    numbers = dict(zip(("area", "aspect_ratio", "sweep", "taper"), planform.key, strict=True))
    corners: dict[tuple[float, ...], tuple[str, TrapezoidalPlanform]] = {}
    for section, bands in sections:
        ranges = {}
        for name, band in bands.items():
            if name not in _WING_NUMBERS or _band_range(band) is None:
                continue
            field, units = _WING_NUMBERS[name]
            low, high = _band_range(band)  # type: ignore[misc]
            given = getattr(band, "units", None)
            if units is not None and given is not None and given != units:
                low, high = (float(convert_units(value, given, units)) for value in (low, high))
            ranges[field] = (low, high)
        for values in itertools.product(*ranges.values()):
            corner = TrapezoidalPlanform(**{**numbers, **dict(zip(ranges, values, strict=True))})
            label = (
                f"{section} corner (S {corner.area:.4g} m^2, AR {corner.aspect_ratio:.4g}, "
                f"sweep {corner.sweep:.4g} deg, taper {corner.taper:.4g})"
            )
            corners.setdefault(corner.key, (label, corner))
    return tuple(corners.values())
