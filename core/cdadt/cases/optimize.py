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
    static_margin = { lower = 0.10 }                           # a trimmed case's, in MACs
    tail_CL = { lower = -0.6, upper = 0.6 }                    # a trimmed case's tail authority

    [optimize.driver]
    optimizer = "SLSQP"
    maxiter = 100
    tol = 1e-6

A trimmed case (one with a ``[trim]`` section) may also make its CG, ``"ac|trim|cg_mac"`` in
mean aerodynamic chords, a design variable.

Each band is read by :func:`cdadt.cases.band.parse_band`, the band syntax every case section
that ranges over a quantity shares. Whether a band's units fit its quantity, and whether a design
variable's start lies inside its band, are checked by :mod:`cdadt.adapter` (which owns OpenMDAO's
unit tools) before anything is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any

from cdadt import schema
from cdadt.cases.band import Band, parse_band
from cdadt.cases.errors import CaseError
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.trim import CG_INPUT, CG_RANGE
from cdadt.cases.validation import check_band, check_keys, integer, positive, require_table
from cdadt.schema import objective_result

__all__ = [
    "CONSTRAINTS",
    "COUNT_INPUTS",
    "MAX_DRIVER_ITERATIONS",
    "OBJECTIVES",
    "OPTIMIZERS",
    "TRIM_CONSTRAINTS",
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
        "static_margin": None,
        "tail_CL": None,
    }
)
"""Each quantity an optimization can constrain, and the units a bare limit is read in.

``tofl`` is the balanced field length, ``span`` the wing span √(S_ref·AR), ``<phase>_throttle``
the throttle at every node of that phase (each node is one constraint). ``static_margin`` (mean
aerodynamic chords) and ``tail_CL`` (the tail's lift coefficient on its own area) are a trimmed
case's, at every node of every flight phase (:data:`TRIM_CONSTRAINTS`).
"""

TRIM_CONSTRAINTS = ("static_margin", "tail_CL")
"""The constraints only a trimmed case (one with a ``[trim]`` section) has."""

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


MAX_DRIVER_ITERATIONS = 10_000
"""The most optimizer iterations a run may ask for: every iteration flies at least one mission
(SLSQP's own counter is a 32-bit integer, which a larger number wraps to zero iterations)."""


