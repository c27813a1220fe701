"""``cdadt check``: run the conformance suite on installed models, each in its own process."""

from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import replace
from typing import IO, Any

from cdadt.cli._output import checked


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
        type=checked("--only", _check_ids),
        help="run only these checks (ids from --list, also comma-separated); put model names before it",
    )
    parser.add_argument(
        "--case",
        metavar="FILE",
        help="check the model as this case configures it, at every node its converged mission flies and at the "
        "corners of its [optimize] and [sweep] bands (one mission per model; default model: the case's)",
    )
    parser.add_argument(
        "--option",
        dest="options",
        action="append",
        default=[],
        type=checked("--option", _option),
        metavar="NAME=VALUE",
        help="check the model configured with this option, value in TOML syntax, e.g. spanwise_panels=30 "
        "(repeatable; instead of the defaults and the model's CHECK_OPTIONS)",
    )
    parser.add_argument("--json", action="store_true", help="print the results as one JSON object")
    parser.add_argument("--strict", action="store_true", help="treat warnings as failures")
    parser.add_argument(
        "--jobs",
        type=checked("--jobs", _positive_int),
        default=min(2, os.cpu_count() or 1),
        metavar="N",
        help="worker processes at once, one per model or configuration, or two when there are fewer of those "
        "than twice N (default: 2, 1 on one core)",
    )
    parser.add_argument(
        "--timeout",
        type=checked("--timeout", _seconds),
        default=3600.0,
        metavar="SECONDS",
        help="per worker process, before it is stopped (3600)",
    )
    parser.set_defaults(func=run, refusal=refusal)


def _check_ids(text: str) -> list[str]:
    from cdadt.conformance.suite import check_ids

    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in check_ids()]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"no check is named {', '.join(map(repr, unknown or [text]))}; see cdadt check --list"
        )
    return names


def _option(text: str) -> str:
    from cdadt.cases import CaseError, parse_setting

    try:
        path, _ = parse_setting(text)
    except CaseError as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("--set", "--option")) from None
    if len(path) != 1 or not path[0].isidentifier():
        raise argparse.ArgumentTypeError(f"expects NAME=VALUE with one option name, got {text!r}")
    return text


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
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
    """A one-line bar redrawn in place on a terminal; a line per check and per model otherwise."""

    def __init__(self, stream: IO[str], checks_per_model: int, runnable: int, models: int) -> None:
        # Every model is counted as it finishes; only those that load run the checks the bar counts.
        self._stream, self._per_model, self._models = stream, max(checks_per_model, 1), models
        self._total = self._per_model * max(runnable, 1)
        self._done_checks = self._done_models = 0
        self._tty = stream.isatty()
        self._current = ""

    def __call__(self, event: tuple[str, str, Any]) -> None:
        kind, model, payload = event
        if kind == "progress":
            self._line(f"{model}: {payload}")
        elif kind == "start":
            self._current = f"{model}: {payload}"
        elif kind == "result":
            self._done_checks += 1
            if not self._tty:
                counted = f", {payload.evaluations} evaluations" if payload.evaluations else ""
                self._line(f"  {model}: {payload.check} {payload.status} ({payload.seconds:.1f} s{counted})")
        elif kind == "finished":
            self._done_models += 1
            if not self._tty:
                verdict = "passed" if payload.report.passed() else "FAILED"
                self._line(
                    f"[{self._done_models}/{self._models}] {model}: {verdict} "
                    f"({len(payload.results)} checks, {payload.seconds:.1f} s)"
                )
        if self._tty:
            filled = int(30 * min(self._done_checks, self._total) / self._total)
            line = f"\r[{'#' * filled}{'.' * (30 - filled)}] {self._done_checks}/{self._total} checks  {self._current}"
            self._stream.write(line[:120].ljust(120))
            self._stream.flush()

    def _line(self, text: str) -> None:
        if self._tty:
            self._stream.write("\r" + " " * 120 + "\r")
        print(text, file=self._stream, flush=True)

    def close(self) -> None:
        if self._tty:
            self._stream.write("\r" + " " * 120 + "\r")
            self._stream.flush()


