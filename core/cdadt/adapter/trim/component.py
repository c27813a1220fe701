r"""Trimmed flight: the wing and the horizontal tail share the lift so that the moment about the CG vanishes.

:class:`TrimmedLoadsComp` takes the place of :class:`~cdadt.adapter.mission.component.AerodynamicLoadsComp`
in a trimmed mission. At every node, with the flight lift coefficient :math:`C_L` (on the wing's
reference area :math:`S`), the CG :math:`h` and the wing's aerodynamic reference :math:`h_0 = 1/4`
in mean aerodynamic chords :math:`\bar c` aft of the chord's leading edge, the tail arm
:math:`l_h` between the wing's and the tail's quarter chords and :math:`\sigma = \eta_h S_h / S`,
it solves for the wing's lift :math:`C_{L,w}` and the tail's :math:`C_{L,h}`:

.. math::
   C_{L,w} + \sigma C_{L,h} = C_L, \qquad
   C_m(C_{L,w}) + C_{L,w} (h - h_0) - \sigma C_{L,h}\, \frac{l_h - (h - h_0)\bar c}{\bar c} = 0,

that is :math:`R(C_{L,w}) = C_m(C_{L,w}) + \ell C_{L,w} - C_L (\ell - h + h_0) = 0` with
:math:`\ell = l_h/\bar c`, by secant steps on the loads model's own Cm (its dCm/dCL is asked for
once, at the trimmed lift). The tail's own moment and the thrust line's moment about the CG are
neglected; the tail's lift acts at its quarter chord. The drag that reaches OpenConcept is the
model's at the wing's lift plus the tail's induced drag, both on :math:`S`:

.. math:: C_D = C_{D,\text{model}}(C_{L,w}) + \frac{(C_L - C_{L,w})^2}{\sigma\, \pi e_h A\!R_h}.

The partials are analytic: the model's drag and moment gradients, and the implicit function
theorem for :math:`C_{L,w}` (:math:`dC_{L,w}/dx = -(\partial R/\partial x)/(\partial R/\partial
C_{L,w})`), declared for exactly the inputs they involve. The static margin
(:mod:`cdadt.adapter.trim.relations`) carries partials when the model offers the derivatives of
its moment slope (``moment_slope_gradients``: the wing's aerodynamic centre moves with the
planform, the Mach number and the wing's lift); the tail's term is differentiated here. Without
them, and always for the neutral point, the outputs are for reporting only.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.trim.relations import (
    downwash_gradient,
    half_chord_sweep,
    lift_curve_slope,
    mean_aerodynamic_chord,
    neutral_point,
    tail_contribution,
)
from cdadt.adapter.trim.tail import TailSettings, tail_settings
from cdadt.cases.trim import CG_INPUT, CG_TRAVEL_INPUT
from cdadt.models import AerodynamicLoads, FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt.models.contract import contract_problems, moment_slope_problem, moment_support_problem
from cdadt.models.errors import numpy_failure
from cdadt.schema import DYNAMIC_PRESSURE, NODE_INPUTS, WING_INPUTS

__all__ = [
    "INPUT_NAMES",
    "TRIM_INPUTS",
    "TailSettings",
    "TrimmedLoadsComp",
    "tail_settings",
    "untrimmed_drag_coefficient",
]

TRIM_INPUTS: dict[str, tuple[str, str | None]] = {
    "tail_area": ("ac|geom|hstab|S_ref", "m**2"),
    "tail_arm": ("ac|geom|hstab|c4_to_wing_c4", "m"),
    "cg": (CG_INPUT, None),
    "cg_travel": (CG_TRAVEL_INPUT, None),
}
"""The scalar inputs trim adds: OpenConcept's tail area and arm, the CG and its travel in mean aerodynamic chords.

The mission is flown at the CG (the forward one of a range); the static margin is taken at the
CG plus its travel (the aft one). The names are in the ``ac|`` namespace so that OpenConcept's
mission promotes them to every phase as it does the aircraft data.
"""

_TRIM_STEPS = 30
_REFERENCE = 0.25  # the quarter chord of the mean aerodynamic chord, where Cm is taken


@dataclass(frozen=True)
class _Trim:
    """One trimmed evaluation, kept for the partials."""

    inputs: np.ndarray
    model: AerodynamicLoads
    condition: FlightCondition
    wing_condition: FlightCondition
    planform: TrapezoidalPlanform
    wing_lift: np.ndarray
    wing_drag: np.ndarray
    moment_gradients: dict[str, np.ndarray]
    arm: float
    chord: float
    chord_gradient: np.ndarray

    @property
    def moment_slope(self) -> np.ndarray:
        """dCm/dCL at the wing's trimmed lift (zero for a model whose moment does not depend on it)."""
        return np.broadcast_to(np.asarray(self.moment_gradients.get("CL", 0.0), dtype=float), self.wing_lift.shape)


