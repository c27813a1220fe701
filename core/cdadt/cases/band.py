"""A band: a range of one quantity, ``{ lower = .., upper = .., units = .. }`` in a case file.

The one band syntax of every case section that ranges over a quantity (``[optimize.design]``,
``[optimize.constraints]``, a sweep's ranges). Standard library only; whether the units fit the
quantity is for :mod:`cdadt.adapter` to check, which owns OpenMDAO's unit tools.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from cdadt.cases.errors import CaseError
from cdadt.cases.validation import check_keys, number, unit_string

__all__ = ["Band", "parse_band"]


@dataclass(frozen=True)
class Band:
    """A range of a quantity: ``lower`` and/or ``upper`` (``None``: unbounded), in ``units``.

    ``units`` ``None`` means the quantity's own units (or dimensionless).
    """

    lower: float | None
    upper: float | None
    units: str | None = None

    def contains(self, value: float) -> bool:
        """Whether ``value`` (in :attr:`units`) lies inside the band, bounds included."""
        return (self.lower is None or value >= self.lower) and (self.upper is None or value <= self.upper)


def parse_band(key: str, entry: Any, *, require: str = "both") -> Band:
    """Read ``{ lower = .., upper = .., units = .. }`` into a :class:`Band`.

    Parameters
    ----------
    key : str
        The dotted key, for messages (``optimize.design.ac|geom|wing|AR``).
    entry : Any
        The raw TOML value.
    require : {"both", "either"}
        ``both``: lower and upper must be given (a design variable, a sweep); ``either``: at
        least one of them (a constraint).

    Raises
    ------
    CaseError
        Naming ``key``: not a table, an unknown key, a missing or non-finite bound, lower not
        below upper, empty units.

    Examples
    --------
    >>> parse_band("b", {"lower": 7, "upper": 12})
    Band(lower=7.0, upper=12.0, units=None)
    >>> parse_band("b", {"upper": 36.0, "units": "m"}, require="either")
    Band(lower=None, upper=36.0, units='m')
    >>> parse_band("b", {"lower": 12, "upper": 7})
    Traceback (most recent call last):
    ...
    cdadt.cases.errors.CaseError: b: lower (12.0) must be below upper (7.0)
    """
    if not isinstance(entry, Mapping):
        raise CaseError(f"{key} must be a table {{ lower = .., upper = .., units = .. }}, got {entry!r}")
    check_keys(key, entry, ("lower", "upper", "units"))
    bounds = {
        name: None if entry.get(name) is None else number(f"{key}.{name}", entry[name]) for name in ("lower", "upper")
    }
    lower, upper = bounds["lower"], bounds["upper"]
    if require == "both" and (lower is None or upper is None):
        missing = " and ".join(name for name, value in bounds.items() if value is None)
        raise CaseError(f"{key} needs both lower and upper; {missing} missing")
    if lower is None and upper is None:
        raise CaseError(f"{key} needs a lower or an upper limit")
    if lower is not None and upper is not None and not lower < upper:
        raise CaseError(f"{key}: lower ({lower!r}) must be below upper ({upper!r})")
    return Band(lower, upper, unit_string(f"{key}.units", entry.get("units")))
