"""``cdadt check``: run the conformance suite on installed models, each in its own process."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import IO, Any


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``check`` subcommand."""
    parser = subparsers.add_parser(
        "check",
        help="run the conformance suite on installed loads models",
        description=(
            "Run every conformance check on the named models (default: all installed), each model in "
            "its own process. Exit 0 only when every model passes; warnings fail only with --strict."
        ),
    )
    parser.add_argument(
        "models",
        nargs="*",
        metavar="MODEL",
        help="model_name to check, or a drag buildup BASE+INCREMENT+... (default: all installed)",
    )
    parser.add_argument("--list", action="store_true", help="list the check ids with one line each, and exit")
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="ID",
        type=_check_ids,
        help="run only these checks (ids from --list, also comma-separated); put model names before it",
    )
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--strict", action="store_true", help="treat warnings as failures")
    parser.add_argument("--jobs", type=_positive_int, default=1, metavar="N", help="models checked at once (default 1)")
    parser.add_argument(
        "--timeout", type=_seconds, default=3600.0, metavar="SECONDS", help="per model, before it is stopped (3600)"
    )
    parser.set_defaults(func=run)


def _check_ids(text: str) -> list[str]:
    from cdadt.conformance.suite import check_ids

    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in check_ids()]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"no check is named {', '.join(map(repr, unknown or [text]))}; see cdadt check --list"
        )
    return names


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds greater than 0, got {text!r}")
    return value


class _Progress:
    """A one-line bar redrawn in place on a terminal; one line per finished model otherwise."""

    def __init__(self, stream: IO[str], total_checks: int, models: int) -> None:
        self._stream, self._total, self._models = stream, max(total_checks, 1), models
        self._done_checks = self._done_models = 0
        self._tty = stream.isatty()
        self._current = ""

    def __call__(self, event: tuple[str, str, Any]) -> None:
        kind, model, payload = event
        if kind == "start":
            self._current = f"{model}: {payload}"
        elif kind == "result":
            self._done_checks += 1
        elif kind == "finished":
            self._done_models += 1
            if not self._tty:
                verdict = "passed" if payload.report.passed() else "FAILED"
                print(
                    f"[{self._done_models}/{self._models}] {model}: {verdict} "
                    f"({len(payload.results)} checks, {payload.seconds:.1f} s)",
                    file=self._stream,
                    flush=True,
                )
        if self._tty:
            filled = int(30 * min(self._done_checks, self._total) / self._total)
            line = f"\r[{'#' * filled}{'.' * (30 - filled)}] {self._done_checks}/{self._total} checks  {self._current}"
            self._stream.write(line[:120].ljust(120))
            self._stream.flush()

    def close(self) -> None:
        if self._tty:
            self._stream.write("\r" + " " * 120 + "\r")
            self._stream.flush()


def run(args: argparse.Namespace) -> int:
    """Check the models and print the summary (or JSON); exit 1 unless every model passes."""
    from cdadt.cli._table import format_table
    from cdadt.conformance.isolation import discover, run_isolated
    from cdadt.conformance.suite import all_checks, check_description, check_id, check_ids

    if args.list:
        return _list(args.json, [(check_id(check), check_description(check)) for check in all_checks()])
    only = None if args.only is None else [name for group in args.only for name in group]
    selected = check_ids() if only is None else tuple(name for name in check_ids() if name in only)
    targets = discover(args.models)
    if not targets:
        print("cdadt: no loads models are installed, so there is nothing to check", file=sys.stderr)
        return 1
    from cdadt.provenance import build_provenance

    used = [(target.model, target.distribution) for target in targets]
    provenance = build_provenance(models=used, command=getattr(args, "command_line", None))
    runnable = sum(target.load_error is None for target in targets)
    progress = _Progress(sys.stderr, runnable * len(selected), len(targets))
    try:
        runs = run_isolated(targets, jobs=args.jobs, on_event=progress, timeout=args.timeout, checks=only)
    finally:
        progress.close()
    passed = all(run.report.passed(args.strict) for run in runs)
    if args.json:
        document = {
            "checks_run": sum(len(run.results) for run in runs),
            "models": [run.as_dict(args.strict) for run in runs],
            "provenance": provenance,
        }
        print(json.dumps(document, indent=2))
        return 0 if passed else 1

    statuses = ("passed", "failed", "warning", "skipped", "error")
    rows = [
        (
            run.model,
            run.distribution,
            *(run.report.count(status) for status in statuses),
            f"{run.seconds:.1f}",
            "PASS" if run.report.passed(args.strict) else "FAIL",
        )
        for run in runs
    ]
    print(format_table(("model", "distribution", *statuses, "seconds", "verdict"), rows))
    for run in runs:
        for result in run.results:
            if result.status not in ("passed", "skipped"):
                print(f"\n{run.model}: {result.check} [{result.status}]\n  {result.message}")
    measured = [(run.model, result) for run in runs for result in run.results if result.tolerance is not None]
    if measured:
        print("\nworst errors of the derivative checks:")
        print(
            format_table(
                ("model", "check", "worst error", "tolerance", "margin"),
                [
                    (
                        model,
                        result.check,
                        f"{result.worst_error:.2g}",
                        f"{result.tolerance:g}",
                        f"{result.tolerance / max(result.worst_error, 1e-300):.2g}x" if result.worst_error else "exact",
                    )
                    for model, result in measured
                ],
            )
        )
    total = sum(len(run.results) for run in runs)
    failed = sum(not run.report.passed(args.strict) for run in runs)
    models = "1 model" if len(runs) == 1 else f"{len(runs)} models"
    failures = "1 model failed" if failed == 1 else f"{failed} models failed"
    print(f"\n{total} checks on {models}; {failures}{' (strict)' if args.strict else ''}")
    if passed and only is None:  # the whole suite, or the line would claim more than was checked
        from cdadt.provenance import conformance_statement

        print(f"a plugin's README may state: {conformance_statement(provenance)}{' (--strict)' if args.strict else ''}")
    return 0 if passed else 1


def _list(as_json: bool, checks: list[tuple[str, str]]) -> int:
    """Print every check id and its one-line description (or a JSON list of them)."""
    if as_json:
        print(json.dumps([{"check": name, "description": text} for name, text in checks], indent=2))
        return 0
    width = max(len(name) for name, _ in checks)
    for name, text in checks:
        print(f"{name.ljust(width)}  {text}")
    return 0
