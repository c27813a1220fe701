"""The optimization problem a case's ``[optimize]`` section states, on the mission problem.

:func:`check_optimize` validates the section against the case before anything is built;
:func:`add_optimization` adds to a study's problem the wing span, the design variables, the
objective and the constraints, and returns the limits and names the driver reports them by.
:func:`response_path` is where each objective or constraint name of
:mod:`cdadt.cases.optimize` lives in the problem.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.utils.units import convert_units

from cdadt.adapter.drivers.trim_responses import SUBSYSTEM as TRIM_RESPONSES
from cdadt.adapter.drivers.trim_responses import connect_trim_responses
from cdadt.adapter.mission.analysis import TOFL
from cdadt.adapter.solve.study import OpenMDAOUnits
from cdadt.cases import AIRCRAFT_INPUTS, Band, Case, CaseError, OptimizeSettings
from cdadt.cases.optimize import CONSTRAINTS, OBJECTIVES, TRIM_CONSTRAINTS
from cdadt.cases.trim import CG_INPUT
from cdadt.cases.validation import check_band, check_units
from cdadt.models import AerodynamicLoads
from cdadt.models.contract import moment_slope_problem
from cdadt.schema import LOADS_INPUTS, PLANFORM_FIELDS, WING_AREA, WING_ASPECT_RATIO, objective_result

__all__ = [
    "ACTIVE_TOL",
    "SPAN",
    "WING",
    "WingSpanComp",
    "add_optimization",
    "check_optimize",
    "response_path",
]

SPAN = "wing_span.span"
"""The wing span output the ``span`` constraint reads."""

WING = {
    LOADS_INPUTS[name].planform_field: (LOADS_INPUTS[name].variable, LOADS_INPUTS[name].units)
    for name in PLANFORM_FIELDS
}
"""Planform argument -> (aircraft input, units): the wing drawn before and after."""


def response_path(name: str) -> str:
    """Return the model path of an objective or constraint name of :mod:`cdadt.cases.optimize`."""
    if name in OBJECTIVES:
        return objective_result(name).variable
    if name == "tofl":
        return TOFL
    if name == "span":
        return SPAN
    if name.endswith("_throttle"):
        return f"mission.{name.removesuffix('_throttle')}.throttle"
    if name in TRIM_CONSTRAINTS:
        return f"{TRIM_RESPONSES}.{name}"
    raise KeyError(name)


ACTIVE_TOL = 1e-4
"""A bound or limit is active when the scaled value is within this of it (scaled: 1e-4 of the
band for a design variable, of the limit for a constraint)."""


class WingSpanComp(om.ExplicitComponent):
    """Wing span b = √(S·AR), with its analytic partials (the ``span`` constraint)."""

    def setup(self) -> None:
        """Declare S_ref, AR and span."""
        self.add_input("S_ref", val=124.6, units="m**2")
        self.add_input("AR", val=9.45)
        self.add_output("span", val=34.3, units="m")
        self.declare_partials("span", ["S_ref", "AR"])

    def compute(self, inputs: Any, outputs: Any) -> None:
        """Compute b = √(S·AR)."""
        outputs["span"] = np.sqrt(inputs["S_ref"] * inputs["AR"])

    def compute_partials(self, inputs: Any, partials: Any) -> None:
        """db/dS = AR/(2b), db/dAR = S/(2b)."""
        span = np.sqrt(inputs["S_ref"] * inputs["AR"])
        partials["span", "S_ref"] = inputs["AR"] / (2.0 * span)
        partials["span", "AR"] = inputs["S_ref"] / (2.0 * span)


def check_optimize(case: Case, model: type[AerodynamicLoads] | None = None) -> OptimizeSettings:
    """Return the case's ``[optimize]`` section, its units and starting design checked.

    Raises
    ------
    CaseError
        If the case has no ``[optimize]`` section, a band's units cannot be converted to its
        quantity's, a design variable's start lies outside its band, or the objective is also
        constrained; if the CG, the static margin or the tail's lift is named in an untrimmed
        case, or the static margin is constrained with a ``model`` whose aerodynamic centre has
        no derivatives (``moment_slope_gradients``).
    """
    settings = case.optimize
    if settings is None:
        raise CaseError(f"{case.source}: the case has no [optimize] section; see `cdadt optimize --help`")
    _check_trimmed(case, settings, model)
    aircraft = case.aircraft_inputs()
    for name, band in settings.design.items():
        key = f"{case.where(f'optimize.design.{name}')}: optimize.design.{name}"
        if name == CG_INPUT:
            if not band.contains(case.trim.cg):
                raise CaseError(
                    f"{key}: the start {case.trim.cg:g} (the case's trim.cg) lies outside the band "
                    f"[{band.lower:g}, {band.upper:g}]: widen the band, or move trim.cg into it"
                )
            continue
        check_band(key, name, (band.lower, band.upper), band.units, OpenMDAOUnits)
        start = aircraft[name]
        value = start.value
        if start.units != band.units and start.units is not None and band.units is not None:
            value = float(convert_units(value, start.units, band.units))
        if not band.contains(value):
            raise CaseError(
                f"{key}: the start {value:g}{_unit_text(band.units)} (the case's value) lies outside "
                f"the band [{band.lower:g}, {band.upper:g}]: widen the band, or move the start into it with "
                f"--set 'overrides.{name}=...'"
            )
    for name, band in settings.constraints.items():
        key = f"{case.where(f'optimize.constraints.{name}')}: optimize.constraints.{name}"
        if name == settings.objective:
            raise CaseError(f"{key}: {name} is the objective; it cannot also be constrained")
        check_units(key, band.units, CONSTRAINTS[name], OpenMDAOUnits)
    return settings


def _check_trimmed(case: Case, settings: OptimizeSettings, model: type[AerodynamicLoads] | None) -> None:
    """Refuse the trimmed design variable and constraints in an untrimmed case, or without their gradients."""
    trimmed_names = [name for name in settings.design if name == CG_INPUT]
    trimmed_names += [name for name in settings.constraints if name in TRIM_CONSTRAINTS]
    if trimmed_names and case.trim is None:
        section = "design" if trimmed_names[0] == CG_INPUT else "constraints"
        raise CaseError(
            f"{case.source}: optimize.{section}.{trimmed_names[0]} needs a trimmed mission: add a [trim] section "
            "(e.g. [trim] cg = 0.30)"
        )
    if "static_margin" in settings.constraints and model is not None:
        refused = moment_slope_problem(model)
        if refused:
            raise CaseError(f"{case.source}: optimize.constraints.static_margin has no gradient: {refused}")


def _unit_text(units: str | None) -> str:
    return f" {units}" if units else ""


def add_optimization(
    problem: om.Problem, settings: OptimizeSettings
) -> tuple[dict[str, tuple[float | None, float | None]], dict[str, str]]:
    """Add the span, the design variables, the objective and the constraints to ``problem`` (not set up).

    Returns
    -------
    limits : dict
        Constraint path -> (lower, upper), in the constraint's declared units.
    labels : dict
        Constraint path -> the constraint's name in the case.
    """
    driver_settings = settings.driver
    model = problem.model
    model.add_subsystem(
        "wing_span",
        WingSpanComp(),
        promotes_inputs=[("S_ref", WING_AREA), ("AR", WING_ASPECT_RATIO)],
    )
    for name, band in settings.design.items():
        scaling = {"ref0": band.lower, "ref": band.upper} if driver_settings.design_scaling == "band" else {}
        model.add_design_var(name, lower=band.lower, upper=band.upper, units=_units(band, name), **scaling)
    trimmed = tuple(name for name in TRIM_CONSTRAINTS if name in settings.constraints)
    if trimmed:
        connect_trim_responses(model, model.options["num_nodes"], trimmed)
    limits, labels = {}, {}
    objective_units = OBJECTIVES[settings.objective]
    model.add_objective(response_path(settings.objective), ref=driver_settings.objective_ref, units=objective_units)
    for name, band in settings.constraints.items():
        magnitude = max(abs(limit) for limit in (band.lower, band.upper) if limit is not None)
        ref = magnitude if magnitude > 0.0 else 1.0
        path = response_path(name)
        model.add_constraint(path, lower=band.lower, upper=band.upper, ref=ref, units=band.units or CONSTRAINTS[name])
        limits[path] = (band.lower, band.upper)
        labels[path] = name
    return limits, labels


def _units(band: Band, name: str) -> str | None:
    return band.units or AIRCRAFT_INPUTS.get(name)  # the trimmed CG is not among them: dimensionless
