"""The names cdadt shares with OpenConcept and with its users, each stated once.

Plain Python, importing nothing but the standard library: the case files (:mod:`cdadt.cases`),
the adapter (:mod:`cdadt.adapter`) and the conformance suite (:mod:`cdadt.conformance`) all read
their tables from here, whatever each of them may import.

- :data:`AIRCRAFT_INPUTS`: every independent aircraft input of the sizing analysis and the units
  a case states it in; :data:`WING_AREA` and its neighbours name the wing's.
- :data:`LOADS_INPUTS`: each name of the models API's ``drag_gradients`` (``"area"``), the
  OpenConcept variable the loads component reads it from (``"ac|geom|wing|S_ref"``), its units,
  and the :class:`~cdadt.models.TrapezoidalPlanform` field it is, if it is one.
- :data:`RESULTS`: each number of a sizing result, by its JSON key (``"mtow_kg"``, also the
  attribute of :class:`~cdadt.adapter.StudyResult`): the problem variable it is read from, its
  units and what ``cdadt run`` calls it.
- :data:`OBJECTIVES`: what an optimization can minimize, by the name a case gives it, and the
  result it is.
- :data:`PROFILE`: the per-node quantities of a flown mission profile.

Examples
--------
>>> from cdadt.schema import LOADS_INPUTS, objective_result
>>> LOADS_INPUTS["area"].variable, LOADS_INPUTS["area"].units, LOADS_INPUTS["area"].planform_field
('ac|geom|wing|S_ref', 'm**2', 'area')
>>> objective_result("block_fuel").key, objective_result("block_fuel").units
('block_fuel_kg', 'kg')
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = [
    "AIRCRAFT_INPUTS",
    "DYNAMIC_PRESSURE",
    "LOADS_INPUTS",
    "NODE_INPUTS",
    "OBJECTIVES",
    "PLANFORM_FIELDS",
    "PROFILE",
    "RESULTS",
    "RESULT_KEYS",
    "SPAN_EFFICIENCY",
    "SPAN_KEY",
    "WING_AREA",
    "WING_ASPECT_RATIO",
    "WING_INPUTS",
    "WING_SWEEP",
    "WING_TAPER",
    "LoadsInput",
    "Result",
    "Variable",
    "objective_result",
    "planform_numbers",
]

WING_AREA = "ac|geom|wing|S_ref"
"""The wing's reference area."""
WING_ASPECT_RATIO = "ac|geom|wing|AR"
"""The wing's aspect ratio."""
WING_SWEEP = "ac|geom|wing|c4sweep"
"""The wing's quarter-chord sweep."""
WING_TAPER = "ac|geom|wing|taper"
"""The wing's taper ratio."""
SPAN_EFFICIENCY = "ac|aero|polar|e"
"""The span efficiency OpenConcept's drag polar reads (and a loads model may)."""

AIRCRAFT_INPUTS: Mapping[str, str | None] = MappingProxyType(
    {
        SPAN_EFFICIENCY: None,
        "ac|aero|Mach_max": None,
        "ac|aero|Vstall_land": "kn",
        "ac|aero|airfoil_Cl_max": None,
        "ac|aero|takeoff_flap_deg": "deg",
        "ac|propulsion|engine|rating": "lbf",
        "ac|propulsion|num_engines": None,
        WING_AREA: "m**2",
        WING_ASPECT_RATIO: None,
        WING_SWEEP: "deg",
        WING_TAPER: None,
        "ac|geom|wing|toverc": None,
        "ac|geom|hstab|AR": None,
        "ac|geom|hstab|c4sweep": "deg",
        "ac|geom|hstab|taper": None,
        "ac|geom|hstab|toverc": None,
        "ac|geom|vstab|AR": None,
        "ac|geom|vstab|c4sweep": "deg",
        "ac|geom|vstab|taper": None,
        "ac|geom|vstab|toverc": None,
        "ac|geom|fuselage|length": "m",
        "ac|geom|fuselage|height": "m",
        "ac|geom|nacelle|length": "m",
        "ac|geom|nacelle|diameter": "m",
        "ac|geom|maingear|length": "m",
        "ac|geom|maingear|num_wheels": None,
        "ac|geom|maingear|num_shock_struts": None,
        "ac|geom|nosegear|length": "m",
        "ac|geom|nosegear|num_wheels": None,
        "ac|weights|W_payload": "kg",
        "ac|num_passengers_max": None,
        "ac|num_flight_deck_crew": None,
        "ac|num_cabin_crew": None,
        "ac|cabin_pressure": "psi",
    }
)
"""Each independent aircraft input of the sizing analysis and the units a bare number is read in.

These are the independent ``ac|...`` inputs of OpenConcept's B738 sizing analysis: everything
else (tail areas, wetted areas, MAC, OEW, MTOW) the analysis computes from them. The order is
the order the analysis declares them in, so that two runs of the same case build the same
problem. ``None`` means dimensionless: such a value may not carry units. A dimensional value may
be given in any compatible units (``{ value = 1340, units = "ft**2" }``); :mod:`cdadt.adapter`
checks the compatibility, since only it may import OpenMDAO's unit tools.
"""


@dataclass(frozen=True)
class Variable:
    """A variable of the mission problem and the units it is read in (``None``: dimensionless)."""

    variable: str
    units: str | None


