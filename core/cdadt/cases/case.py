"""A sizing case: which aircraft, which mission, which loads model, read from a TOML file.

Everything in a case is validated when it is read, before any analysis is built: an unknown key,
a value of the wrong type or an impossible number raises :class:`CaseError` naming the dotted key
(``mission.climb.eas_kn``) and what is allowed (the checks: :mod:`cdadt.cases.validation`). Unit
*compatibility* needs unit tools, which :mod:`cdadt.adapter` hands to
:func:`~cdadt.cases.validation.check_case_units`; this module imports the standard library only.

A case file has these top-level entries, all optional::

    title = "..."
    [model]      name = "parabolic_polar", and the model's options (e.g. spanwise_panels = 30);
                 [[model.add]] tables add drag increments, each a name and that model's options
    [mission]    num_nodes, ranges, altitudes, and one table per phase of vertical speed and EAS
    [solver]     maxiter, atol, rtol of the mission's Newton solver
    [aircraft]   every ac|... input (default: the shipped B738 data)
    [overrides]  ac|... values replacing the aircraft data, e.g. "ac|geom|wing|AR" = 10.0
    [optimize]   objective, design bands, constraints, driver (see cdadt.cases.optimize)
    [sweep]      the inputs cdadt sweep varies and its design (see cdadt.cases.sweep)
    [trim]       the CG and the tail's efficiencies of a trimmed mission (see cdadt.cases.trim)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import Any

from cdadt.cases.errors import CaseError
from cdadt.cases.files import default_case_path, read_case_table
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.optimize import OptimizeSettings, parse_optimize
from cdadt.cases.origins import Origins
from cdadt.cases.sweep import SweepSettings, parse_sweep
from cdadt.cases.trim import TrimSettings, parse_trim
from cdadt.cases.validation import check_in_range, check_keys, integer, number, require_table, string, unit_string

__all__ = [
    "PHASES",
    "Case",
    "CaseError",
    "MissionProfile",
    "ModelChoice",
    "PhaseProfile",
    "Quantity",
    "SolverSettings",
    "parse_case",
    "parse_model",
]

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

MAX_ALTITUDE_FT = 65_616.0
"""The highest altitude a mission may fly, 20 km: where OpenConcept's 1976 standard atmosphere
(troposphere, then the isothermal lower stratosphere) stops being the atmosphere."""

MAX_SOLVER_ITERATIONS = 1000
"""The most Newton iterations a solve may take: a converging mission needs a few dozen, and each
iteration of the full mission is a linear solve of every phase."""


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
    origins : Origins
        Where each value came from (the file and line, ``--model`` or a ``--set``), for messages:
        :meth:`where`.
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
    origins: Origins | None = field(default=None, compare=False, repr=False)

    def where(self, key: str) -> str:
        """Return where the value at dotted ``key`` came from: the file and line, ``--model`` or a ``--set``."""
        return (self.origins or Origins(self.source)).where(key)

    def aircraft_inputs(self) -> dict[str, Quantity]:
        """Return the aircraft data with the overrides applied, in analysis order."""
        return {name: self.overrides.get(name, self.aircraft[name]) for name in AIRCRAFT_INPUTS}


def parse_case(table: Mapping[str, Any], source: str = "<case>", origins: Origins | None = None) -> Case:
    """Validate a raw case table and return the :class:`Case` it describes.

    A case without an ``[aircraft]`` table flies the shipped B738 data.

    Parameters
    ----------
    table : Mapping
        The raw case table.
    source : str
        The file it was read from.
    origins : Origins, optional
        Where each value came from. Default: all from ``source``.

    Raises
    ------
    CaseError
        Naming the first bad key, prefixed by where its value came from.
    """
    origins = origins if origins is not None else Origins(source)
    try:
        return _parse(table, source, origins)
    except CaseError as exc:
        raise CaseError(origins.blame(str(exc))) from None


def _parse(table: Mapping[str, Any], source: str, origins: Origins) -> Case:
    check_keys("", table, ("title", "model", "mission", "solver", "aircraft", "overrides", "optimize", "sweep", "trim"))
    title = string("title", table.get("title", ""))
    if "aircraft" in table:
        aircraft = _aircraft("aircraft", require_table("aircraft", table["aircraft"]), complete=True)
    else:
        aircraft = _default_aircraft()
    return Case(
        source=source,
        title=title,
        model=parse_model(require_table("model", table.get("model", {}))),
        mission=_mission(require_table("mission", table.get("mission", {}))),
        solver=_solver(require_table("solver", table.get("solver", {}))),
        aircraft=aircraft,
        overrides=_aircraft("overrides", require_table("overrides", table.get("overrides", {})), complete=False),
        optimize=parse_optimize(table["optimize"]) if "optimize" in table else None,
        sweep=parse_sweep(table["sweep"]) if "sweep" in table else None,
        trim=parse_trim(table["trim"]) if "trim" in table else None,
        origins=origins,
    )


def _default_aircraft() -> Mapping[str, Quantity]:
    table = read_case_table(default_case_path())
    return _aircraft("aircraft", require_table("aircraft", table.get("aircraft", {})), complete=True)


def parse_model(table: Mapping[str, Any], key: str = "model") -> ModelChoice:
    """Validate a raw ``[model]`` table (or one ``[[model.add]]`` entry, at ``key``) into a :class:`ModelChoice`.

    Raises
    ------
    CaseError
        Naming the dotted key: a name that is not a model name, an increment without a name or
        with increments of its own, a model that appears twice.
    """
    name = string(f"{key}.name", table.get("name", ModelChoice.name))
    if not name or any(not part for part in name.split("+")):
        raise CaseError(f"{key}.name must be a model name, or model names joined by '+', got {name!r}")
    # Every other key is an option of the model; the model itself rejects unknown ones by name.
    options = {k: value for k, value in table.items() if k not in ("name", "add")}
    if key != "model" and "add" in table:
        # A buildup is flat: one base and its increments, never an increment's own increments.
        raise CaseError(f"{key}.add: an increment has no increments of its own; add each one as a [[model.add]] table")
    add = table.get("add", [])
    if not isinstance(add, list):
        raise CaseError(f"model.add must be an array of tables ([[model.add]]), got {add!r}")
    increments = []
    for index, entry in enumerate(add):
        where = f"model.add[{index}]"
        entry = require_table(where, entry)
        if "name" not in entry:
            raise CaseError(f"{where} has no name (the increment model's model_name)")
        if "+" in string(f"{where}.name", entry["name"]):
            raise CaseError(f"{where}.name must be one model name, got {entry['name']!r}")
        increments.append(parse_model(entry, where))
    choice = ModelChoice(name=name, options=MappingProxyType(options), add=tuple(increments))
    names = [part for part, _ in choice.parts]
    repeated = sorted({part for part in names if names.count(part) > 1})
    if repeated:
        raise CaseError(f"model: {repeated[0]!r} appears more than once in {'+'.join(names)!r}; add each model once")
    return choice


def _mission(table: Mapping[str, Any]) -> MissionProfile:
    scalars = [f.name for f in fields(MissionProfile) if f.name != "phases"]
    check_keys("mission", table, (*scalars, *PHASES))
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
        value = number(f"mission.{name}", table.get(name, getattr(defaults, name)))
        allow_zero = name in ("loiter_altitude_ft", "loiter_duration_min")
        if value < 0.0 or (value == 0.0 and not allow_zero):
            bound = "not be negative" if allow_zero else "be positive"
            raise CaseError(f"mission.{name} must {bound}, got {value!r}")
        if name.endswith("altitude_ft") and value > MAX_ALTITUDE_FT:
            raise CaseError(
                f"mission.{name} must be at most {MAX_ALTITUDE_FT:,.0f} ft, got {value!r} (OpenConcept's standard "
                "atmosphere is the troposphere and the lower stratosphere, to 20 km)"
            )
        values[name] = value
    phases = dict(defaults.phases)
    for phase in PHASES:
        if phase in table:
            phases[phase] = _phase(f"mission.{phase}", require_table(f"mission.{phase}", table[phase]), phases[phase])
    return MissionProfile(**values, phases=MappingProxyType(phases))


def _phase(key: str, table: Mapping[str, Any], default: PhaseProfile) -> PhaseProfile:
    check_keys(key, table, ("vertical_speed_ft_min", "eas_kn"))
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
        return (number(key, value[0]), number(key, value[1]))
    constant = number(key, value)
    return (constant, constant)


def _solver(table: Mapping[str, Any]) -> SolverSettings:
    check_keys("solver", table, ("maxiter", "atol", "rtol"))
    defaults = SolverSettings()
    maxiter = integer("solver.maxiter", table.get("maxiter", defaults.maxiter), maximum=MAX_SOLVER_ITERATIONS)
    tolerances = {}
    for name in ("atol", "rtol"):
        value = number(f"solver.{name}", table.get(name, getattr(defaults, name)))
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
        # Stated in the analysis's units; any other units are converted and checked with unit tools.
        check_in_range(key, name, quantity.value, quantity.units, None)
    if complete:
        missing = [name for name in AIRCRAFT_INPUTS if name not in quantities]
        if missing:
            raise CaseError(f"{section} is missing {', '.join(missing)}")
    return MappingProxyType(quantities)


def _quantity(key: str, entry: Any, analysis_units: str | None) -> Quantity:
    """Read ``number`` (in the analysis's units) or ``{ value = number, units = "..." }``."""
    if not isinstance(entry, Mapping):
        return Quantity(number(key, entry), analysis_units)
    check_keys(key, entry, ("value", "units"))
    if "value" not in entry:
        raise CaseError(f"{key} has no value")
    units = unit_string(f"{key}.units", entry.get("units", analysis_units))
    return Quantity(number(f"{key}.value", entry["value"]), units)
