"""The OpenMDAO component that puts any loads model where OpenConcept expects drag.

:class:`AerodynamicLoadsComp` takes OpenConcept's names and units, builds the model from the
current inputs at every evaluation, and returns ``drag = CD q S`` with the analytic partials the
model publishes through ``drag_gradients`` and the product rule applied here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt.models.contract import contract_problems
from cdadt.models.errors import numpy_failure
from cdadt.schema import DYNAMIC_PRESSURE, NODE_INPUTS, WING_INPUTS

__all__ = ["DYNAMIC_PRESSURE", "NODE_INPUTS", "WING_INPUTS", "AerodynamicLoadsComp"]

# The component's inputs are the schema's loads inputs (read-only mappings): gradient name ->
# (input, units), the units those ``drag_gradients`` is stated per (square metres and degrees).

# Defaults only matter for a component used on its own; the mission connects every input.
_DEFAULTS = {"fltcond|M": 0.0, "fltcond|h": 0.0, "ac|geom|wing|c4sweep": 0.0}


@dataclass(frozen=True)
class _Evaluation:
    """One evaluation of the model at one set of input values, kept for the partials."""

    inputs: np.ndarray
    model: AerodynamicLoads
    condition: FlightCondition
    planform: TrapezoidalPlanform
    coefficients: AeroCoefficients


class AerodynamicLoadsComp(om.ExplicitComponent):
    """Drag at every node of a mission phase, from an installed aerodynamic loads model.

    .. rubric:: Options

    num_nodes : int
        Points in the phase.
    model : type[AerodynamicLoads]
        The loads model class, already ``configured()`` with its options.
    workspace : object or None
        The study's store from ``model.new_workspace()``, handed to every ``build``; one object
        shared by every phase of a mission. Default ``None``: no store.
    coefficients : bool
        Also output the six coefficients ``CL, CD, CY, Cl, Cm, Cn``. Default ``False``. Only
        ``CD`` carries partials (the models API differentiates the drag coefficient alone); the
        other five are for reporting and must not be used as optimization responses.

    Notes
    -----
    Partials are declared for exactly the inputs the model's ``DRAG_DEPENDS_ON`` names, plus
    ``fltcond|q`` and ``ac|geom|wing|S_ref`` through the product rule; ``fltcond|M`` and
    ``fltcond|h`` only when the model declares ``mach`` or ``altitude``. Per-node inputs have
    diagonal partials, wing scalars a single column. Every input is declared whether or not the
    model reads it, so any model installs under the same promotions.

    A Newton solver evaluates residuals at iterates that are not flight conditions, where
    ``fltcond|q`` or ``fltcond|M`` can be negative. The model is handed ``|q|`` (a drag
    coefficient has no derivative with respect to q in the models API, so cannot depend on it;
    the force uses the signed q) and ``|M|``, with the sign applied to the Mach partial, so the
    residual stays continuous and its Jacobian exact wherever the solver steps.

    A :class:`~cdadt.models.LoadsError` (or a value class's ``ValueError``, or an
    ``ArithmeticError`` such as ``OverflowError`` from inside the model) raised while
    evaluating becomes an :class:`openmdao.api.AnalysisError` carrying the model's message, the
    exception OpenMDAO's line searches know how to back off from.

    The component cannot be complex-stepped: loads models are real-valued code, and a complex
    input would silently lose its imaginary part. Verify it with finite differences.
    """

    def initialize(self) -> None:
        """Declare the options of the fixed constructor."""
        self.options.declare("num_nodes", types=int, default=1, lower=1, desc="points in the phase")
        self.options.declare("model", check_valid=_check_model, desc="AerodynamicLoads subclass, already configured")
        self.options.declare("workspace", default=None, desc="the study's model.new_workspace() store, or None")
        self.options.declare("coefficients", types=bool, default=False, desc="also output CL, CD, CY, Cl, Cm, Cn")
        self._last: _Evaluation | None = None

    def setup(self) -> None:
        """Declare the inputs, the drag output and the truthful partial sparsity."""
        nn = self.options["num_nodes"]
        model: type[AerodynamicLoads] = self.options["model"]
        for name, units in (*NODE_INPUTS.values(), (DYNAMIC_PRESSURE, "Pa")):
            self.add_input(name, val=_DEFAULTS.get(name, 1.0), shape=(nn,), units=units)
        for name, units in WING_INPUTS.values():
            self.add_input(name, val=_DEFAULTS.get(name, 1.0), units=units)
        self.add_output("drag", val=0.0, shape=(nn,), units="N")
        if self.options["coefficients"]:
            for name in AeroCoefficients.NAMES:
                self.add_output(name, val=0.0, shape=(nn,))

        self._depends_on = tuple(model.DRAG_DEPENDS_ON)
        nodes = np.arange(nn)
        single_column = np.zeros(nn, dtype=int)
        self.declare_partials("drag", DYNAMIC_PRESSURE, rows=nodes, cols=nodes)
        # S_ref multiplies CD in the force even for a model whose CD ignores it.
        self.declare_partials("drag", WING_INPUTS["area"][0], rows=nodes, cols=single_column)
        differentiated = ["drag", "CD"] if self.options["coefficients"] else ["drag"]
        for gradient in self._depends_on:
            for output in differentiated:
                if gradient == "area" and output == "drag":
                    continue
                if gradient in NODE_INPUTS:
                    self.declare_partials(output, NODE_INPUTS[gradient][0], rows=nodes, cols=nodes)
                else:
                    self.declare_partials(output, WING_INPUTS[gradient][0], rows=nodes, cols=single_column)

    def compute(self, inputs: Any, outputs: Any) -> None:
        """Build the model at the current inputs and output its drag."""
        evaluation = self._evaluate(inputs)
        cd = evaluation.coefficients.CD
        outputs["drag"] = cd * inputs[DYNAMIC_PRESSURE] * inputs[WING_INPUTS["area"][0]]
        if self.options["coefficients"]:
            for name, values in evaluation.coefficients.as_dict().items():
                outputs[name] = values

    def compute_partials(self, inputs: Any, partials: Any) -> None:
        """Apply the product rule to the model's ``drag_gradients`` at the current inputs."""
        evaluation = self._evaluate(inputs)
        gradients = self._gradients(evaluation)
        q = inputs[DYNAMIC_PRESSURE]
        area = inputs[WING_INPUTS["area"][0]]
        cd = evaluation.coefficients.CD
        force_per_cd = q * area
        partials["drag", DYNAMIC_PRESSURE] = cd * area
        partials["drag", WING_INPUTS["area"][0]] = cd * q + (
            force_per_cd * gradients["area"] if "area" in gradients else 0.0
        )
        coefficient_outputs = self.options["coefficients"]
        if "mach" in gradients:
            # d CD(|M|)/dM; the right derivative at M = 0, the side a flight condition lives on.
            gradients["mach"] = gradients["mach"] * np.where(inputs["fltcond|M"] < 0.0, -1.0, 1.0)
        for gradient in self._depends_on:
            name = NODE_INPUTS[gradient][0] if gradient in NODE_INPUTS else WING_INPUTS[gradient][0]
            if gradient != "area":
                partials["drag", name] = force_per_cd * gradients[gradient]
            if coefficient_outputs:
                partials["CD", name] = gradients[gradient]

    def _evaluate(self, inputs: Any) -> _Evaluation:
        """Return the evaluation at ``inputs``, reusing the last one if nothing changed.

        compute_partials almost always follows compute at the same point; rebuilding the model
        there would repeat whatever the model solves (a lattice solve, for one).
        """
        if self.under_complex_step:
            raise RuntimeError(
                f"{self.msginfo}: a loads model is real-valued and cannot be complex-stepped; "
                "check its partials with method='fd'"
            )
        snapshot = inputs.asarray(copy=True)
        last = self._last
        if last is not None and np.array_equal(last.inputs, snapshot):
            return last
        model_class: type[AerodynamicLoads] = self.options["model"]
        try:
            planform = TrapezoidalPlanform(
                area=inputs[WING_INPUTS["area"][0]].item(),
                aspect_ratio=inputs[WING_INPUTS["AR"][0]].item(),
                sweep=inputs[WING_INPUTS["sweep"][0]].item(),
                taper=inputs[WING_INPUTS["taper"][0]].item(),
            )
            # Newton iterates are not flight conditions: a line search evaluates residuals at
            # stepped values where q or M can be negative. CD cannot depend on q (the API has
            # no gradient for it) and the drag uses the signed q below; M enters as |M|, the
            # even continuation, and compute_partials applies the sign.
            condition = FlightCondition(
                CL=inputs["fltcond|CL"],
                mach=np.abs(inputs["fltcond|M"]),
                altitude=inputs["fltcond|h"],
                dynamic_pressure=np.abs(inputs[DYNAMIC_PRESSURE]),
            )
            model = model_class.build(
                planform=planform,
                span_efficiency=inputs[WING_INPUTS["e"][0]].item(),
                # A read-only copy, never OpenMDAO's live input view: a model that wrote into
                # it would change the input under the solver and every derivative with it.
                zero_lift_drag=_read_only_copy(inputs["CD0"]),
                workspace=self.options["workspace"],
            )
            coefficients = model.coefficients(condition, planform)
        except (LoadsError, ValueError) as exc:
            if numpy_failure(exc):  # a bug in the model (a shape, a write into its input), not a refusal
                raise
            raise om.AnalysisError(f"{self.msginfo}: {model_class.model_name}: {exc}") from exc
        except ArithmeticError as exc:
            raise om.AnalysisError(f"{self.msginfo}: {_arithmetic_error(model_class.model_name, exc)}") from exc
        if len(coefficients) != len(condition):
            raise LoadsError(
                f"{model_class.model_name}.coefficients returned {len(coefficients)} points "
                f"for a condition of {len(condition)}"
            )
        self._last = _Evaluation(snapshot, model, condition, planform, coefficients)
        return self._last

    def _gradients(self, evaluation: _Evaluation) -> dict[str, np.ndarray]:
        """Return the model's CD gradients for the names it depends on, checked for shape."""
        model_name = self.options["model"].model_name
        try:
            raw = evaluation.model.drag_gradients(evaluation.condition, evaluation.planform)
        except (LoadsError, ValueError) as exc:
            if numpy_failure(exc):
                raise
            raise om.AnalysisError(f"{self.msginfo}: {model_name}: {exc}") from exc
        except ArithmeticError as exc:
            raise om.AnalysisError(f"{self.msginfo}: {_arithmetic_error(model_name, exc)}") from exc
        nn = self.options["num_nodes"]
        gradients = {}
        for name in self._depends_on:
            if name not in raw:
                raise LoadsError(f"{model_name}.drag_gradients has no {name!r}, which DRAG_DEPENDS_ON declares")
            value = np.asarray(raw[name], dtype=float)
            if value.shape not in ((nn,), (1,), ()):
                raise LoadsError(f"{model_name}.drag_gradients[{name!r}] has shape {value.shape}, expected ({nn},)")
            if not np.all(np.isfinite(value)):
                raise LoadsError(f"{model_name}.drag_gradients[{name!r}] is not finite: {value!r}")
            gradients[name] = np.broadcast_to(value, (nn,))
        return gradients


def _read_only_copy(values: np.ndarray) -> np.ndarray:
    copy = np.array(values, dtype=float)
    copy.flags.writeable = False
    return copy


def _arithmetic_error(model_name: str, exc: ArithmeticError) -> LoadsError:
    """Name an overflow or division by zero inside a model as the model's failure to answer."""
    return LoadsError(f"{model_name}: arithmetic failure ({type(exc).__name__}: {exc}) at the current inputs")


def _check_model(name: str, value: Any) -> None:
    problems = contract_problems(value)
    if problems:
        raise TypeError(f"option {name!r} must be a valid AerodynamicLoads subclass: {'; '.join(problems)}")