class TrimmedLoadsComp(om.ExplicitComponent):
    """Trimmed drag at every node of a phase: the model's wing at its trimmed lift plus the tail's induced drag.

    .. rubric:: Options

    num_nodes : int
        Points in the phase.
    model : type[AerodynamicLoads]
        The configured loads model; it must offer moment gradients (refused by name otherwise).
    workspace : object or None
        The study's store from ``model.new_workspace()``.
    tail : TailSettings
        The tail's aspect ratio, sweep, efficiencies and downwash gradient.

    Notes
    -----
    Inputs are :class:`~cdadt.adapter.mission.component.AerodynamicLoadsComp`'s and :data:`TRIM_INPUTS`.
    Outputs ``drag`` (N), ``CL_wing`` and ``CL_tail`` (on the tail's own area) carry partials;
    so does ``static_margin`` (mean aerodynamic chords) for a model with ``moment_slope_gradients``.
    ``neutral_point`` is for reporting only, as is :func:`untrimmed_drag_coefficient` (what the
    trim drag is measured from), which is evaluated for a report rather than at every solve.
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("num_nodes", types=int, default=1, lower=1, desc="points in the phase")
        self.options.declare("model", check_valid=_check_model, desc="AerodynamicLoads subclass with moments")
        self.options.declare("workspace", default=None, desc="the study's model.new_workspace() store, or None")
        self.options.declare("tail", types=TailSettings, default=TailSettings(), desc="the horizontal tail")
        self._last: _Trim | None = None

    def setup(self) -> None:
        """Declare inputs, outputs and the partials the trim really has."""
        nn = self.options["num_nodes"]
        model: type[AerodynamicLoads] = self.options["model"]
        for name, units in (*NODE_INPUTS.values(), (DYNAMIC_PRESSURE, "Pa")):
            self.add_input(name, val=0.0 if name in ("fltcond|M", "fltcond|h") else 1.0, shape=(nn,), units=units)
        for name, units in (*WING_INPUTS.values(), *TRIM_INPUTS.values()):
            start = {CG_INPUT: 0.25, CG_TRAVEL_INPUT: 0.0, "ac|geom|wing|c4sweep": 0.0}.get(name, 1.0)
            self.add_input(name, val=start, units=units)
        self.add_output("drag", val=0.0, shape=(nn,), units="N")
        self.add_output("CL_wing", val=0.0, shape=(nn,))
        self.add_output("CL_tail", val=0.0, shape=(nn,))
        self.add_output("static_margin", val=0.0, shape=(nn,))
        self.add_output("neutral_point", val=0.0, shape=(nn,))

        # What the wing's lift depends on: the trim equation's own inputs and the moment's.
        wing_lift = {"CL", "cg", "tail_arm", "area", "AR", "taper", *model.MOMENT_DEPENDS_ON}
        self._depends = {
            "CL_wing": wing_lift,
            "CL_tail": wing_lift | {"tail_area"},
            "drag": wing_lift | set(model.DRAG_DEPENDS_ON) | {"tail_area"},
        }
        if moment_slope_problem(model) is None:
            # the tail's term in Mach and every wing and tail number; the wing's centre through its lift
            stability = {"mach", "area", "AR", "sweep", "taper", "tail_area", "cg_travel"}
            self._depends["static_margin"] = wing_lift | stability
        nodes = np.arange(nn)
        column = np.zeros(nn, dtype=int)
        self.declare_partials("drag", DYNAMIC_PRESSURE, rows=nodes, cols=nodes)
        for output, names in self._depends.items():
            for name in sorted(names):
                if name in NODE_INPUTS:
                    self.declare_partials(output, NODE_INPUTS[name][0], rows=nodes, cols=nodes)
                else:
                    self.declare_partials(output, _scalar_input(name), rows=nodes, cols=column)

    def compute(self, inputs: Any, outputs: Any) -> None:
        """Trim every node and output the drag, the two lifts and the stability numbers."""
        trim = self._evaluate(inputs)
        tail = self.options["tail"]
        sigma = tail.efficiency * inputs[TRIM_INPUTS["tail_area"][0]].item() / trim.planform.area
        tail_lift = (trim.condition.CL - trim.wing_lift) / sigma
        cd = trim.wing_drag + sigma * tail_lift**2 / (np.pi * tail.span_efficiency * tail.aspect_ratio)
        outputs["drag"] = cd * inputs[DYNAMIC_PRESSURE] * trim.planform.area
        outputs["CL_wing"] = trim.wing_lift
        outputs["CL_tail"] = tail_lift
        point = self._neutral_point(inputs, trim)
        outputs["neutral_point"] = point
        aft = inputs[TRIM_INPUTS["cg"][0]].item() + inputs[TRIM_INPUTS["cg_travel"][0]].item()
        outputs["static_margin"] = point - aft

    def _neutral_point(self, inputs: Any, trim: _Trim) -> np.ndarray:
        tail = self.options["tail"]
        planform = trim.planform
        mach = np.minimum(trim.condition.mach, 0.95)  # the slope relation is subsonic
        wing_slope = lift_curve_slope(
            planform.aspect_ratio, half_chord_sweep(planform.sweep, planform.aspect_ratio, planform.taper), mach
        )
        tail_slope = lift_curve_slope(
            tail.aspect_ratio, half_chord_sweep(tail.sweep_deg, tail.aspect_ratio, tail.taper), mach
        )
        downwash = (
            downwash_gradient(wing_slope, planform.aspect_ratio)
            if tail.downwash_gradient is None
            else np.full_like(mach, tail.downwash_gradient)
        )
        volume = inputs[TRIM_INPUTS["tail_area"][0]].item() * trim.arm / planform.area  # S_h l_h / (S chord)
        centre = _REFERENCE - trim.moment_slope
        return neutral_point(centre, volume, tail.efficiency, wing_slope, tail_slope, downwash)

    def compute_partials(self, inputs: Any, partials: Any) -> None:
        """Apply the implicit function theorem for the wing's lift, then the product rule for the drag."""
        trim = self._evaluate(inputs)
        model_name = self.options["model"].model_name
        tail = self.options["tail"]
        moment_gradients = trim.moment_gradients
        try:
            drag_gradients = trim.model.drag_gradients(trim.wing_condition, trim.planform)
            slope_gradients = (
                trim.model.moment_slope_gradients(trim.wing_condition, trim.planform)
                if "static_margin" in self._depends
                else {}
            )
        except (LoadsError, ValueError) as exc:
            if numpy_failure(exc):
                raise
            raise om.AnalysisError(f"{self.msginfo}: {model_name}: {exc}") from exc
        nn = self.options["num_nodes"]
        sign = np.where(inputs["fltcond|M"] < 0.0, -1.0, 1.0)  # the model sees |M|
        if "mach" in moment_gradients:
            moment_gradients = {**moment_gradients, "mach": moment_gradients["mach"] * sign}
        if "mach" in drag_gradients:
            drag_gradients = {**drag_gradients, "mach": drag_gradients["mach"] * sign}
        if "mach" in slope_gradients:
            slope_gradients = {**slope_gradients, "mach": slope_gradients["mach"] * sign}
        cl, wing_lift, cg = trim.condition.CL, trim.wing_lift, inputs[TRIM_INPUTS["cg"][0]].item()
        tail_area = inputs[TRIM_INPUTS["tail_area"][0]].item()
        arm, chord = trim.arm, trim.chord
        per_chord = dict(zip(("area", "AR", "taper"), trim.chord_gradient, strict=True))
        slope_of_residual = trim.moment_slope + arm

        # dR/dx at fixed wing lift; R = Cm(w) + arm w - CL (arm - cg + 1/4), arm = l_h / chord
        residual = {"CL": -(arm - cg + _REFERENCE), "cg": cl, "tail_arm": (wing_lift - cl) / chord}
        for name in ("area", "AR", "taper"):
            residual[name] = (wing_lift - cl) * (-arm / chord) * per_chord[name]
        for name in self.options["model"].MOMENT_DEPENDS_ON:
            if name != "CL":
                residual[name] = residual.get(name, 0.0) + np.asarray(moment_gradients[name], dtype=float)
        lift = {name: -np.broadcast_to(value, (nn,)) / slope_of_residual for name, value in residual.items()}

        sigma = tail.efficiency * tail_area / trim.planform.area
        induced = np.pi * tail.span_efficiency * tail.aspect_ratio
        tail_lift = (cl - wing_lift) / sigma
        tail_cd = sigma * tail_lift**2 / induced
        relative_sigma = {"tail_area": 1.0 / tail_area, "area": -1.0 / trim.planform.area}
        q, area = inputs[DYNAMIC_PRESSURE], trim.planform.area
        cd = trim.wing_drag + tail_cd
        partials["drag", DYNAMIC_PRESSURE] = cd * area
        margin = self._static_margin_partials(inputs, trim, sign) if slope_gradients else {}
        for output, names in self._depends.items():
            for name in names:
                d_lift = lift.get(name, 0.0)
                d_tail = ((1.0 if name == "CL" else 0.0) - d_lift) / sigma - tail_lift * relative_sigma.get(name, 0.0)
                if output == "CL_wing":
                    value = d_lift
                elif output == "CL_tail":
                    value = d_tail
                elif output == "static_margin":
                    # the wing's centre is 1/4 - dCm/dCL at the wing's lift
                    value = margin.get(name, 0.0) - slope_gradients["CL"] * d_lift
                    if name != "CL":
                        value = value - np.asarray(slope_gradients.get(name, 0.0), dtype=float)
                else:
                    direct = drag_gradients.get(name, 0.0) if name != "CL" else 0.0
                    d_cd = (
                        np.asarray(direct, dtype=float)
                        + np.asarray(drag_gradients["CL"], dtype=float) * d_lift
                        + 2.0 * sigma * tail_lift * d_tail / induced
                        + tail_cd * relative_sigma.get(name, 0.0)
                    )
                    value = q * area * d_cd + (cd * q if name == "area" else 0.0)
                key = NODE_INPUTS[name][0] if name in NODE_INPUTS else _scalar_input(name)
                partials[output, key] = np.broadcast_to(value, (nn,))

    def _static_margin_partials(self, inputs: Any, trim: _Trim, sign: np.ndarray) -> dict[str, Any]:
        """Return the static margin's derivatives but the wing centre's: the tail's term and the CG."""
        tail = self.options["tail"]
        planform = trim.planform
        below_clip = trim.condition.mach < 0.95  # the slope relation is evaluated at Mach 0.95 above it
        _, gradients = tail_contribution(
            (planform.area, planform.aspect_ratio, planform.sweep, planform.taper),
            (tail.aspect_ratio, tail.sweep_deg, tail.taper),
            inputs[TRIM_INPUTS["tail_area"][0]].item(),
            inputs[TRIM_INPUTS["tail_arm"][0]].item(),
            tail.efficiency,
            tail.downwash_gradient,
            np.minimum(trim.condition.mach, 0.95),
        )
        gradients["mach"] = gradients["mach"] * np.where(below_clip, sign, 0.0)
        gradients["cg"] = gradients["cg_travel"] = -1.0
        return gradients

    def _evaluate(self, inputs: Any) -> _Trim:
        """Return the trimmed evaluation at ``inputs``, reusing the last one if nothing changed."""
        if self.under_complex_step:
            raise RuntimeError(f"{self.msginfo}: a loads model is real-valued; check partials with method='fd'")
        snapshot = inputs.asarray(copy=True)
        if self._last is not None and np.array_equal(self._last.inputs, snapshot):
            return self._last
        model_class: type[AerodynamicLoads] = self.options["model"]
        try:
            model, planform, condition = _built(inputs, model_class, self.options["workspace"])
            trim = self._trimmed(inputs, model, planform, condition, snapshot)
        except (LoadsError, ValueError) as exc:
            if numpy_failure(exc):
                raise
            raise om.AnalysisError(f"{self.msginfo}: {model_class.model_name}: {exc}") from exc
        except ArithmeticError as exc:
            raise om.AnalysisError(f"{self.msginfo}: {model_class.model_name}: arithmetic failure ({exc})") from exc
        self._last = trim
        return trim

    def _trimmed(
        self,
        inputs: Any,
        model: AerodynamicLoads,
        planform: TrapezoidalPlanform,
        condition: FlightCondition,
        snapshot: np.ndarray,
    ) -> _Trim:
        """Solve the trim equation at every node: a chord step, then secant steps on the model's moment.

        The trim residual's slope is the tail arm in chords (about 4 on a transport) plus the
        moment's slope (a few hundredths), so a first step with the arm alone lands within a
        few per cent of the error, and secant steps, which ask the model for coefficients only,
        finish the root to rounding. Every iterate depends on these inputs alone, never on an
        earlier evaluation, so the outputs are functions of the inputs to the last bit (what a
        finite difference and the sparsity checks assume). The moment's gradients, for the
        partials and the neutral point, are asked for once, at the trimmed lift.
        """
        chord, chord_gradient = mean_aerodynamic_chord(planform.area, planform.aspect_ratio, planform.taper)
        arm = inputs[TRIM_INPUTS["tail_arm"][0]].item() / chord
        cg = inputs[TRIM_INPUTS["cg"][0]].item()
        if not arm > 0.0:
            raise LoadsError(f"the tail arm ac|geom|hstab|c4_to_wing_c4 must be positive, got {arm * chord!r} m")
        target = condition.CL * (arm - cg + _REFERENCE)
        tolerance = 1e-14 * np.maximum(1.0, np.abs(target))

        def residual_at(lift: np.ndarray) -> tuple[np.ndarray, Any, FlightCondition]:
            at = condition.replace(CL=lift)
            coefficients = model.coefficients(at, planform)
            return coefficients.Cm + arm * lift - target, coefficients, at

        wing_lift = target / arm  # the trim of a moment-free wing, the first iterate
        residual, coefficients, wing_condition = residual_at(wing_lift)
        slope_of_residual = np.full_like(wing_lift, arm)  # the chord step's
        for _ in range(_TRIM_STEPS):
            if np.all(np.abs(residual) <= tolerance):
                break
            step = -residual / slope_of_residual
            wing_lift = wing_lift + step
            previous = residual
            residual, coefficients, wing_condition = residual_at(wing_lift)
            moved = step != 0.0
            secant = np.divide(residual - previous, step, out=slope_of_residual.copy(), where=moved)
            slope_of_residual = np.where(np.isfinite(secant) & (secant != 0.0), secant, slope_of_residual)
        if not np.all(np.abs(residual) <= tolerance):
            raise LoadsError(f"the trim did not converge (moment residual {np.max(np.abs(residual)):.3g})")
        gradients = {
            name: np.broadcast_to(np.asarray(value, dtype=float), wing_lift.shape)
            for name, value in model.moment_gradients(wing_condition, planform).items()
        }
        return _Trim(
            inputs=snapshot,
            model=model,
            condition=condition,
            wing_condition=wing_condition,
            planform=planform,
            wing_lift=wing_lift,
            wing_drag=np.array(coefficients.CD, dtype=float),
            moment_gradients=gradients,
            arm=arm,
            chord=chord,
            chord_gradient=chord_gradient,
        )


