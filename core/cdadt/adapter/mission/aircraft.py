"""The aircraft OpenConcept's mission flies: the B738 sizing aircraft with drag from a loads model.

Everything except the drag is OpenConcept's B738_sizing aircraft: the CFM56 rubberized
turbofan surrogate, the engine-out bookkeeping of the takeoff phases, the
``ParasiteDragCoefficient_JetTransport`` zero-lift buildup (takeoff configuration on the ground
phases), the fuel-burn integral and the weight. Where that example adds a ``PolarDrag``, this
model adds :class:`~cdadt.adapter.mission.component.AerodynamicLoadsComp` with the installed model,
or, in a trimmed mission, :class:`~cdadt.adapter.trim.TrimmedLoadsComp`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import openmdao.api as om
from openconcept.aerodynamics import ParasiteDragCoefficient_JetTransport
from openconcept.propulsion import RubberizedTurbofan
from openconcept.utilities import AddSubtractComp, ElementMultiplyDivideComp, Integrator

from cdadt.adapter.mission.component import AerodynamicLoadsComp
from cdadt.adapter.trim import TRIM_INPUTS, TailSettings, TrimmedLoadsComp
from cdadt.models import AerodynamicLoads
from cdadt.schema import DYNAMIC_PRESSURE, LOADS_INPUTS

__all__ = ["TAKEOFF_PHASES", "JetTransportAircraft", "aircraft_factory"]

TAKEOFF_PHASES = ("v0v1", "v1v0", "v1vr", "rotate")
"""The phases flown with flaps and gear down: the zero-lift drag uses the takeoff configuration."""

_ZERO_LIFT_DRAG_INPUTS = (
    "fltcond|Utrue",
    "fltcond|rho",
    "fltcond|T",
    "ac|geom|fuselage|length",
    "ac|geom|fuselage|height",
    "ac|geom|fuselage|S_wet",
    "ac|geom|hstab|S_ref",
    "ac|geom|hstab|AR",
    "ac|geom|hstab|taper",
    "ac|geom|hstab|toverc",
    "ac|geom|vstab|S_ref",
    "ac|geom|vstab|AR",
    "ac|geom|vstab|taper",
    "ac|geom|vstab|toverc",
    "ac|geom|wing|S_ref",
    "ac|geom|wing|AR",
    "ac|geom|wing|taper",
    "ac|geom|wing|toverc",
    "ac|geom|nacelle|length",
    "ac|geom|nacelle|S_wet",
    "ac|propulsion|num_engines",
)
# The flap increment of the takeoff configuration reads these two as well.
_TAKEOFF_ONLY_INPUTS = ("ac|aero|takeoff_flap_deg", "ac|geom|wing|c4sweep")

# Every loads input but CD0, which the zero-lift drag buildup computes in the phase.
_LOADS_INPUTS = (
    DYNAMIC_PRESSURE,
    *(entry.variable for entry in LOADS_INPUTS.values() if entry.name != "CD0"),
)


class JetTransportAircraft(om.Group):
    """OpenConcept's B738 sizing aircraft, its drag computed by an installed loads model.

    .. rubric:: Options

    num_nodes : int
        Points in the phase.
    flight_phase : str
        The phase this instance flies; OpenConcept's mission sets it.
    loads_model : type[AerodynamicLoads]
        The configured loads model class.
    workspace : object or None
        The study's store, shared by every phase (see :func:`aircraft_factory`).
    trim : TailSettings or None
        The tail of a trimmed mission; ``None`` (default) flies untrimmed.
    """

    def initialize(self) -> None:
        """Declare OpenConcept's two aircraft options and the loads model's two."""
        self.options.declare("num_nodes", default=1, types=int, desc="points in the phase")
        self.options.declare("flight_phase", default=None, types=str, desc="the mission phase flown")
        self.options.declare("loads_model", desc="configured AerodynamicLoads subclass")
        self.options.declare("workspace", default=None, desc="the study's model.new_workspace() store")
        self.options.declare("trim", default=None, types=(TailSettings, type(None)), desc="the tail, when trimmed")

    def setup(self) -> None:
        """Add the aerodynamics, propulsion and weight of one phase."""
        nn = self.options["num_nodes"]
        takeoff = self.options["flight_phase"] in TAKEOFF_PHASES
        self._add_aerodynamics(nn, takeoff)
        self._add_propulsion(nn)
        self._add_weight(nn)

    def _add_aerodynamics(self, nn: int, takeoff: bool) -> None:
        self._add_zero_lift_drag(nn, takeoff)
        self._add_loads(nn)

    def _add_zero_lift_drag(self, nn: int, takeoff: bool) -> None:
        """Add OpenConcept's parasite-drag buildup, output ``zero_lift_drag.CD0``."""
        promoted = _ZERO_LIFT_DRAG_INPUTS + (_TAKEOFF_ONLY_INPUTS if takeoff else ())
        self.add_subsystem(
            "zero_lift_drag",
            ParasiteDragCoefficient_JetTransport(num_nodes=nn, configuration="takeoff" if takeoff else "clean"),
            promotes_inputs=list(promoted),
        )

    def _add_loads(self, nn: int) -> None:
        """Add the loads model that turns CL and CD0 into ``drag``."""
        if self.options["trim"] is not None:
            self.add_subsystem(
                "aero_loads",
                TrimmedLoadsComp(
                    num_nodes=nn,
                    model=self.options["loads_model"],
                    workspace=self.options["workspace"],
                    tail=self.options["trim"],
                ),
                promotes_inputs=[*_LOADS_INPUTS, *(name for name, _ in TRIM_INPUTS.values())],
                promotes_outputs=["drag"],
            )
            self.connect("zero_lift_drag.CD0", "aero_loads.CD0")
            return
        # The loads model sees sweep and taper in every phase, unlike the polar it replaces.
        self.add_subsystem(
            "aero_loads",
            AerodynamicLoadsComp(num_nodes=nn, model=self.options["loads_model"], workspace=self.options["workspace"]),
            promotes_inputs=list(_LOADS_INPUTS),
            promotes_outputs=["drag"],
        )
        self.connect("zero_lift_drag.CD0", "aero_loads.CD0")

    def _add_propulsion(self, nn: int) -> None:
        self.add_subsystem(
            "CFM56",
            RubberizedTurbofan(num_nodes=nn, engine="CFM56"),
            promotes_inputs=["throttle", "fltcond|h", "fltcond|M", "ac|propulsion|engine|rating"],
        )
        # propulsor_active is 0 for the failed engine of an engine-out phase and 1 otherwise,
        # so the engines running are num_engines - 1 + propulsor_active.
        self.add_subsystem(
            "num_engine_calc",
            AddSubtractComp(
                output_name="num_active_engines",
                input_names=["num_engines", "propulsor_active", "one"],
                vec_size=[1, nn, 1],
                scaling_factors=[1, 1, -1],
            ),
            promotes_inputs=[("num_engines", "ac|propulsion|num_engines"), "propulsor_active"],
        )
        self.set_input_defaults("num_engine_calc.one", 1.0)

        multiplier = self.add_subsystem(
            "propulsion_multiplier", ElementMultiplyDivideComp(), promotes_outputs=["thrust"]
        )
        # Two equations cannot share one input name, hence the two copies of the engine count.
        for output, per_engine, engines, units in (
            ("thrust", "thrust_per_engine", "num_active_engines_1", "lbf"),
            ("fuel_flow", "fuel_flow_per_engine", "num_active_engines_2", "kg/s"),
        ):
            multiplier.add_equation(
                output_name=output, input_names=[per_engine, engines], vec_size=nn, input_units=[units, None]
            )
        self.connect("CFM56.fuel_flow", "propulsion_multiplier.fuel_flow_per_engine")
        self.connect("CFM56.thrust", "propulsion_multiplier.thrust_per_engine")
        self.connect(
            "num_engine_calc.num_active_engines",
            ["propulsion_multiplier.num_active_engines_1", "propulsion_multiplier.num_active_engines_2"],
        )

    def _add_weight(self, nn: int) -> None:
        integrator = self.add_subsystem(
            "fuel_burn_integ", Integrator(num_nodes=nn, diff_units="s", method="simpson", time_setup="duration")
        )
        integrator.add_integrand("fuel_burn", rate_name="fuel_flow", rate_units="kg/s", lower=0.0, upper=1e6)
        self.connect("propulsion_multiplier.fuel_flow", "fuel_burn_integ.fuel_flow")
        self.add_subsystem(
            "weight_calc",
            AddSubtractComp(
                output_name="weight",
                input_names=["ac|weights|MTOW", "fuel_burn"],
                scaling_factors=[1, -1],
                vec_size=[1, nn],
                units="kg",
            ),
            promotes_inputs=["ac|weights|MTOW"],
            promotes_outputs=["weight"],
        )
        self.connect("fuel_burn_integ.fuel_burn", "weight_calc.fuel_burn")


def aircraft_factory(
    loads_model: type[AerodynamicLoads], workspace: object = None, trim: TailSettings | None = None
) -> Callable[..., om.Group]:
    """Return what OpenConcept's mission takes as ``aircraft_model``, bound to one model, store and tail.

    OpenConcept instantiates its ``aircraft_model`` option once per phase as
    ``aircraft_model(num_nodes=..., flight_phase=...)``; binding the model and the workspace
    here is how every phase of one mission receives the same two objects, with no global state.
    """
    if trim is not None:
        return functools.partial(JetTransportAircraft, loads_model=loads_model, workspace=workspace, trim=trim)
    return functools.partial(JetTransportAircraft, loads_model=loads_model, workspace=workspace)
