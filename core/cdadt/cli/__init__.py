"""The ``cdadt`` command line: one module per subcommand, each adding its own parser.

Errors reach the user as one line on stderr (``cdadt: error: ...``); ``--debug`` shows the
traceback instead. Subcommands import their heavy dependencies only when they run, so
``cdadt --version`` stays instant.

Exit status: what each command documents (0 success, 1 refused or failed, ...), 130 on SIGINT,
143 on SIGTERM, and 2 for a command line argparse cannot parse (an unknown option, a missing
value). A value an option refuses (``--jobs 0``) is a refusal: 1. Under ``--json`` every one of
these prints exactly one JSON document on stdout (see :mod:`cdadt.cli._output`).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

from cdadt import __version__
from cdadt._interrupts import Terminated, exit_status, stop_on_signals
from cdadt.cli import (
    check_command,
    doctor_command,
    models_command,
    new_model_command,
    optimize_command,
    polar_command,
    run_command,
    sweep_command,
)
from cdadt.cli._output import Output, StdoutError, refused_arguments

SUBCOMMANDS = (
    models_command,
    new_model_command,
    run_command,
    check_command,
    polar_command,
    optimize_command,
    sweep_command,
    doctor_command,
)
"""Each module provides ``add_parser(subparsers)`` and sets ``func(args) -> int`` on its parser
(and ``refusal(args, error) -> dict``, its ``--json`` document when it cannot give its result)."""

USAGE_ERROR = 2
"""Exit status of a command line that cannot be parsed (argparse's)."""

DASHED_VALUES = frozenset({"--wing"})
"""Options whose value may start with ``-`` without being a number argparse recognises (``-124,9,25,0.2``)."""


class UsageError(Exception):
    """A command line argparse could not parse, raised instead of argparse's ``exit(2)``."""

    def __init__(self, parser: argparse.ArgumentParser, message: str) -> None:
        super().__init__(message)
        self.parser = parser
        self.message = message


class _Parser(argparse.ArgumentParser):
    """An argument parser that raises :class:`UsageError`, so that ``--json`` still gets its document."""

    def error(self, message: str) -> NoReturn:
        """Raise :class:`UsageError` (argparse would print the usage and exit 2)."""
        raise UsageError(self, message)


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser for ``cdadt`` and every subcommand."""
    parser = _Parser(
        prog="cdadt",
        description="Aerodynamic loads models with exact derivatives, flown in OpenConcept missions.",
    )
    parser.add_argument("--version", action="version", version=f"cdadt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show full tracebacks on errors")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in SUBCOMMANDS:
        module.add_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cdadt`` with ``argv`` and return the exit status."""
    argv = _attach_dashed_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        exc.parser.print_usage(sys.stderr)
        print(f"{exc.parser.prog}: error: {exc.message}", file=sys.stderr)
        if _wants_json(argv):
            Output(sys.stdout, True).document({"error": exc.message})
        return USAGE_ERROR
    args.command_line = list(argv)  # what a result's provenance names
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return USAGE_ERROR
    output = args.output = Output(sys.stdout, bool(getattr(args, "json", False)))
    args.argv = argv  # what --jobs runs again on each MPI rank
    # SIGINT and SIGTERM end every command with 130 or 143 once its cleanup has run, even when a
    # library swallows the KeyboardInterrupt (see cdadt._interrupts).
    with stop_on_signals() as stop:
        # Ended after the grace period (native code that does not return): the document still goes out.
        stop.last_words = lambda signum: _refusal_document(args, output, _stopped_by(signum))
        try:
            # Under --json only the document may reach stdout: everything else printed goes to stderr.
            with contextlib.redirect_stdout(sys.stderr) if output.as_json else contextlib.nullcontext():
                status, error = _dispatch(args)
        except (KeyboardInterrupt, Terminated) as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
        else:
            if stop.received is None:
                _refusal_document(args, output, error or "the command gave no result")
                return status
            signum = stop.received  # the run went on: something swallowed the interrupt
        print(f"cdadt: {_stopped_by(signum).split()[0]}", file=sys.stderr)
        _refusal_document(args, output, _stopped_by(signum))
        return exit_status(signum)


def _stopped_by(signum: int) -> str:
    """Return what stopped the command: ``interrupted by SIGINT`` or ``terminated by SIGTERM``."""
    stopped = "interrupted" if signum == signal.SIGINT else "terminated"
    return f"{stopped} by {signal.Signals(signum).name}"


def _dispatch(args: argparse.Namespace) -> tuple[int, str | None]:
    try:
        refused = refused_arguments(args)
        if refused is not None:
            raise ValueError(refused)
        return int(args.func(args)), None
    except BrokenPipeError:
        if args.debug:
            raise
        # The reader went away (`| head`): nothing more can be said there, or at exit.
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), args.output.stream.fileno())
        print("cdadt: standard output was closed before the result was written", file=sys.stderr)
        args.output.printed = True
        return 1, None
    except StdoutError as exc:
        args.output.printed = True  # no second document where the first could not go
        return _failed(args, exc)
    except Exception as exc:
        return _failed(args, exc)


def _failed(args: argparse.Namespace, exc: Exception) -> tuple[int, str | None]:
    if args.debug:
        raise exc
    print(f"cdadt: error: {exc}", file=sys.stderr)
    return 1, str(exc)


def _refusal_document(args: argparse.Namespace, output: Output, error: str) -> None:
    """Under ``--json``, print the command's document for a run that gave none."""
    if not output.as_json or output.printed or output.silent:
        return
    refusal = getattr(args, "refusal", None)
    document: dict[str, Any] = {"error": error} if refusal is None else refusal(args, error)
    output.document(document)


def _wants_json(argv: Sequence[str]) -> bool:
    return "--json" in argv[: argv.index("--")] if "--" in argv else "--json" in argv


def _attach_dashed_values(argv: list[str]) -> list[str]:
    """Join ``--wing -124,9,25,0.2`` into ``--wing=-124,9,25,0.2``, so that argparse reads it as a value."""
    joined: list[str] = []
    index = 0
    while index < len(argv):
        token = argv[index]
        if token in DASHED_VALUES and index + 1 < len(argv) and argv[index + 1].startswith("-"):
            following = argv[index + 1]
            if not following.startswith("--"):
                joined.append(f"{token}={following}")
                index += 2
                continue
        joined.append(token)
        index += 1
    return joined


if __name__ == "__main__":
    sys.exit(main())
