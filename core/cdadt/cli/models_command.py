"""``cdadt models``: list the installed loads models, what each is, and whether it loads.

Each row: the model's name, its role (a complete model, or an increment for a buildup), the
distribution providing it with its version and license, the models API it was written for, what
its drag depends on, and its status (``ok``, ``broken`` or ``incompatible``, with the reason on
stderr). Exit 1 when any plugin is not ``ok``.
"""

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
                record.role or "",
                record.distribution,
                record.version,
                record.license,
                ".".join(map(str, record.requires_api)) if isinstance(record.requires_api, tuple) else "",
                ", ".join(record.drag_depends_on),
                record.status,
            )
            for record in records
        ]
        headers = ("model", "role", "distribution", "version", "license", "API", "depends on", "status")
        print(format_table(headers, rows))
        for record in records:
            if record.status != "ok":
                print(
                    f"cdadt: {record.status} plugin {record.distribution} ({record.entry_point}): {record.error}",
                    file=sys.stderr,
                )
    return 0 if all(record.status == "ok" for record in records) else 1
