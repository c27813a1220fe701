"""The arguments every mission command shares (the model to fly, ``--set`` changes) and the loading of its case."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from cdadt.cases import LoadedCase


def add_model_and_settings(parser: argparse.ArgumentParser, *, set_examples: str) -> None:
    """Add ``--model NAME`` and the repeatable ``--set KEY=VALUE``; ``set_examples`` ends the latter's help."""
    parser.add_argument(
        "--model",
        metavar="NAME",
        help="loads model to fly, by model_name (see `cdadt models`), or a drag buildup BASE+INCREMENT+...",
    )
    parser.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"change a case value by dotted key, value in TOML syntax: {set_examples} (repeatable)",
    )


def load_from_arguments(args: argparse.Namespace, default: Path | None = None) -> LoadedCase:
    """Return the case a mission command's ``CASE``, ``--model`` and ``--set`` name, through the one loader.

    ``default`` is the case read without ``CASE`` (default: the shipped ``b738.toml``).
    """
    from cdadt.cases import load

    return load(args.case, model=args.model, settings=args.settings, default=default)
