"""The sizing-mission analysis: OpenConcept's full mission with reserve, closed on MTOW.

:class:`SizingMissionAnalysis` is OpenConcept's B738 sizing analysis (geometry estimates,
``JetTransportEmptyWeight``, the MTOW = OEW + payload + fuel closure and
``FullMissionWithReserve``) with the aircraft of :mod:`cdadt.adapter.mission.aircraft`, so its drag
comes from an installed loads model. How a case's mission profile is flown on it is :mod:`cdadt.adapter.solve.stages`.
"""

from __future__ import annotations

from collections.abc import Mapping

import openmdao.api as om
from openconcept.aerodynamics import CleanCLmax, FlapCLmax
from openconcept.geometry import CylinderSurfaceArea, WingMACTrapezoidal
from openconcept.mission import FullMissionWithReserve
from openconcept.stability import HStabVolumeCoefficientSizing, VStabVolumeCoefficientSizing
from openconcept.utilities import AddSubtractComp
from openconcept.weights import JetTransportEmptyWeight

from cdadt.adapter.mission.aircraft import aircraft_factory
from cdadt.adapter.mission.engine_surrogate import install_engine_deck
from cdadt.adapter.trim import TRIM_INPUTS, tail_settings
from cdadt.cases import Quantity, load_case
from cdadt.schema import AIRCRAFT_INPUTS, RESULTS, WING_AREA, WING_ASPECT_RATIO, WING_TAPER

__all__ = [
    "BLOCK_FUEL",
    "MTOW",
    "OEW",
    "TOFL",
    "TOTAL_FUEL",
    "SizingMissionAnalysis",
]

MTOW = RESULTS["mtow_kg"].variable
OEW = RESULTS["oew_kg"].variable
BLOCK_FUEL = RESULTS["block_fuel_kg"].variable
"""Fuel burned from brake release to the end of the descent."""
TOTAL_FUEL = RESULTS["total_fuel_kg"].variable
"""Fuel including the reserve climb, cruise, descent and loiter: what the MTOW closure carries."""
TOFL = RESULTS["tofl_m"].variable
"""Balanced field length (the continued-takeoff distance, equal to the aborted one when solved)."""

_EMPTY_WEIGHT_INPUTS = (
    "ac|num_passengers_max",
    "ac|num_flight_deck_crew",
    "ac|num_cabin_crew",
    "ac|cabin_pressure",
    "ac|aero|Mach_max",
    "ac|aero|Vstall_land",
    "ac|geom|wing|S_ref",
    "ac|geom|wing|AR",
    "ac|geom|wing|c4sweep",
    "ac|geom|wing|taper",
    "ac|geom|wing|toverc",
    "ac|geom|hstab|S_ref",
    "ac|geom|hstab|AR",
    "ac|geom|hstab|c4sweep",
    "ac|geom|hstab|c4_to_wing_c4",
    "ac|geom|vstab|S_ref",
    "ac|geom|vstab|AR",
    "ac|geom|vstab|c4sweep",
    "ac|geom|vstab|toverc",
    "ac|geom|vstab|c4_to_wing_c4",
    "ac|geom|fuselage|height",
    "ac|geom|fuselage|length",
    "ac|geom|fuselage|S_wet",
    "ac|geom|maingear|length",
    "ac|geom|maingear|num_wheels",
    "ac|geom|maingear|num_shock_struts",
    "ac|geom|nosegear|length",
    "ac|geom|nosegear|num_wheels",
    "ac|propulsion|engine|rating",
    "ac|propulsion|num_engines",
    "ac|weights|MTOW",
    "ac|weights|MLW",
)


