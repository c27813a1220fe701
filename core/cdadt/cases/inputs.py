"""The aircraft numbers a sizing case must state, and the units the analysis reads them in.

These are the independent ``ac|...`` inputs of OpenConcept's B738 sizing analysis: everything
else (tail areas, wetted areas, MAC, OEW, MTOW) the analysis computes from them. The order is the
order the analysis declares them in, so that two runs of the same case build the same problem.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

__all__ = ["AIRCRAFT_INPUTS"]

AIRCRAFT_INPUTS: Mapping[str, str | None] = MappingProxyType(
    {
        "ac|aero|polar|e": None,
        "ac|aero|Mach_max": None,
        "ac|aero|Vstall_land": "kn",
        "ac|aero|airfoil_Cl_max": None,
        "ac|aero|takeoff_flap_deg": "deg",
        "ac|propulsion|engine|rating": "lbf",
        "ac|propulsion|num_engines": None,
        "ac|geom|wing|S_ref": "m**2",
        "ac|geom|wing|AR": None,
        "ac|geom|wing|c4sweep": "deg",
        "ac|geom|wing|taper": None,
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
"""Each independent aircraft input and the units a bare number in a case file is read in.

``None`` means dimensionless: such a value may not carry units. A dimensional value may be given
in any compatible units (``{ value = 1340, units = "ft**2" }``); :mod:`cdadt.adapter` checks the
compatibility before the analysis is set up, since only it may import OpenMDAO's unit tools.
"""
