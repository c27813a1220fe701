"""Command-line changes to a case: ``--set KEY=VALUE`` with a dotted key and a TOML value.

``mission.range_nmi=2500`` sets a number, ``mission.climb.eas_kn=[230, 250]`` a list and
``'overrides.ac|geom|wing|AR=10'`` an override; ``model.NAME=VALUE`` sets an option of the model.
A value that is not valid TOML is taken as a string (``--model``-style names such as
``model.name=vortex_lattice`` need no quotes), and the case's own validation then judges it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, MutableMapping
from typing import Any

from cdadt.cases.errors import CaseError
from cdadt.cases.files import MAX_NESTING

__all__ = ["apply_setting", "apply_settings", "parse_setting"]


def parse_setting(setting: str) -> tuple[list[str], Any]:
    """Split ``KEY=VALUE`` into the key path and the parsed value.

    Raises
    ------
    CaseError
        If there is no ``=`` or the key is empty or has an empty part.

    Examples
    --------
    >>> parse_setting("mission.range_nmi=2500")
    (['mission', 'range_nmi'], 2500)
    >>> parse_setting("overrides.ac|geom|wing|AR=10.5")
    (['overrides', 'ac|geom|wing|AR'], 10.5)
    """
    key, separator, text = setting.partition("=")
    key = key.strip()
    if not separator or not key:
        raise CaseError(f"--set expects KEY=VALUE, got {setting!r}")
    path = key.split(".")
    if any(not part for part in path):
        raise CaseError(f"--set key {key!r} has an empty part")
    return path, _value(text.strip())


def apply_setting(table: MutableMapping[str, Any], setting: str) -> None:
    """Apply one ``KEY=VALUE`` to a raw case table, creating intermediate tables as needed."""
    path, value = parse_setting(setting)
    where = table
    for depth, part in enumerate(path[:-1]):
        child = where.setdefault(part, {})
        if not isinstance(child, MutableMapping):
            raise CaseError(f"--set {'.'.join(path)}: {'.'.join(path[: depth + 1])} is not a table")
        where = child
    where[path[-1]] = value


def apply_settings(table: MutableMapping[str, Any], settings: Iterable[str]) -> None:
    """Apply several ``KEY=VALUE`` settings in order; a later one wins."""
    for setting in settings:
        apply_setting(table, setting)


def _value(text: str) -> Any:
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text
    except RecursionError:
        raise CaseError(f"--set value nests tables or arrays too deeply (at most {MAX_NESTING} levels)") from None
