"""The ``[optimize]`` section of a case: objective, design bands, constraints and driver settings.

Standard library only, like the rest of :mod:`cdadt.cases`. A case with this section can be
flown by ``cdadt optimize``::

    [optimize]
    objective = "block_fuel"                                   # minimized

    [optimize.design]                                          # one band per aircraft input
    "ac|geom|wing|S_ref" = { lower = 100.0, upper = 160.0, units = "m**2" }
    "ac|geom|wing|AR" = { lower = 7.0, upper = 12.0 }

    [optimize.constraints]
    tofl = { upper = 1600.0, units = "m" }
    span = { upper = 36.0, units = "m" }
    climb_throttle = { upper = 1.05 }

    [optimize.driver]
    optimizer = "SLSQP"
    maxiter = 100
    tol = 1e-6

Each band is read by :func:`cdadt.cases.band.parse_band`, the band syntax every case section
that ranges over a quantity shares. Whether a band's units fit its quantity, and whether a design
variable's start lies inside its band, are checked by :mod:`cdadt.adapter` (which owns OpenMDAO's
unit tools) before anything is built.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

from cdadt import schema
from cdadt.cases.band import Band, parse_band
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.schema import objective_result

__all__ = [
    "CONSTRAINTS",
    "COUNT_INPUTS",
    "OBJECTIVES",
    "OPTIMIZERS",
    "DriverSettings",
    "OptimizeSettings",
    "optimize_case_path",
    "parse_optimize",
]

WING_CASE = "b738_wing.toml"
"""The optimization case shipped inside this package, run by ``cdadt optimize`` without an argument."""

OBJECTIVES: Mapping[str, str] = MappingProxyType({name: objective_result(name).units for name in schema.OBJECTIVES})
"""The summary quantities an optimization can minimize, and their units (from :data:`cdadt.schema.OBJECTIVES`)."""

THROTTLE_PHASES = (
    "climb",
    "cruise",
    "descent",
    "reserve_climb",
    "reserve_cruise",
    "reserve_descent",
    "loiter",
)
"""The steady-flight phases whose throttle (a balance output, one value per node) may be constrained."""

CONSTRAINTS: Mapping[str, str | None] = MappingProxyType(
    {
        "tofl": "m",
        "span": "m",
        **OBJECTIVES,
        **{f"{phase}_throttle": None for phase in THROTTLE_PHASES},
    }
)
"""Each quantity an optimization can constrain, and the units a bare limit is read in.

``tofl`` is the balanced field length, ``span`` the wing span √(S_ref·AR), ``<phase>_throttle``
the throttle at every node of that phase (each node is one constraint).
"""

COUNT_INPUTS = frozenset(
    {
        "ac|propulsion|num_engines",
        "ac|geom|maingear|num_wheels",
        "ac|geom|maingear|num_shock_struts",
        "ac|geom|nosegear|num_wheels",
        "ac|num_passengers_max",
        "ac|num_flight_deck_crew",
        "ac|num_cabin_crew",
    }
)
"""Aircraft inputs that count things: not continuous, so not design variables."""

OPTIMIZERS = ("SLSQP", "trust-constr")
"""The gradient-based optimizers of SciPy that ``[optimize.driver] optimizer`` may name."""

DESIGN_SCALINGS = ("band", "none")
"""``band``: each design variable is mapped to [0, 1] over its band; ``none``: its own units."""


@dataclass(frozen=True)
class DriverSettings:
    """How the optimizer runs: SciPy through OpenMDAO's ``ScipyOptimizeDriver``."""

    optimizer: str = "SLSQP"
    maxiter: int = 100
    tol: float = 1e-6
    design_scaling: str = "band"
    objective_ref: float = 1e4


@dataclass(frozen=True)
class OptimizeSettings:
    """A validated ``[optimize]`` section.

    Attributes
    ----------
    objective : str
        One of :data:`OBJECTIVES`, minimized.
    design : Mapping[str, Band]
        Aircraft input -> band; the start is the case's value.
    constraints : Mapping[str, Band]
        Name of :data:`CONSTRAINTS` -> limits.
    driver : DriverSettings
    """

    objective: str
    design: Mapping[str, Band]
    constraints: Mapping[str, Band] = field(default_factory=lambda: MappingProxyType({}))
    driver: DriverSettings = field(default_factory=DriverSettings)