def run(args: argparse.Namespace) -> int:
    """Check the models and print the summary (or JSON); exit 1 unless every model passes."""
    from cdadt.cli._check_report import coverage_tables
    from cdadt.cli._table import format_table
    from cdadt.conformance.isolation import run_isolated
    from cdadt.conformance.suite import all_checks, check_description, check_id, check_ids
    from cdadt.conformance.targets import discover

    if args.list:
        return _list(args.output, [(check_id(check), check_description(check)) for check in all_checks()])
    only = None if args.only is None else [name for group in args.only for name in group]
    selected = check_ids() if only is None else tuple(name for name in check_ids() if name in only)
    names, refused = _model_names(args.models)
    if args.case is not None:
        from cdadt.conformance.case_panel import case_model_name, load_check_case

        case = load_check_case(args.case)  # a case that cannot be read is the command's refusal, not a model's failure
        if not names and not refused:
            names = [case_model_name(case)]  # the case's own model
    # --option or --case say which one configuration to check; else the defaults and CHECK_OPTIONS.
    configured = bool(args.options or args.case)
    targets = discover(names, variants=not configured) if names or not refused else []
    if configured:
        targets = [
            replace(target, options=tuple(args.options), case=args.case) if target.load_error is None else target
            for target in targets
        ]
    targets = [*targets, *refused]
    if not targets:
        print("cdadt: no loads models are installed, so there is nothing to check", file=sys.stderr)
        return 1
    from cdadt.provenance import build_provenance

    used = [(target.model, target.distribution) for target in targets]
    provenance = build_provenance(models=used, command=getattr(args, "command_line", None))
    runnable = sum(target.load_error is None for target in targets)
    progress = _Progress(sys.stderr, len(selected), runnable, len(targets))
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
            "error": None,
        }
        args.output.document(document, indent=2)
        return 0 if passed else 1

    statuses = ("passed", "failed", "warning", "skipped", "error")
    rows = [
        (
            run.label,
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
                print(f"\n{run.label}: {result.check} [{result.status}]\n  {result.message}")
    measured = [(run.label, result) for run in runs for result in run.results if result.tolerance is not None]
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
    print(coverage_tables(runs))
    total = sum(len(run.results) for run in runs)
    failed = sum(not run.report.passed(args.strict) for run in runs)
    models = "1 model" if len(runs) == 1 else f"{len(runs)} models"
    failures = "1 model failed" if failed == 1 else f"{failed} models failed"
    print(f"\n{total} checks on {models}; {failures}{' (strict)' if args.strict else ''}")
    if passed and only is None:  # the whole suite, or the line would claim more than was checked
        from cdadt.provenance import conformance_statement

        print(f"a plugin's README may state: {conformance_statement(provenance)}{' (--strict)' if args.strict else ''}")
    return 0 if passed else 1


def refusal(args: argparse.Namespace, error: str) -> dict[str, Any]:
    """Return the JSON document of a check that could not start or finish: no results, the error."""
    from cdadt.provenance import build_provenance

    return {
        "checks_run": None,
        "models": None,
        "provenance": build_provenance(command=getattr(args, "command_line", None)),
        "error": error,
    }


def _model_names(names: list[str]) -> tuple[list[str], list[Any]]:
    """Split the MODEL arguments into names to look up and targets refused as a model name (``a++b``).

    Each is read as a case's ``[model]`` name is (:func:`cdadt.cases.model_choice`), so a name
    ``cdadt run --model`` refuses is refused here with the same words, as that model's failure.
    """
    from cdadt.cases import CaseError, model_choice
    from cdadt.conformance.targets import Target

    kept, refused = [], []
    for name in dict.fromkeys(names):
        try:
            kept.append(model_choice(name).name)
        except CaseError as exc:
            refused.append(Target(name, "", None, str(exc)))
    return kept, refused


def _list(output: Any, checks: list[tuple[str, str]]) -> int:
    """Print every check id and its one-line description (or a JSON list of them)."""
    if output.as_json:
        output.document([{"check": name, "description": text} for name, text in checks], indent=2)
        return 0
    width = max(len(name) for name, _ in checks)
    for name, text in checks:
        print(f"{name.ljust(width)}  {text}")
    return 0
