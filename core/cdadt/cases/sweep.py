"""The ``[sweep]`` section of a case file: which aircraft inputs a trade study varies, and how.

A band is written as in ``[optimize.design]`` (``{ lower = .., upper = .., units = .. }``) plus
the number of levels ``n``, or as an explicit ``values`` list::

    [sweep]
    design = "full_factorial"        # or "lhs" (Latin hypercube) or "list"
    samples = 16                     # lhs: number of points
    seed = 0                         # lhs: random seed (default: none, the points are recorded)
    result = "block_fuel_kg"         # what --plot shows
    record = "sweep.db"              # the OpenMDAO record (default: sweep.db)

    [sweep.vary]
    "ac|geom|wing|S_ref" = { lower = 110.0, upper = 140.0, n = 4, units = "m**2" }
    "ac|geom|wing|AR" = { values = [8.0, 9.45, 11.0] }

    [sweep.limits]                   # drawn on the plot; a point beyond one is infeasible
    tofl_m = 2000.0
    span_m = 36.0

``full_factorial`` flies every combination of the levels, ``lhs`` draws ``samples`` points in the
``lower``..``upper`` box and ``list`` flies the i-th value of every variable together (all
``values`` lists of one length). Standard library only, like the rest of :mod:`cdadt.cases`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from cdadt.cases.case import CaseError
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.schema import RESULT_KEYS, SPAN_KEY

__all__ = [
    "DESIGNS",
    "RESULTS",
    "SweepBand",
    "SweepLimits",
    "SweepSettings",
    "parse_sweep",
    "parse_vary",
    "with_command_line",
]

DESIGNS = ("full_factorial", "lhs", "list")
"""The designs a sweep can fly: every combination, a Latin hypercube, an explicit list."""

RESULTS = (*RESULT_KEYS, SPAN_KEY)
"""The numbers recorded at every point (``cdadt run``'s summary plus the span), any of which ``--plot`` shows."""


@dataclass(frozen=True)
class SweepBand:
    """How one aircraft input varies: ``n`` levels from ``lower`` to ``upper``, or explicit ``values``.

    ``units`` is that of every number of the band (default: the analysis's units of the input).
    """

    name: str
    units: str | None
    lower: float | None = None
    upper: float | None = None
    n: int | None = None
    values: tuple[float, ...] | None = None

    def levels(self) -> tuple[float, ...]:
        """Return the values a full-factorial or list design flies, in order."""
        if self.values is not None:
            return self.values
        if self.n is None or self.lower is None or self.upper is None:
            raise CaseError(f"sweep.vary.{self.name} needs n (the number of levels) or values")
        if self.n == 1:
            return (self.lower,)
        step = (self.upper - self.lower) / (self.n - 1)
        return (*tuple(self.lower + i * step for i in range(self.n - 1)), self.upper)


@dataclass(frozen=True)
class SweepLimits:
    """The constraints a point must meet to be feasible: balanced field length and wing span."""

    tofl_m: float = 2000.0
    span_m: float = 36.0  # ICAO aerodrome reference code C, the B737's gate box


@dataclass(frozen=True)
class SweepSettings:
    """A validated ``[sweep]`` section (or the same settings from the command line)."""

    design: str = "full_factorial"
    bands: tuple[SweepBand, ...] = ()
    samples: int | None = None
    seed: int | None = None
    result: str = "block_fuel_kg"
    record: str = "sweep.db"
    limits: SweepLimits = field(default_factory=SweepLimits)

    def validated(self) -> SweepSettings:
        """Return ``self`` after checking the bands fit the design.

        Raises
        ------
        CaseError
            Naming the band or setting that does not fit.
        """
        if not self.bands:
            raise CaseError("a sweep needs at least one variable (sweep.vary or --vary NAME=LOW:HIGH:N)")
        if self.design == "lhs":
            if self.samples is None:
                raise CaseError("sweep.design 'lhs' needs sweep.samples (or --samples lhs:N)")
            for band in self.bands:
                if band.lower is None or band.upper is None or band.values is not None:
                    raise CaseError(f"sweep.vary.{band.name}: a Latin hypercube samples lower..upper; give both")
        else:
            if self.samples is not None or self.seed is not None:
                raise CaseError(f"sweep.samples and sweep.seed are for design 'lhs', not {self.design!r}")
            for band in self.bands:
                band.levels()
        if self.design == "list":
            lengths = {band.name: len(band.values or ()) for band in self.bands}
            if any(band.values is None for band in self.bands) or len(set(lengths.values())) != 1:
                raise CaseError(
                    f"sweep.design 'list' needs values lists of one length for every variable, got {lengths}"
                )
        return self


def parse_sweep(table: Any) -> SweepSettings:
    """Validate a raw ``[sweep]`` table and return its :class:`SweepSettings`.

    The bands are checked here (names, numbers, order); whether they fit the design is checked
    by :meth:`SweepSettings.validated` once command-line options have been applied.

    Raises
    ------
    CaseError
        Naming the dotted key (``sweep.vary.ac|geom|wing|AR.n``) and what is allowed.
    """
    table = _table("sweep", table)
    _check_keys("sweep", table, ("design", "samples", "seed", "result", "record", "vary", "limits"))
    design = table.get("design", SweepSettings.design)
    if design not in DESIGNS:
        raise CaseError(f"sweep.design must be one of {', '.join(DESIGNS)}, got {design!r}")
    result = table.get("result", SweepSettings.result)
    if result not in RESULTS:
        raise CaseError(f"sweep.result must be one of {', '.join(RESULTS)}, got {result!r}")
    record = table.get("record", SweepSettings.record)
    if not isinstance(record, str) or not record.strip():
        raise CaseError(f"sweep.record must be a file name, got {record!r}")
    vary = _table("sweep.vary", table.get("vary", {}))
    bands = tuple(_band(name, entry) for name, entry in vary.items())
    limits_table = _table("sweep.limits", table.get("limits", {}))
    _check_keys("sweep.limits", limits_table, ("tofl_m", "span_m"))
    limits = SweepLimits(**{key: _positive(f"sweep.limits.{key}", value) for key, value in limits_table.items()})
    return SweepSettings(
        design=design,
        bands=bands,
        samples=None if "samples" not in table else _count("sweep.samples", table["samples"]),
        seed=None if "seed" not in table else _seed("sweep.seed", table["seed"]),
        result=result,
        record=record,
        limits=limits,
    )


def parse_vary(text: str) -> SweepBand:
    """Read ``--vary NAME=LOW:HIGH:N`` (``NAME=LOW:HIGH`` for a Latin hypercube), in the analysis's units.

    Raises
    ------
    CaseError
        If the text is not of that form or a number is bad.

    Examples
    --------
    >>> from cdadt.cases.sweep import parse_vary
    >>> parse_vary("ac|geom|wing|AR=8:11:4")
    SweepBand(name='ac|geom|wing|AR', units=None, lower=8.0, upper=11.0, n=4, values=None)
    """
    name, separator, spec = text.partition("=")
    parts = spec.split(":")
    if not separator or len(parts) not in (2, 3):
        raise CaseError(f"--vary expects NAME=LOW:HIGH:N or NAME=LOW:HIGH, got {text!r}")
    entry: dict[str, Any] = {}
    for key, part in zip(("lower", "upper", "n"), parts, strict=False):
        try:
            entry[key] = int(part) if key == "n" else float(part)
        except ValueError:
            raise CaseError(f"--vary {name.strip()}: {key} must be a number, got {part!r}") from None
    return _band(name.strip(), entry, where="--vary ")


def with_command_line(
    settings: SweepSettings,
    *,
    bands: Sequence[SweepBand] = (),
    samples: int | None = None,
    seed: int | None = None,
    record: str | None = None,
) -> SweepSettings:
    """Return ``settings`` with command-line options applied: ``--vary`` bands replace the case's."""
    changes: dict[str, Any] = {}
    if bands:
        changes["bands"] = tuple(bands)
    if samples is not None:
        changes.update(design="lhs", samples=samples, seed=seed)
    elif seed is not None:
        raise CaseError("--seed is for a Latin hypercube: give --samples lhs:N too")
    if record is not None:
        changes["record"] = record
    return replace(settings, **changes)


def _band(name: str, entry: Any, where: str = "sweep.vary.") -> SweepBand:
    key = f"{where}{name}"
    if name not in AIRCRAFT_INPUTS:
        raise CaseError(f"{key}: {name!r} is not an aircraft input; the inputs are: {', '.join(AIRCRAFT_INPUTS)}")
    entry = _table(key, entry)
    _check_keys(key, entry, ("lower", "upper", "n", "values", "units"))
    units = entry.get("units", AIRCRAFT_INPUTS[name])
    if units is not None and (not isinstance(units, str) or not units.strip()):
        raise CaseError(f"{key}.units must be a unit string, got {units!r}")
    if "values" in entry:
        if any(bound in entry for bound in ("lower", "upper", "n")):
            raise CaseError(f"{key}: give values or lower/upper/n, not both")
        values = entry["values"]
        if not isinstance(values, list) or not values:
            raise CaseError(f"{key}.values must be a non-empty list of numbers, got {values!r}")
        return SweepBand(name, units, values=tuple(_number(f"{key}.values", v) for v in values))
    if "lower" not in entry or "upper" not in entry:
        raise CaseError(f"{key} needs lower and upper (and n), or values")
    lower, upper = _number(f"{key}.lower", entry["lower"]), _number(f"{key}.upper", entry["upper"])
    if not lower < upper:
        raise CaseError(f"{key}: lower must be below upper, got lower={lower!r}, upper={upper!r}")
    n = None if "n" not in entry else _count(f"{key}.n", entry["n"])
    return SweepBand(name, units, lower=lower, upper=upper, n=n)


def _check_keys(where: str, table: Mapping[str, Any], allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            raise CaseError(f"unknown key {where}.{key!s}; allowed here: {', '.join(allowed)}")


def _table(key: str, value: Any) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise CaseError(f"{key} must be a table, got {value!r}")
    return value


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise CaseError(f"{key} must be a finite number, got {value!r}")
    return float(value)


def _positive(key: str, value: Any) -> float:
    number = _number(key, value)
    if number <= 0.0:
        raise CaseError(f"{key} must be positive, got {number!r}")
    return number


def _count(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise CaseError(f"{key} must be a positive integer, got {value!r}")
    return value


def _seed(key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise CaseError(f"{key} must be a non-negative integer, got {value!r}")
    return value
