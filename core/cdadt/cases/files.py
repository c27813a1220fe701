"""Reading a case file: a regular TOML file of bounded size and nesting, or a :class:`CaseError` saying why not.

A case file is a few kilobytes of text. What is not (``/dev/zero``, a FIFO, a directory, a
megabyte of anything, tables nested thousands deep) is refused by name before it can hang the
command, exhaust its memory or overflow the parser's stack.
"""

from __future__ import annotations

import os
import stat
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from cdadt.cases.errors import CaseError

__all__ = ["MAX_CASE_BYTES", "MAX_NESTING", "check_nesting", "default_case_path", "read_case_table"]

DEFAULT_CASE = "b738.toml"
"""The case shipped inside this package, run by ``cdadt run`` without an argument."""

MAX_CASE_BYTES = 1 << 20
"""The largest case file read (1 MiB): the shipped B738 case, every aircraft input stated, is 3 kB."""

MAX_NESTING = 16
"""The deepest nesting of tables and arrays a case may have; the shipped cases' deepest is 4."""


def default_case_path() -> Path:
    """Return the path of the shipped default case, ``b738.toml``."""
    return Path(str(resources.files("cdadt.cases").joinpath(DEFAULT_CASE)))


def read_case_table(path: str | Path | None = None) -> dict[str, Any]:
    """Return the raw TOML table of a case file (default: the shipped B738 case).

    Raises
    ------
    CaseError
        If the file does not exist, is not a regular file (a directory, a device, a FIFO), is
        larger than :data:`MAX_CASE_BYTES`, is not UTF-8 text, is not valid TOML or nests
        deeper than :data:`MAX_NESTING`.
    """
    if path is not None and not str(path).strip():
        raise CaseError(f"the case file name is empty, got {str(path)!r}")
    path = default_case_path() if path is None else Path(path)
    named = f"case file {str(path)!r}"
    data = _read_bytes(path, named)
    try:
        # utf-8-sig: an editor's byte-order mark before the first key is not a TOML error.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CaseError(f"{named} is not a UTF-8 text file (byte {exc.start}): not TOML") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{named} is not valid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(f"{named} nests tables or arrays too deeply (at most {MAX_NESTING} levels)") from None
    check_nesting(table, named)
    return table


def check_nesting(value: Any, where: str) -> None:
    """Refuse ``value`` if its tables and arrays nest deeper than :data:`MAX_NESTING` (no recursion)."""
    pending = [(value, 0)]
    while pending:
        item, depth = pending.pop()
        if depth > MAX_NESTING:
            raise CaseError(f"{where} nests tables or arrays too deeply (at most {MAX_NESTING} levels)")
        if isinstance(item, Mapping):
            pending.extend((child, depth + 1) for child in item.values())
        elif isinstance(item, list):
            pending.extend((child, depth + 1) for child in item)


def _read_bytes(path: Path, named: str) -> bytes:
    # O_NONBLOCK: opening a FIFO for reading must not wait for a writer before it can be refused.
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise CaseError(f"{named} does not exist") from None
    except ValueError as exc:  # an embedded NUL byte
        raise CaseError(f"{named} is not a file name: {exc}") from None
    except OSError as exc:
        raise CaseError(f"{named} cannot be read: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(descriptor).st_mode
        if stat.S_ISDIR(mode):
            raise CaseError(f"{named} is a directory; give a TOML file")
        if not stat.S_ISREG(mode):
            raise CaseError(f"{named} is not a regular file (a device, FIFO or socket); give a TOML file")
        os.set_blocking(descriptor, True)
        chunks, size = [], 0
        while size <= MAX_CASE_BYTES:
            chunk = os.read(descriptor, MAX_CASE_BYTES + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > MAX_CASE_BYTES:
            raise CaseError(f"{named} is larger than {MAX_CASE_BYTES // 1024} KiB: not a case file")
        return b"".join(chunks)
    except OSError as exc:
        raise CaseError(f"{named} cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(descriptor)