def optimize_case_path() -> Path:
    """Return the path of the shipped optimization case, ``b738_wing.toml``."""
    return Path(str(resources.files("cdadt.cases").joinpath(WING_CASE)))


def parse_optimize(table: Any, error: type[ValueError] = ValueError) -> OptimizeSettings:
    """Validate a raw ``[optimize]`` table and return its :class:`OptimizeSettings`.

    Raises
    ------
    error
        Naming the first bad dotted key (``optimize.design...``) and what is allowed.
    """
    try:
        return _parse(table)
    except ValueError as exc:
        raise error(str(exc)) from None


def _parse(table: Any) -> OptimizeSettings:
    _require_table("optimize", table)
    _check_keys("optimize", table, ("objective", "design", "constraints", "driver"))
    objective = table.get("objective")
    if objective not in OBJECTIVES:
        raise ValueError(f"optimize.objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    design_table = table.get("design", {})
    _require_table("optimize.design", design_table)
    if not design_table:
        raise ValueError('optimize.design needs at least one band, e.g. "ac|geom|wing|AR" = { lower = 7, upper = 12 }')
    design = {}
    for name, entry in design_table.items():
        key = f"optimize.design.{name}"
        if name not in AIRCRAFT_INPUTS:
            allowed = ", ".join(n for n in AIRCRAFT_INPUTS if n not in COUNT_INPUTS)
            raise ValueError(f"{key} is not a scalar aircraft input; the design inputs are: {allowed}")
        if name in COUNT_INPUTS:
            raise ValueError(f"{key} counts something (an integer), so it cannot be a continuous design variable")
        design[name] = parse_band(key, entry, require="both")
    constraints_table = table.get("constraints", {})
    _require_table("optimize.constraints", constraints_table)
    constraints = {}
    for name, entry in constraints_table.items():
        key = f"optimize.constraints.{name}"
        if name not in CONSTRAINTS:
            raise ValueError(f"{key} is not a quantity that can be constrained; allowed: {', '.join(CONSTRAINTS)}")
        constraints[name] = parse_band(key, entry, require="either")
    return OptimizeSettings(
        objective=objective,
        design=MappingProxyType(design),
        constraints=MappingProxyType(constraints),
        driver=_driver(table.get("driver", {})),
    )


def _driver(table: Any) -> DriverSettings:
    _require_table("optimize.driver", table)
    _check_keys("optimize.driver", table, tuple(DriverSettings.__dataclass_fields__))
    defaults = DriverSettings()
    optimizer = table.get("optimizer", defaults.optimizer)
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimize.driver.optimizer must be one of {', '.join(OPTIMIZERS)}, got {optimizer!r}")
    maxiter = table.get("maxiter", defaults.maxiter)
    if isinstance(maxiter, bool) or not isinstance(maxiter, int) or maxiter < 1:
        raise ValueError(f"optimize.driver.maxiter must be a positive integer, got {maxiter!r}")
    positive = {}
    for name in ("tol", "objective_ref"):
        value = table.get(name, getattr(defaults, name))
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
            raise ValueError(f"optimize.driver.{name} must be a positive number, got {value!r}")
        positive[name] = float(value)
    scaling = table.get("design_scaling", defaults.design_scaling)
    if scaling not in DESIGN_SCALINGS:
        raise ValueError(f"optimize.driver.design_scaling must be one of {', '.join(DESIGN_SCALINGS)}, got {scaling!r}")
    return DriverSettings(optimizer=optimizer, maxiter=maxiter, design_scaling=scaling, **positive)


def _require_table(key: str, value: Any) -> None:
    if not isinstance(value, Mapping):
        raise ValueError(f"{key} must be a table, got {value!r}")


def _check_keys(where: str, table: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            raise ValueError(f"unknown key {f'{where}.{key}'!r}; allowed here: {', '.join(allowed)}")
