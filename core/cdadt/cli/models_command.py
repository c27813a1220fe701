"""``cdadt models``: list the installed loads models and whether each one loads."""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``models`` subcommand."""
    parser = subparsers.add_parser("models", help="list the installed loads models")
    parser.add_argument("--json", action="store_true", help="print a JSON array instead of a table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """List the models; exit 1 when any plugin is broken."""
    from cdadt.cli._table import format_table
    from cdadt.plugins import installed_models

    records = installed_models()
    if args.json:
        args.output.document([record.as_dict() for record in records], indent=2)
    elif not records:
        print("no loads models are installed (pip install cdadt-polar, for one)")
    else:
        rows = [
            (
                record.model_name or f"({record.entry_point})",
                record.distribution,
                record.version,
                ", ".join(record.drag_depends_on),
                record.status,
            )
            for record in records
        ]
        print(format_table(("model", "distribution", "version", "depends on", "status"), rows))
        for record in records:
            if record.status != "ok":
                print(
                    f"cdadt: broken plugin {record.distribution} ({record.entry_point}): {record.error}",
                    file=sys.stderr,
                )
    return 0 if all(record.status == "ok" for record in records) else 1
