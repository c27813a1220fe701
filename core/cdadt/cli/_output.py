"""What a command puts on standard output under ``--json``: exactly one JSON document, whatever happens.

A command prints its result through :meth:`Output.document`. If it cannot (a refused argument,
an error, a signal), :func:`cdadt.cli.main` prints the command's refusal document instead: the
keys of its result document, ``null``, and ``error`` saying why. Anything else written to
standard output while a ``--json`` command runs (a library's notes, solver output) goes to
standard error.
"""

from __future__ import annotations

import argparse
import json
import math
import threading
from collections.abc import Callable
from typing import Any, TextIO

__all__ = ["Output", "Refused", "StdoutError", "checked", "json_safe", "refused_arguments"]


class Output:
    """A command's standard output: text, or under ``--json`` one JSON document (and only one).

    Parameters
    ----------
    stream : TextIO
        The real standard output.
    as_json : bool
        Whether the command was given ``--json``.

    Attributes
    ----------
    silent : bool
        Set on the MPI ranks other than 0, which print no document of their own.
    printed : bool
        Whether the document has been printed.
    """

    def __init__(self, stream: TextIO, as_json: bool) -> None:
        self.stream = stream
        self.as_json = as_json
        self.silent = False
        self.printed = False
        # The main thread and a stopped process's last words (another thread) may both print.
        self._lock = threading.Lock()

    def document(self, document: Any, *, indent: int | None = None) -> None:
        """Print ``document`` as JSON (non-finite numbers as ``null``), unless one was printed already.

        Safe to call from two threads: one document is printed. A call that finds another thread
        printing for more than a second (a reader that stopped reading) gives up.
        """
        if not self._lock.acquire(timeout=1.0):
            return
        try:
            if self.printed or self.silent:
                return
            self.printed = True
            text = json.dumps(json_safe(document), indent=indent, allow_nan=False)
            try:
                print(text, file=self.stream, flush=True)
            except BrokenPipeError:
                raise
            except OSError as exc:  # a full device: say that it was standard output that failed
                message = f"the result cannot be written to standard output: {exc.strerror}"
                raise StdoutError(exc.errno, message) from None
        finally:
            self._lock.release()


class StdoutError(OSError):
    """Standard output could not take the result (a full device, an I/O error)."""


def json_safe(value: Any) -> Any:
    """Return ``value`` with every non-finite float replaced by ``None`` (NaN is not JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(item) for item in value]
    return value


class Refused:
    """An option value a converter refused: reported by the command as a refusal (exit 1), not a usage error."""

    def __init__(self, option: str, text: str, message: str) -> None:
        self.option = option
        self.text = text
        self.message = message


def checked(option: str, convert: Callable[[str], Any]) -> Callable[[str], Any]:
    """Wrap an argparse ``type`` so that a value it refuses becomes a :class:`Refused`, not exit status 2.

    argparse ends the process with status 2 on a bad value; the documented refusal of a bad
    value is status 1 with the command's JSON document, which :func:`cdadt.cli.main` gives.
    """

    def converter(text: str) -> Any:
        try:
            return convert(text)
        except (argparse.ArgumentTypeError, TypeError, ValueError) as exc:
            message = str(exc) if isinstance(exc, argparse.ArgumentTypeError) else f"invalid value {text!r}"
            return Refused(option, text, message)

    converter.__name__ = getattr(convert, "__name__", "value")
    return converter


def refused_arguments(args: argparse.Namespace) -> str | None:
    """Return the message for the first option value of ``args`` a :func:`checked` converter refused."""
    for value in vars(args).values():
        values = value if isinstance(value, list) else [value]
        for item in [item for entry in values for item in (entry if isinstance(entry, list) else [entry])]:
            if isinstance(item, Refused):
                return f"argument {item.option}: {item.message}"
    return None