def parse_optimize(table: Any) -> OptimizeSettings:
    """Validate a raw ``[optimize]`` table and return its :class:`OptimizeSettings`.

    A design band stated in the input's analysis units is held to its physical range here
    (:data:`~cdadt.cases.limits.AIRCRAFT_LIMITS`: the optimizer evaluates the bounds); one in
    other units, by :func:`~cdadt.cases.validation.check_band` with unit tools.

    Raises
    ------
    CaseError
        Naming the first bad dotted key (``optimize.design...``) and what is allowed.
    """
    require_table("optimize", table)
    check_keys("optimize", table, ("objective", "design", "constraints", "driver"))
    objective = table.get("objective")
    if objective not in OBJECTIVES:
        raise CaseError(f"optimize.objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    design_table = require_table("optimize.design", table.get("design", {}))
    if not design_table:
        raise CaseError('optimize.design needs at least one band, e.g. "ac|geom|wing|AR" = { lower = 7, upper = 12 }')
    design = {}
    for name, entry in design_table.items():
        key = f"optimize.design.{name}"
        if name == CG_INPUT:
            design[name] = _cg_band(key, entry)
            continue
        if name not in AIRCRAFT_INPUTS:
            allowed = ", ".join([*(n for n in AIRCRAFT_INPUTS if n not in COUNT_INPUTS), f"{CG_INPUT} (trimmed)"])
            raise CaseError(f"{key} is not a scalar aircraft input; the design inputs are: {allowed}")
        if name in COUNT_INPUTS:
            raise CaseError(f"{key} counts something (an integer), so it cannot be a continuous design variable")
        design[name] = band = parse_band(key, entry, require="both")
        check_band(key, name, (band.lower, band.upper), band.units, None)
    constraints_table = require_table("optimize.constraints", table.get("constraints", {}))
    constraints = {}
    for name, entry in constraints_table.items():
        key = f"optimize.constraints.{name}"
        if name not in CONSTRAINTS:
            raise CaseError(f"{key} is not a quantity that can be constrained; allowed: {', '.join(CONSTRAINTS)}")
        constraints[name] = band = parse_band(key, entry, require="either")
        _check_attainable(key, name, band)
    return OptimizeSettings(
        objective=objective,
        design=MappingProxyType(design),
        constraints=MappingProxyType(constraints),
        driver=_driver(table.get("driver", {})),
    )


THROTTLE_RANGE = (0.01, 1.05)
"""The throttle OpenConcept's steady-flight balance can take: a limit outside it is never met."""

OBJECTIVE_REF_RANGE = (1.0, 1e9)
"""The objective's reference magnitude (kg) the optimizer divides it by: outside this range the
scaled objective is far from order one and SLSQP's line search fails."""


def _cg_band(key: str, entry: Any) -> Band:
    """Return a band of the trimmed CG, dimensionless and inside :data:`CG_RANGE`."""
    band = parse_band(key, entry, require="both")
    if band.units is not None:
        raise CaseError(f"{key}.units: the CG is in mean aerodynamic chords and takes no units, got {band.units!r}")
    low, high = CG_RANGE
    if not (low < band.lower and band.upper < high):
        raise CaseError(
            f"{key} must lie in ({low:g}, {high:g}) mean aerodynamic chords, got [{band.lower!r}, {band.upper!r}]"
        )
    return band


def _check_attainable(key: str, name: str, band: Band) -> None:
    """Refuse a constraint no design can meet: a positive quantity below zero, a throttle beyond its range."""
    if name.endswith("_throttle"):
        low, high = THROTTLE_RANGE
        if (band.upper is not None and band.upper < low) or (band.lower is not None and band.lower > high):
            raise CaseError(
                f"{key} can never be met: a throttle is from {low:g} to {high:g} (OpenConcept's steady-flight "
                f"balance), got lower={band.lower!r}, upper={band.upper!r}"
            )
    elif name in TRIM_CONSTRAINTS:
        return  # a static margin or a tail's lift may be of either sign
    elif band.upper is not None and band.upper <= 0.0:
        raise CaseError(f"{key} can never be met: {name} is positive, got upper={band.upper!r}")


def _driver(table: Any) -> DriverSettings:
    require_table("optimize.driver", table)
    check_keys("optimize.driver", table, tuple(DriverSettings.__dataclass_fields__))
    defaults = DriverSettings()
    optimizer = table.get("optimizer", defaults.optimizer)
    if optimizer not in OPTIMIZERS:
        raise CaseError(f"optimize.driver.optimizer must be one of {', '.join(OPTIMIZERS)}, got {optimizer!r}")
    maxiter = integer(
        "optimize.driver.maxiter",
        table.get("maxiter", defaults.maxiter),
        maximum=MAX_DRIVER_ITERATIONS,
        why="each iteration flies the mission at least once",
    )
    positive_numbers = {
        name: positive(f"optimize.driver.{name}", table.get(name, getattr(defaults, name)))
        for name in ("tol", "objective_ref")
    }
    low, high = OBJECTIVE_REF_RANGE
    if not low <= positive_numbers["objective_ref"] <= high:
        raise CaseError(
            f"optimize.driver.objective_ref must be from {low:g} to {high:g} (the objective's magnitude in kg), "
            f"got {positive_numbers['objective_ref']!r}"
        )
    scaling = table.get("design_scaling", defaults.design_scaling)
    if scaling not in DESIGN_SCALINGS:
        raise CaseError(f"optimize.driver.design_scaling must be one of {', '.join(DESIGN_SCALINGS)}, got {scaling!r}")
    return DriverSettings(optimizer=optimizer, maxiter=maxiter, design_scaling=scaling, **positive_numbers)