@dataclass(frozen=True)
class LoadsInput:
    """One input of a loads model, by its models-API name, as the mission wires it.

    Attributes
    ----------
    name : str
        The name ``drag_gradients`` and ``DRAG_DEPENDS_ON`` use (``"area"``).
    variable : str
        The OpenConcept variable the loads component reads (``"ac|geom|wing|S_ref"``).
    units : str or None
        The units the gradient is stated per (square metres, degrees, metres).
    per_node : bool
        One value per mission node (the flight condition, CD0), or one for the mission (the wing).
    planform_field : str or None
        The :class:`~cdadt.models.TrapezoidalPlanform` argument it is, if it is one.
    """

    name: str
    variable: str
    units: str | None
    per_node: bool
    planform_field: str | None = None


LOADS_INPUTS: Mapping[str, LoadsInput] = MappingProxyType(
    {
        entry.name: entry
        for entry in (
            LoadsInput("CL", "fltcond|CL", None, per_node=True),
            LoadsInput("CD0", "CD0", None, per_node=True),
            LoadsInput("mach", "fltcond|M", None, per_node=True),
            LoadsInput("altitude", "fltcond|h", "m", per_node=True),
            LoadsInput("area", WING_AREA, "m**2", per_node=False, planform_field="area"),
            LoadsInput("AR", WING_ASPECT_RATIO, None, per_node=False, planform_field="aspect_ratio"),
            LoadsInput("sweep", WING_SWEEP, "deg", per_node=False, planform_field="sweep"),
            LoadsInput("taper", WING_TAPER, None, per_node=False, planform_field="taper"),
            LoadsInput("e", SPAN_EFFICIENCY, None, per_node=False),
        )
    }
)
"""Every name a loads model can depend on (its gradients' and its envelope's), as the mission wires it."""

NODE_INPUTS: Mapping[str, tuple[str, str | None]] = MappingProxyType(
    {name: (entry.variable, entry.units) for name, entry in LOADS_INPUTS.items() if entry.per_node}
)
"""Gradient name -> (input, units) for the inputs given at every node."""

WING_INPUTS: Mapping[str, tuple[str, str | None]] = MappingProxyType(
    {name: (entry.variable, entry.units) for name, entry in LOADS_INPUTS.items() if not entry.per_node}
)
"""Gradient name -> (input, units) for the scalar wing and polar inputs."""

PLANFORM_FIELDS: Mapping[str, str] = MappingProxyType(
    {name: entry.planform_field for name, entry in LOADS_INPUTS.items() if entry.planform_field is not None}
)
"""Gradient name -> the :class:`~cdadt.models.TrapezoidalPlanform` argument it is."""

DYNAMIC_PRESSURE = "fltcond|q"
"""The dynamic pressure the drag force is computed with (no gradient name: CD cannot depend on it)."""


def planform_numbers(planform: object) -> dict[str, float]:
    """Return the planform's numbers by gradient name (``area``, ``AR``, ``sweep``, ``taper``).

    ``planform`` is anything with the :class:`~cdadt.models.TrapezoidalPlanform` attributes.
    """
    return {name: float(getattr(planform, field)) for name, field in PLANFORM_FIELDS.items()}


@dataclass(frozen=True)
class Result:
    """One number of a sizing result.

    Attributes
    ----------
    key : str
        Its JSON key in ``cdadt run --json``, and the :class:`~cdadt.adapter.StudyResult`
        attribute holding it.
    variable : str
        The problem variable it is read from.
    units : str
        The units it is reported in (the key's suffix).
    label : str
        What ``cdadt run`` prints it as.
    """

    key: str
    variable: str
    units: str
    label: str


RESULTS: Mapping[str, Result] = MappingProxyType(
    {
        entry.key: entry
        for entry in (
            Result("mtow_kg", "ac|weights|MTOW", "kg", "MTOW"),
            Result("oew_kg", "ac|weights|OEW", "kg", "OEW"),
            # From brake release to the end of the descent.
            Result("block_fuel_kg", "mission.descent.fuel_burn_integ.fuel_burn_final", "kg", "block fuel"),
            # With the reserve climb, cruise, descent and loiter: what the MTOW closure carries.
            Result("total_fuel_kg", "mission.loiter.fuel_burn_integ.fuel_burn_final", "kg", "total fuel with reserves"),
            # The continued-takeoff distance, equal to the aborted one when solved.
            Result("tofl_m", "mission.bfl.distance_continue", "m", "takeoff field length"),
        )
    }
)
"""The numbers of a sizing result, by JSON key, in the order ``cdadt run`` prints them."""

RESULT_KEYS: tuple[str, ...] = tuple(RESULTS)
"""The JSON keys of :data:`RESULTS`: the numbers that are results only when the mission converged."""

SPAN_KEY = "span_m"
"""The wing span's key where a result reports it beside :data:`RESULTS` (a sweep's record)."""

OBJECTIVES: Mapping[str, str] = MappingProxyType(
    {"block_fuel": "block_fuel_kg", "total_fuel": "total_fuel_kg", "mtow": "mtow_kg", "oew": "oew_kg"}
)
"""What an optimization can minimize: the case's name for it -> its key in :data:`RESULTS`."""


def objective_result(name: str) -> Result:
    """Return the :class:`Result` an objective of a case's ``[optimize]`` section names."""
    return RESULTS[OBJECTIVES[name]]


PROFILE: Mapping[str, Variable] = MappingProxyType(
    {
        "range_nmi": Variable("range", "nmi"),
        "altitude_ft": Variable("fltcond|h", "ft"),
        "mach": Variable("fltcond|M", None),
        "CL": Variable("fltcond|CL", None),
        "drag_N": Variable("drag", "N"),
    }
)
"""The per-node quantities of a flown profile, by key, as each mission phase names them."""
