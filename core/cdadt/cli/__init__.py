"""The ``cdadt`` command line: one module per subcommand, each adding its own parser.

Errors reach the user as one line on stderr (``cdadt: error: ...``); ``--debug`` shows the
traceback instead. Subcommands import their heavy dependencies only when they run, so
``cdadt --version`` stays instant.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Sequence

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
"""Each module provides ``add_parser(subparsers)`` and sets ``func(args) -> int`` on its parser."""


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser for ``cdadt`` and every subcommand."""
    parser = argparse.ArgumentParser(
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
    parser = build_parser()
    args = parser.parse_args(argv)
    args.command_line = list(sys.argv[1:] if argv is None else argv)  # what a result's provenance names
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    # SIGINT and SIGTERM end every command with 130 or 143 once its cleanup has run, even when a
    # library swallows the KeyboardInterrupt (see cdadt._interrupts).
    with stop_on_signals() as stop:
        try:
            status = _dispatch(args)
        except (KeyboardInterrupt, Terminated) as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
        else:
            if stop.received is None:
                return status
            signum = stop.received  # the run went on: something swallowed the interrupt
        print(f"cdadt: {'interrupted' if signum == signal.SIGINT else 'terminated'}", file=sys.stderr)
        return exit_status(signum)


def _dispatch(args: argparse.Namespace) -> int:
    try:
        return int(args.func(args))
    except Exception as exc:
        if args.debug:
            raise
        print(f"cdadt: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
