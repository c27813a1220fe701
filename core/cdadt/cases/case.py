"""A sizing case: which aircraft, which mission, which loads model, read from a TOML file.

Everything in a case is validated when it is read, before any analysis is built: an unknown key,
a value of the wrong type or an impossible number raises :class:`CaseError` naming the dotted key
(``mission.climb.eas_kn``) and what is allowed. Unit *compatibility* is the one check left to
:mod:`cdadt.adapter`, which owns OpenMDAO's unit tools; this module imports the standard library
only.

A case file has up to six top-level entries, all optional::

    title = "..."
    [model]      name = "parabolic_polar", and the model's options (e.g. spanwise_panels = 30);
                 [[model.add]] tables add drag increments, each a name and that model's options
    [mission]    num_nodes, ranges, altitudes, and one table per phase of vertical speed and EAS
    [solver]     maxiter, atol, rtol of the mission's Newton solver
    [aircraft]   every ac|... input (default: the shipped B738 data)
    [overrides]  ac|... values replacing the aircraft data, e.g. "ac|geom|wing|AR" = 10.0
    [optimize]   objective, design bands, constraints, driver (see cdadt.cases.optimize)
    [sweep]      the inputs cdadt sweep varies and its design (see cdadt.cases.sweep)
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.limits import AIRCRAFT_LIMITS

if TYPE_CHECKING:
    from cdadt.cases.optimize import OptimizeSettings
    from cdadt.cases.sweep import SweepSettings
    from cdadt.cases.trim import TrimSettings

__all__ = [
    "PHASES",
    "Case",
    "CaseError",
    "MissionProfile",
    "ModelChoice",
    "PhaseProfile",
    "Quantity",
    "SolverSettings",
    "default_case_path",
    "parse_case",
    "read_case_table",
]

DEFAULT_CASE = "b738.toml"
"""The case shipped inside this package, run by ``cdadt run`` without an argument."""

PHASES: tuple[str, ...] = (
    "climb",
    "cruise",
    "descent",
    "reserve_climb",
    "reserve_cruise",
    "reserve_descent",
    "loiter",
)
"""The flight phases whose speeds a case sets; the takeoff phases are solved, not prescribed."""


MAX_NUM_NODES = 101
"""The most nodes per phase a case may fly: each node adds unknowns to all eleven phases of one
Newton solve, and 101 already resolves every phase far beyond the shipped 11."""


class CaseError(ValueError):
    """Raised when a case file is unreadable or a key in it is unknown, mistyped or out of range."""


@dataclass(frozen=True)
class Quantity:
    """A number and the units it is stated in (``None``: dimensionless or the analysis's units)."""

    value: float
    units: str | None = None


@dataclass(frozen=True)
class PhaseProfile:
    """Vertical speed (ft/min) and equivalent airspeed (knots) at a phase's first and last node.

    The values in between are linear in node index, as OpenConcept's B738 example sets them.
    """

    vertical_speed_ft_min: tuple[float, float]
    eas_kn: tuple[float, float]


def _phase_defaults() -> Mapping[str, PhaseProfile]:
    # The speeds of OpenConcept's B738_sizing example.
    return MappingProxyType(
        {
            "climb": PhaseProfile((2300.0, 400.0), (230.0, 252.0)),
            "cruise": PhaseProfile((0.0, 0.0), (252.0, 252.0)),
            "descent": PhaseProfile((-1300.0, -800.0), (252.0, 250.0)),
            "reserve_climb": PhaseProfile((3000.0, 2300.0), (230.0, 230.0)),
            "reserve_cruise": PhaseProfile((0.0, 0.0), (250.0, 250.0)),
            "reserve_descent": PhaseProfile((-800.0, -800.0), (250.0, 250.0)),
            "loiter": PhaseProfile((0.0, 0.0), (250.0, 250.0)),
        }
    )


@dataclass(frozen=True)
class MissionProfile:
    """The mission flown: nodes per phase, ranges, altitudes and the speed schedule.

    Defaults are those of OpenConcept's B738_sizing example (``num_nodes`` that of its analysis
    group, 11).
    """

    num_nodes: int = 11
    range_nmi: float = 2800.0
    reserve_range_nmi: float = 200.0
    cruise_altitude_ft: float = 35000.0
    reserve_altitude_ft: float = 15000.0
    loiter_altitude_ft: float = 1500.0
    loiter_duration_min: float = 30.0
    takeoff_speed_guess_kn: float = 100.0
    phases: Mapping[str, PhaseProfile] = field(default_factory=_phase_defaults)


@dataclass(frozen=True)
class SolverSettings:
    """Tolerances and iteration limit of the mission's Newton solver (B738_sizing's values)."""

    maxiter: int = 20
    atol: float = 1e-9
    rtol: float = 1e-9


@dataclass(frozen=True)
class ModelChoice:
    """The loads model by ``model_name``, and the options handed to its ``configured()``.

    A drag buildup names its increments after the base, in ``name`` (``vortex_lattice+korn_wave``,
    default options) or as ``add`` entries (a ``[[model.add]]`` table each, with options);
    ``options`` are always the base's.
    """

    name: str = "parabolic_polar"
    options: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    add: tuple[ModelChoice, ...] = ()

    @property
    def parts(self) -> tuple[tuple[str, Mapping[str, Any]], ...]:
        """Return ``(model_name, options)`` of the base and every increment, in order."""
        base, *named = self.name.split("+")
        return (
            (base, self.options),
            *((part, MappingProxyType({})) for part in named),
            *((increment.name, increment.options) for increment in self.add),
        )


@dataclass(frozen=True)
class Case:
    """A validated sizing case.

    Attributes
    ----------
    source : str
        Where it was read from, for messages.
    aircraft : Mapping[str, Quantity]
        Every name of :data:`~cdadt.cases.inputs.AIRCRAFT_INPUTS`, before overrides.
    overrides : Mapping[str, Quantity]
        Values replacing some of ``aircraft``.
    optimize : OptimizeSettings or None
        The ``[optimize]`` section, if the case has one.
    """

    source: str
    title: str
    model: ModelChoice
    mission: MissionProfile
    solver: SolverSettings
    aircraft: Mapping[str, Quantity]
    overrides: Mapping[str, Quantity]
    optimize: OptimizeSettings | None = None
    sweep: SweepSettings | None = None
    """The ``[sweep]`` section, if the case has one."""
    trim: TrimSettings | None = None
    """The ``[trim]`` section, if the case has one: the mission is then flown trimmed."""

    def aircraft_inputs(self) -> dict[str, Quantity]:
        """Return the aircraft data with the overrides applied, in analysis order."""
        return {name: self.overrides.get(name, self.aircraft[name]) for name in AIRCRAFT_INPUTS}


def default_case_path() -> Path:
    """Return the path of the shipped default case, ``b738.toml``."""
    return Path(str(resources.files("cdadt.cases").joinpath(DEFAULT_CASE)))


def read_case_table(path: str | Path | None = None) -> dict[str, Any]:
    """Return the raw TOML table of a case file (default: the shipped B738 case).

    Raises
    ------
    CaseError
        If the file does not exist or is not valid TOML.
    """
    path = default_case_path() if path is None else Path(path)
    try:
        with path.open("rb") as stream:
            return tomllib.load(stream)
    except FileNotFoundError:
        raise CaseError(f"case file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"case file {str(path)!r} is not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise CaseError(f"case file {str(path)!r} is not a UTF-8 text file (byte {exc.start}): not TOML") from None
    except OSError as exc:
        raise CaseError(f"case file {str(path)!r} cannot be read: {exc.strerror or exc}") from None


def parse_case(table: Mapping[str, Any], source: str = "<case>") -> Case:
    """Validate a raw case table and return the :class:`Case` it describes.

    A case without an ``[aircraft]`` table flies the shipped B738 data.

    Raises
    ------
    CaseError
        Naming the first bad key, prefixed by ``source``.
    """
    try:
        return _parse(table, source)
    except CaseError as exc:
        raise CaseError(f"{source}: {exc}") from None


def _parse(table: Mapping[str, Any], source: str) -> Case:
    from cdadt.cases.sweep import parse_sweep  # imports this module
    from cdadt.cases.trim import parse_trim  # imports this module

    _check_keys(
        "", table, ("title", "model", "mission", "solver", "aircraft", "overrides", "optimize", "sweep", "trim")
    )
    title = _string("title", table.get("title", ""))
    if "aircraft" in table:
        aircraft = _aircraft("aircraft", _table("aircraft", table["aircraft"]), complete=True)
    else:
        aircraft = _default_aircraft()
    return Case(
        source=source,
        title=title,
        model=_model(_table("model", table.get("model", {}))),
        mission=_mission(_table("mission", table.get("mission", {}))),
        solver=_solver(_table("solver", table.get("solver", {}))),
        aircraft=aircraft,
        overrides=_aircraft("overrides", _table("overrides", table.get("overrides", {})), complete=False),
        optimize=_optimize(table["optimize"]) if "optimize" in table else None,
        sweep=parse_sweep(table["sweep"]) if "sweep" in table else None,
        trim=parse_trim(table["trim"]) if "trim" in table else None,
    )


def _optimize(table: Any) -> OptimizeSettings:
    from cdadt.cases.optimize import parse_optimize  # imported here: that module builds on this one

    return parse_optimize(table, CaseError)


def _default_aircraft() -> Mapping[str, Quantity]:
    table = read_case_table(default_case_path())
    return _aircraft("aircraft", _table("aircraft", table.get("aircraft", {})), complete=True)


def _model(table: Mapping[str, Any], key: str = "model") -> ModelChoice:
    name = _string(f"{key}.name", table.get("name", ModelChoice.name))
    if not name or any(not part for part in name.split("+")):
        raise CaseError(f"{key}.name must be a model name, or model names joined by '+', got {name!r}")
    # Every other key is an option of the model; the model itself rejects unknown ones by name.
    options = {k: value for k, value in table.items() if k not in ("name", "add")}
    add = table.get("add", []) if key == "model" else []
    if not isinstance(add, list):
        raise CaseError(f"model.add must be an array of tables ([[model.add]]), got {add!r}")
    increments = []
    for index, entry in enumerate(add):
        where = f"model.add[{index}]"
        entry = _table(where, entry)
        if "name" not in entry:
            raise CaseError(f"{where} has no name (the increment model's model_name)")
        if "+" in _string(f"{where}.name", entry["name"]):
            raise CaseError(f"{where}.name must be one model name, got {entry['name']!r}")
        increments.append(_model(entry, where))
    choice = ModelChoice(name=name, options=MappingProxyType(options), add=tuple(increments))
    names = [part for part, _ in choice.parts]
    repeated = sorted({part for part in names if names.count(part) > 1})
    if repeated:
        raise CaseError(f"model: {repeated[0]!r} appears more than once in {'+'.join(names)!r}; add each model once")
    return choice


def _mission(table: Mapping[str, Any]) -> MissionProfile:
    scalars = [f.name for f in fields(MissionProfile) if f.name != "phases"]
    _check_keys("mission", table, (*scalars, *PHASES))
    defaults = MissionProfile()
    values: dict[str, Any] = {}
    num_nodes = table.get("num_nodes", defaults.num_nodes)
    if (
        isinstance(num_nodes, bool)
        or not isinstance(num_nodes, int)
        or not 3 <= num_nodes <= MAX_NUM_NODES
        or num_nodes % 2 == 0
    ):
        # Simpson's rule integrates the fuel burn, which needs an odd node count.
        raise CaseError(f"mission.num_nodes must be an odd integer from 3 to {MAX_NUM_NODES}, got {num_nodes!r}")
    values["num_nodes"] = num_nodes
    for name in scalars:
        if name == "num_nodes":
            continue
        value = _number(f"mission.{name}", table.get(name, getattr(defaults, name)))
        allow_zero = name in ("loiter_altitude_ft", "loiter_duration_min")
        if value < 0.0 or (value == 0.0 and not allow_zero):
            bound = "not be negative" if allow_zero else "be positive"
            raise CaseError(f"mission.{name} must {bound}, got {value!r}")
        values[name] = value
    phases = dict(defaults.phases)
    for phase in PHASES:
        if phase in table:
            phases[phase] = _phase(f"mission.{phase}", _table(f"mission.{phase}", table[phase]), phases[phase])
    return MissionProfile(**values, phases=MappingProxyType(phases))


def _phase(key: str, table: Mapping[str, Any], default: PhaseProfile) -> PhaseProfile:
    _check_keys(key, table, ("vertical_speed_ft_min", "eas_kn"))
    vertical_speed = _pair(f"{key}.vertical_speed_ft_min", table.get("vertical_speed_ft_min"))
    eas = _pair(f"{key}.eas_kn", table.get("eas_kn"))
    if eas is not None and min(eas) <= 0.0:
        raise CaseError(f"{key}.eas_kn must be positive, got {list(eas)}")
    return PhaseProfile(
        vertical_speed_ft_min=vertical_speed or default.vertical_speed_ft_min,
        eas_kn=eas or default.eas_kn,
    )


def _pair(key: str, value: Any) -> tuple[float, float] | None:
    """Read a number (constant over the phase) or ``[first, last]``."""
    if value is None:
        return None
    if isinstance(value, list):
        if len(value) != 2:
            raise CaseError(f"{key} must be a number or [first, last], got a list of {len(value)}")
        return (_number(key, value[0]), _number(key, value[1]))
    number = _number(key, value)
    return (number, number)


def _solver(table: Mapping[str, Any]) -> SolverSettings:
    _check_keys("solver", table, ("maxiter", "atol", "rtol"))
    defaults = SolverSettings()
    maxiter = table.get("maxiter", defaults.maxiter)
    if isinstance(maxiter, bool) or not isinstance(maxiter, int) or maxiter < 1:
        raise CaseError(f"solver.maxiter must be a positive integer, got {maxiter!r}")
    tolerances = {}
    for name in ("atol", "rtol"):
        value = _number(f"solver.{name}", table.get(name, getattr(defaults, name)))
        if value <= 0.0:
            raise CaseError(f"solver.{name} must be positive, got {value!r}")
        tolerances[name] = value
    return SolverSettings(maxiter=maxiter, **tolerances)


def _aircraft(section: str, table: Mapping[str, Any], *, complete: bool) -> Mapping[str, Quantity]:
    quantities = {}
    for name, entry in table.items():
        key = f"{section}.{name}"
        if name not in AIRCRAFT_INPUTS:
            raise CaseError(f"{key} is not an aircraft input; the inputs are: {', '.join(AIRCRAFT_INPUTS)}")
        quantities[name] = quantity = _quantity(key, entry, AIRCRAFT_INPUTS[name])
        if quantity.units == AIRCRAFT_INPUTS[name]:
            # Stated in the analysis's units; any other units are converted and checked by the adapter.
            problem = AIRCRAFT_LIMITS[name].problem(key, quantity.value, quantity.units)
            if problem:
                raise CaseError(problem)
    if complete:
        missing = [name for name in AIRCRAFT_INPUTS if name not in quantities]
        if missing:
            raise CaseError(f"{section} is missing {', '.join(missing)}")
    return MappingProxyType(quantities)


def _quantity(key: str, entry: Any, analysis_units: str | None) -> Quantity:
    """Read ``number`` (in the analysis's units) or ``{ value = number, units = "..." }``."""
    if not isinstance(entry, Mapping):
        return Quantity(_number(key, entry), analysis_units)
    _check_keys(key, entry, ("value", "units"))
    if "value" not in entry:
        raise CaseError(f"{key} has no value")
    units = entry.get("units", analysis_units)
    units = None if units is None else _string(f"{key}.units", units)
    if units is not None and not units.strip():
        raise CaseError(f"{key}.units must not be empty")
    return Quantity(_number(f"{key}.value", entry["value"]), units)


def _check_keys(where: str, table: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            dotted = f"{where}.{key}" if where else key
            raise CaseError(f"unknown key {dotted!r}; allowed here: {', '.join(allowed)}")


def _table(key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise CaseError(f"{key} must be a table, got {value!r}")
    return value


def _string(key: str, value: Any) -> str:
    if not isinstance(value, str):
        raise CaseError(f"{key} must be a string, got {value!r}")
    return value


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CaseError(f"{key} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise CaseError(f"{key} must be finite, got {number!r}")
    return number