def _built(
    values: Any, model_class: type[AerodynamicLoads], workspace: object
) -> tuple[AerodynamicLoads, TrapezoidalPlanform, FlightCondition]:
    """Return the model built on the component's input ``values``, its planform and the flight condition."""
    planform = TrapezoidalPlanform(
        area=values[WING_INPUTS["area"][0]].item(),
        aspect_ratio=values[WING_INPUTS["AR"][0]].item(),
        sweep=values[WING_INPUTS["sweep"][0]].item(),
        taper=values[WING_INPUTS["taper"][0]].item(),
    )
    condition = FlightCondition(
        CL=values["fltcond|CL"],
        mach=np.abs(values["fltcond|M"]),
        altitude=values["fltcond|h"],
        dynamic_pressure=np.abs(values[DYNAMIC_PRESSURE]),
    )
    zero_lift_drag = np.array(values["CD0"], dtype=float)
    zero_lift_drag.flags.writeable = False
    model = model_class.build(
        planform=planform,
        span_efficiency=values[WING_INPUTS["e"][0]].item(),
        zero_lift_drag=zero_lift_drag,
        workspace=workspace,
    )
    return model, planform, condition


INPUT_NAMES: tuple[str, ...] = (
    *(name for name, _ in NODE_INPUTS.values()),
    DYNAMIC_PRESSURE,
    *(name for name, _ in WING_INPUTS.values()),
    *(name for name, _ in TRIM_INPUTS.values()),
)
"""The inputs of :class:`TrimmedLoadsComp`, by name."""


def untrimmed_drag_coefficient(
    values: Any, model_class: type[AerodynamicLoads], workspace: object = None
) -> np.ndarray:
    """Return the model's drag coefficient at every node with the wing carrying the whole flight lift.

    ``values`` maps each of :data:`INPUT_NAMES` to a :class:`TrimmedLoadsComp`'s input (as
    ``problem.get_val`` reads it); the trim drag is the component's drag coefficient less this.

    Raises
    ------
    LoadsError
        If the model cannot be built or evaluated there.
    """
    model, planform, condition = _built(values, model_class, workspace)
    return np.asarray(model.coefficients(condition, planform).CD, dtype=float)


def _scalar_input(name: str) -> str:
    return TRIM_INPUTS[name][0] if name in TRIM_INPUTS else WING_INPUTS[name][0]


def _check_model(name: str, value: Any) -> None:
    problems = contract_problems(value)
    if problems:
        raise TypeError(f"option {name!r} must be a valid AerodynamicLoads subclass: {'; '.join(problems)}")
    refused = moment_support_problem(value)
    if refused:
        raise TypeError(f"option {name!r}: a trimmed mission needs the pitching moment's gradients: {refused}")
