"""``cdadt new-model NAME [DIR]``: scaffold a model distribution that passes ``cdadt check``."""

from __future__ import annotations

import argparse


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``new-model`` subcommand."""
    parser = subparsers.add_parser("new-model", help="scaffold a new loads-model distribution")
    parser.add_argument("name", help="model_name of the new model, an ASCII Python identifier (e.g. my_polar)")
    parser.add_argument("directory", nargs="?", help="where to write it (default: ./cdadt-<name>)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the distribution and say what to do next."""
    import sys

    from cdadt.scaffold import installed_model_warning, scaffold_model

    target = scaffold_model(args.name, args.directory)
    warning = installed_model_warning(args.name)
    if warning:
        print(f"cdadt: warning: {warning}", file=sys.stderr)
    print(f'wrote {target}/ — next:\n  pip install -e "{target}[test]"\n  cdadt check {args.name}')
    return 0