class SizingMissionAnalysis(om.Group):
    """Geometry, empty weight, MTOW closure and the full mission with reserve, for one loads model.

    .. rubric:: Options

    num_nodes : int
        Points per mission phase (odd).
    loads_model : type[AerodynamicLoads]
        The configured loads model every phase's aircraft uses.
    workspace : object or None
        The store every phase shares. ``None`` (the default) makes the group create one with
        ``loads_model.new_workspace()`` at setup; a :class:`~cdadt.adapter.solve.study.Study` passes its own.
    aircraft : Mapping[str, Quantity] or None
        A value for every name of :data:`~cdadt.cases.AIRCRAFT_INPUTS`. Default: the B738 data
        of the shipped case.
    trim : TrimSettings or None
        A case's ``[trim]`` section: every phase is flown trimmed (:mod:`cdadt.adapter.trim`),
        with the CG as the input ``ac|trim|cg_mac`` (the forward one of a range) and its travel
        as ``ac|trim|cg_travel_mac``. Default ``None``: untrimmed.
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("num_nodes", default=11, types=int, desc="points per mission phase")
        self.options.declare("loads_model", desc="configured AerodynamicLoads subclass")
        self.options.declare("workspace", default=None, desc="store shared by every phase, or None to create one")
        self.options.declare("aircraft", default=None, desc="ac|... name -> Quantity; None for the B738 data")
        self.options.declare("trim", default=None, desc="the case's TrimSettings, or None to fly untrimmed")

    def setup(self) -> None:
        """Add the aircraft data, geometry, weights, CLmax, closure and mission."""
        install_engine_deck()  # before the CFM56 deck is trained: the shipped one, the same on every machine
        loads_model = self.options["loads_model"]
        workspace = self.options["workspace"]
        if workspace is None:
            workspace = loads_model.new_workspace()
        self.workspace = workspace
        aircraft: Mapping[str, Quantity] = self.options["aircraft"] or load_case().aircraft_inputs()

        data = self.add_subsystem("ac_vars", om.IndepVarComp(), promotes_outputs=["*"])
        for name in AIRCRAFT_INPUTS:
            data.add_output(name, val=aircraft[name].value, units=aircraft[name].units)
        tail = None
        if self.options["trim"] is not None:
            tail = tail_settings(self.options["trim"], aircraft)
            data.add_output(TRIM_INPUTS["cg"][0], val=self.options["trim"].cg)
            data.add_output(TRIM_INPUTS["cg_travel"][0], val=self.options["trim"].cg_travel)
        self._add_geometry()
        self._add_weights_and_lift()
        self.add_subsystem(
            "mission",
            FullMissionWithReserve(
                num_nodes=self.options["num_nodes"], aircraft_model=aircraft_factory(loads_model, workspace, tail)
            ),
            promotes_inputs=["ac|*"],
        )

    def _add_geometry(self) -> None:
        # Both tail moment arms are estimated as half the fuselage length.
        self.add_subsystem(
            "tail_lever_arm_estimate",
            AddSubtractComp(
                output_name="c4_to_wing_c4", input_names=["fuselage_length"], units="m", scaling_factors=[0.5]
            ),
            promotes_inputs=[("fuselage_length", "ac|geom|fuselage|length")],
        )
        self.connect(
            "tail_lever_arm_estimate.c4_to_wing_c4", ["ac|geom|hstab|c4_to_wing_c4", "ac|geom|vstab|c4_to_wing_c4"]
        )
        self.add_subsystem(
            "wing_MAC",
            WingMACTrapezoidal(),
            promotes_inputs=[
                ("S_ref", WING_AREA),
                ("AR", WING_ASPECT_RATIO),
                ("taper", WING_TAPER),
            ],
            promotes_outputs=[("MAC", "ac|geom|wing|MAC")],
        )
        self.add_subsystem(
            "vstab_area",
            VStabVolumeCoefficientSizing(),
            promotes_inputs=[WING_AREA, WING_ASPECT_RATIO, "ac|geom|vstab|c4_to_wing_c4"],
            promotes_outputs=["ac|geom|vstab|S_ref"],
        )
        self.add_subsystem(
            "hstab_area",
            HStabVolumeCoefficientSizing(),
            promotes_inputs=[WING_AREA, "ac|geom|wing|MAC", "ac|geom|hstab|c4_to_wing_c4"],
            promotes_outputs=["ac|geom|hstab|S_ref"],
        )
        for name, length, diameter, area in (
            ("nacelle_wetted_area", "ac|geom|nacelle|length", "ac|geom|nacelle|diameter", "ac|geom|nacelle|S_wet"),
            ("fuselage_wetted_area", "ac|geom|fuselage|length", "ac|geom|fuselage|height", "ac|geom|fuselage|S_wet"),
        ):
            self.add_subsystem(
                name,
                CylinderSurfaceArea(),
                promotes_inputs=[("L", length), ("D", diameter)],
                promotes_outputs=[("A", area)],
            )

    def _add_weights_and_lift(self) -> None:
        # MLW only feeds the landing-gear weight estimate, so 80% of MTOW is close enough.
        self.add_subsystem(
            "MLW_calc",
            AddSubtractComp(
                output_name="ac|weights|MLW", input_names=["ac|weights|MTOW"], units="kg", scaling_factors=[0.8]
            ),
            promotes_inputs=["ac|weights|MTOW"],
            promotes_outputs=["ac|weights|MLW"],
        )
        self.add_subsystem(
            "empty_weight",
            JetTransportEmptyWeight(),
            promotes_inputs=list(_EMPTY_WEIGHT_INPUTS),
            promotes_outputs=[("OEW", OEW)],
        )
        self.add_subsystem(
            "CL_max_cruise",
            CleanCLmax(),
            promotes_inputs=["ac|aero|airfoil_Cl_max", "ac|geom|wing|c4sweep"],
            promotes_outputs=[("CL_max_clean", "ac|aero|CLmax_cruise")],
        )
        self.add_subsystem(
            "CL_max_takeoff",
            FlapCLmax(),
            promotes_inputs=[
                ("flap_extension", "ac|aero|takeoff_flap_deg"),
                "ac|geom|wing|c4sweep",
                "ac|geom|wing|toverc",
                ("CL_max_clean", "ac|aero|CLmax_cruise"),
            ],
            promotes_outputs=[("CL_max_flap", "ac|aero|CLmax_TO")],
        )
        # The closure: MTOW is the empty weight plus payload plus all the fuel, reserves included.
        self.add_subsystem(
            "MTOW_calc",
            AddSubtractComp(output_name="MTOW", input_names=["OEW", "W_payload", "W_fuel"], units="kg", lower=1e-6),
            promotes_inputs=[("OEW", OEW), ("W_payload", "ac|weights|W_payload")],
            promotes_outputs=[("MTOW", MTOW)],
        )
        self.connect(TOTAL_FUEL, ["MTOW_calc.W_fuel", "empty_weight.ac|weights|W_fuel_max"])
        # Starting guesses that put the Newton solver within reach of the solution.
        self.set_input_defaults(MTOW, 50e3, units="kg")
        for fuel in ("MTOW_calc.W_fuel", "empty_weight.ac|weights|W_fuel_max"):
            self.set_input_defaults(fuel, 30e3, units="kg")
