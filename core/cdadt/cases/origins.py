"""Where each value of a case came from: the case file (and its line), ``--model`` or a ``--set``.

A message about a bad value names the place the user can fix it. ``--set
'overrides.ac|geom|wing|AR=abc'`` is blamed on that ``--set``, not on the shipped case file the
user never edited; a value read from the file is blamed on the file and the line it is on.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from cdadt.cases.errors import CaseError
from cdadt.cases.settings import parse_setting

__all__ = ["Origins", "line_of"]

_LEADING_KEY = re.compile(r"^([^\s:']+)")
_QUOTED_KEY = re.compile(r"'([A-Za-z0-9_|]+(?:\.[A-Za-z0-9_|\[\]]+)+)'")
_HEADER = re.compile(r"^\s*\[\[?\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_BARE_OR_QUOTED = r"(?:\"[^\"]*\"|'[^']*'|[A-Za-z0-9_\-|]+)"
_ASSIGNMENT = re.compile(rf"^\s*({_BARE_OR_QUOTED}(?:\s*\.\s*{_BARE_OR_QUOTED})*)\s*=")
_PART = re.compile(r"\"([^\"]*)\"|'([^']*)'|([A-Za-z0-9_\-|]+)")


def _names(name: str, message: str) -> bool:
    """Whether ``message`` names ``name`` as a word of its own (not inside a longer name)."""
    return re.search(rf"(?<![\w|]){re.escape(name)}(?![\w|])", message) is not None


def _parts(dotted: str) -> tuple[str, ...]:
    return tuple(next(group for group in match.groups() if group is not None) for match in _PART.finditer(dotted))


def line_of(text: str, key: Sequence[str]) -> int | None:
    """Return the 1-based line of ``text`` (TOML) that gives ``key``, or ``None`` if no line does.

    A key given by a table header (``[mission.climb]``) is found at the header; one given by an
    assignment, at the assignment, under whichever header it sits.

    Examples
    --------
    >>> from cdadt.cases.origins import line_of
    >>> lines = ['title = "x"', "[mission]", "num_nodes = 4", "[overrides]", '"ac|geom|wing|AR" = 9.5']
    >>> text = chr(10).join(lines)
    >>> line_of(text, ["mission", "num_nodes"]), line_of(text, ["overrides", "ac|geom|wing|AR"])
    (3, 5)
    >>> line_of(text, ["mission"]), line_of(text, ["solver"]) is None
    (2, True)
    """
    wanted = tuple(key)
    table: tuple[str, ...] = ()
    for number, line in enumerate(text.splitlines(), start=1):
        header = _HEADER.match(line)
        if header:
            table = _parts(header.group(1))
            if table == wanted:
                return number
            continue
        assignment = _ASSIGNMENT.match(line)
        if assignment and table + _parts(assignment.group(1)) == wanted:
            return number
    return None


@dataclass(frozen=True)
class Origins:
    """The origins of a case's values: a file, then ``--model`` and ``--set`` changes in order.

    Parameters
    ----------
    file : str
        The case file's name, as the user gave it (or the shipped default's path).
    given : tuple of (tuple of str, str)
        Each command-line change as (the key path it set, how the user wrote it), in the order
        applied; a later change of the same key wins.

    Examples
    --------
    >>> from cdadt.cases.origins import Origins
    >>> origins = Origins.of("case.toml", model="vortex_latice", settings=["mission.range_nmi=2500"])
    >>> origins.where("model.name"), origins.where("mission.range_nmi")
    ('--model vortex_latice', "--set 'mission.range_nmi=2500'")
    >>> origins.blame("mission.range_nmi must be positive")
    "--set 'mission.range_nmi=2500': mission.range_nmi must be positive"
    """

    file: str
    given: tuple[tuple[tuple[str, ...], str], ...] = ()

    @classmethod
    def of(cls, file: str, *, model: str | None = None, settings: Iterable[str] = ()) -> Origins:
        """Return the origins of a case read from ``file`` and changed by ``--model`` and ``--set``."""
        given: list[tuple[tuple[str, ...], str]] = []
        if model is not None:
            given.append((("model",), f"--model {model}"))
        for setting in settings:
            try:
                path = tuple(parse_setting(setting)[0])
            except CaseError:  # refused when it is applied, with its own message
                path = tuple(setting.partition("=")[0].strip().split("."))
            given.append((path, f"--set {setting!r}"))
        return cls(file, tuple(given))

    def where(self, key: str) -> str:
        """Return where the value at dotted ``key`` came from: a ``--set``, ``--model`` or the file and line."""
        parts = tuple(part for part in re.split(r"[.\[\]]", key) if part and not part.isdigit())
        for path, written in reversed(self.given):
            if parts[: len(path)] == path:
                return written
        line = self._line(parts)
        return f"{self.file}, line {line}" if line is not None else self.file

    def blame(self, message: str) -> str:
        """Prefix ``message`` with where the key it is about came from.

        The key is the one the message starts with (``mission.num_nodes must be ...``), or a quoted
        one (``unknown key 'optimize.start'``), or a name under the leading key that the message
        names (``model: ... spanwise_panels must be >= 1``); one given on the command line wins.
        """
        leading = _LEADING_KEY.match(message)
        keys = [leading.group(1)] if leading else []
        keys += [quoted.group(1) for quoted in _QUOTED_KEY.finditer(message)]
        if keys:
            # "model: ... spanwise_panels must be >= 1": a key under the leading one that the message
            # names is more specific than the leading one, so it is tried first.
            keys[:0] = [
                ".".join(path)
                for path, _ in self.given
                if len(path) > 1 and ".".join(path[:-1]) == keys[0] and _names(path[-1], message)
            ]
        places = [self.where(key) for key in keys]
        given = [place for place in places if place.startswith("--")]
        located = [place for place in places if place != self.file]
        return f"{(given or located or [self.file])[0]}: {message}"

    def _line(self, parts: tuple[str, ...]) -> int | None:
        try:
            text = Path(self.file).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return None
        # The deepest key the file gives: a message about mission.climb.eas_kn[1] is at eas_kn.
        for depth in range(len(parts), 0, -1):
            line = line_of(text, parts[:depth])
            if line is not None:
                return line
        return None
