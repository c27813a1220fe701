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
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from cdadt.cases.errors import CaseError
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.validation import check_band, check_keys, integer, number, positive, require_table, unit_string
from cdadt.schema import RESULT_KEYS, SPAN_KEY

__all__ = [
    "DESIGNS",
    "MAX_POINTS",
    "MAX_SEED",
    "RESULTS",
    "SweepBand",
    "SweepLimits",
    "SweepSettings",
    "check_seed",
    "parse_sweep",
    "parse_vary",
    "with_command_line",
]

DESIGNS = ("full_factorial", "lhs", "list")
"""The designs a sweep can fly: every combination, a Latin hypercube, an explicit list."""

RESULTS = (*RESULT_KEYS, SPAN_KEY)
"""The numbers recorded at every point (``cdadt run``'s summary plus the span), any of which ``--plot`` shows."""

MAX_POINTS = 100_000
"""The most points a sweep may have: each is a whole sizing mission, and the design is expanded
(and its plan written) before the first one flies."""

MAX_SEED = 2**32 - 1
"""The largest Latin-hypercube seed (numpy's random generator takes 32 bits)."""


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
        names = [band.name for band in self.bands]
        repeated = sorted({name for name in names if names.count(name) > 1})
        if repeated:
            raise CaseError(f"{repeated[0]} is varied more than once; give each input one band")
        if self.design == "lhs":
            if self.samples is None:
                raise CaseError("sweep.design 'lhs' needs sweep.samples (or --samples lhs:N)")
            for band in self.bands:
                if band.lower is None or band.upper is None or band.values is not None:
                    raise CaseError(f"sweep.vary.{band.name}: a Latin hypercube samples lower..upper; give both")
                if band.n is not None:
                    raise CaseError(
                        f"sweep.vary.{band.name}: n = {band.n} is a number of levels, which a Latin hypercube "
                        f"does not have (it draws {self.samples} samples); give lower and upper only"
                    )
            count = self.samples
        else:
            if self.samples is not None or self.seed is not None:
                raise CaseError(f"sweep.samples and sweep.seed are for design 'lhs', not {self.design!r}")
            count = math.prod(len(band.levels()) for band in self.bands)
        if self.design == "list":
            lengths = {band.name: len(band.values or ()) for band in self.bands}
            if any(band.values is None for band in self.bands) or len(set(lengths.values())) != 1:
                raise CaseError(
                    f"sweep.design 'list' needs values lists of one length for every variable, got {lengths}"
                )
            count = next(iter(lengths.values()))
        if count > MAX_POINTS:
            raise CaseError(f"the sweep has {count:,} points, more than the {MAX_POINTS:,} a sweep may fly")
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
    table = require_table("sweep", table)
    check_keys("sweep", table, ("design", "samples", "seed", "result", "record", "vary", "limits"))
    design = table.get("design", SweepSettings.design)
    if design not in DESIGNS:
        raise CaseError(f"sweep.design must be one of {', '.join(DESIGNS)}, got {design!r}")
    result = table.get("result", SweepSettings.result)
    if result not in RESULTS:
        raise CaseError(f"sweep.result must be one of {', '.join(RESULTS)}, got {result!r}")
    record = table.get("record", SweepSettings.record)
    if not isinstance(record, str) or not record.strip():
        raise CaseError(f"sweep.record must be a file name, got {record!r}")
    vary = require_table("sweep.vary", table.get("vary", {}))
    bands = tuple(_band(name, entry) for name, entry in vary.items())
    limits_table = require_table("sweep.limits", table.get("limits", {}))
    check_keys("sweep.limits", limits_table, ("tofl_m", "span_m"))
    limits = SweepLimits(**{key: positive(f"sweep.limits.{key}", value) for key, value in limits_table.items()})
    return SweepSettings(
        design=design,
        bands=bands,
        samples=None if "samples" not in table else integer("sweep.samples", table["samples"], maximum=MAX_POINTS),
        seed=None if "seed" not in table else check_seed("sweep.seed", table["seed"]),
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
    if not separator or len(parts) not in (2, 3) or not name.strip():
        raise CaseError(f"--vary expects NAME=LOW:HIGH:N or NAME=LOW:HIGH, got {text!r}")
    entry: dict[str, Any] = {}
    for key, part in zip(("lower", "upper"), parts, strict=False):
        try:
            entry[key] = float(part)
        except ValueError:
            raise CaseError(f"--vary {name.strip()}: {key} must be a number, got {part!r}") from None
    if len(parts) == 3:
        try:
            entry["n"] = int(parts[2])
        except ValueError:
            raise CaseError(f"--vary {name.strip()}: N must be a whole number of levels, got {parts[2]!r}") from None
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
    if seed is not None:
        check_seed("--seed", seed)
    if samples is not None:
        changes.update(design="lhs", samples=integer("--samples lhs:N", samples, maximum=MAX_POINTS), seed=seed)
        if not bands:
            # The case's bands, written for its own design: their levels mean nothing to a Latin
            # hypercube, which samples lower..upper. (An N given with --vary beside --samples is refused.)
            changes["bands"] = tuple(replace(band, n=None) for band in settings.bands)
    elif seed is not None:
        raise CaseError("--seed is for a Latin hypercube: give --samples lhs:N too")
    if record is not None:
        changes["record"] = record
    return replace(settings, **changes)


def check_seed(key: str, value: Any) -> int:
    """Return ``value`` if it is a Latin-hypercube seed: an integer from 0 to :data:`MAX_SEED`."""
    return integer(key, value, minimum=0, maximum=MAX_SEED)


def _band(name: str, entry: Any, where: str = "sweep.vary.") -> SweepBand:
    key = f"{where}{name}"
    if name not in AIRCRAFT_INPUTS:
        raise CaseError(f"{key}: {name!r} is not an aircraft input; the inputs are: {', '.join(AIRCRAFT_INPUTS)}")
    entry = require_table(key, entry)
    check_keys(key, entry, ("lower", "upper", "n", "values", "units"))
    units = unit_string(f"{key}.units", entry.get("units", AIRCRAFT_INPUTS[name]))
    if "values" in entry:
        if any(bound in entry for bound in ("lower", "upper", "n")):
            raise CaseError(f"{key}: give values or lower/upper/n, not both")
        values = entry["values"]
        if not isinstance(values, list) or not values:
            raise CaseError(f"{key}.values must be a non-empty list of numbers, got {values!r}")
        if len(values) > MAX_POINTS:
            raise CaseError(f"{key}.values has {len(values):,} values, more than the {MAX_POINTS:,} a sweep may fly")
        band = SweepBand(name, units, values=tuple(number(f"{key}.values", v) for v in values))
        check_band(key, name, band.values, _stated(band), None)
        return band
    if "lower" not in entry or "upper" not in entry:
        raise CaseError(f"{key} needs lower and upper (and n), or values")
    lower, upper = number(f"{key}.lower", entry["lower"]), number(f"{key}.upper", entry["upper"])
    if not lower < upper:
        raise CaseError(f"{key}: lower must be below upper, got lower={lower!r}, upper={upper!r}")
    n = None
    if "n" in entry:
        # Two levels at least: lower and upper are both flown (one value is a list: values = [x]).
        n = integer(f"{key}.n", entry["n"], minimum=2, maximum=MAX_POINTS, why="lower and upper are both levels")
    band = SweepBand(name, units, lower=lower, upper=upper, n=n)
    check_band(key, name, (lower, upper), _stated(band), None)
    return band


def _stated(band: SweepBand) -> str | None:
    """Return the band's units as a case states them: ``None`` for the analysis's own."""
    return None if band.units == AIRCRAFT_INPUTS[band.name] else band.units
