"""``cdadt run``: fly a sizing case with a loads model and print the result.

Progress goes to stderr, and so does anything OpenMDAO or OpenConcept prints while the mission
runs, so that ``--json`` leaves exactly one JSON object on stdout, whatever happens: the
results, or ``null`` results with the ``error`` (a refused case) or the ``diagnosis`` (a mission
that did not converge). Exit status: 0 converged, 1 the case could not be run (the error names
the key), 3 the mission ran and did not converge.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from typing import TYPE_CHECKING, Any, TextIO

from cdadt.cli._case_arguments import add_model_and_settings

if TYPE_CHECKING:
    from cdadt.adapter import StudyResult

NOT_CONVERGED = 3
"""Exit status of a mission that ran and did not converge."""

GRADIENTS_WRONG = 4
"""Exit status of ``--check`` when a gradient of the model is off at the flown points."""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    parser = subparsers.add_parser(
        "run",
        help="fly a sizing case (default: the B738) and print MTOW, fuel and field length",
        description="Fly OpenConcept's full sizing mission with an installed loads model.",
    )
    parser.add_argument("case", nargs="?", default=None, help="TOML case file (default: the shipped b738.toml)")
    add_model_and_settings(
        parser, set_examples="mission.range_nmi=2500, 'overrides.ac|geom|wing|AR=10', model.spanwise_panels=30"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    parser.add_argument("--plot", metavar="FILE", help="write the mission profile (altitude, Mach, CL, drag) to FILE")
    parser.add_argument("--verbose", action="store_true", help="show the Newton solver's iterations on stderr")
    parser.add_argument(
        "--check",
        action="store_true",
        help="after the mission, compare the model's drag gradients with finite differences at every node it flew "
        f"and report the worst error (exit {GRADIENTS_WRONG} if beyond the conformance tolerance)",
    )
    parser.set_defaults(func=run, refusal=refusal)


def run(args: argparse.Namespace) -> int:
    """Validate the case, fly it, report; return the exit status.

    Under ``--json`` a case that cannot be run still gets its one JSON document (results
    ``null``, ``error`` the reason, see :func:`refusal`), printed by :func:`cdadt.cli.main`.
    """
    # OpenMDAO and OpenConcept print to stdout (solver iterations, surrogate training notes,
    # even on import): everything but the result goes to stderr.
    stdout = sys.stdout
    # Both for this command only: what it changes about output and warnings ends with it.
    with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
        return _run(args, stdout)


def _run(args: argparse.Namespace, stdout: TextIO) -> int:
    from cdadt.cli._case_arguments import load_from_arguments

    loaded = load_from_arguments(args)
    case = loaded.case
    from cdadt.provenance import build_provenance

    provenance = build_provenance(case, command=getattr(args, "command_line", None))
    plot_path = None
    if args.plot is not None:
        # Refuse an unwritable path, a device or an unknown format now, not after the whole mission.
        from cdadt.cli._paths import check_distinct, plot_file

        plot_path = plot_file("--plot", args.plot)
        check_distinct([("CASE", loaded.source), ("--plot", plot_path)])

    def progress(line: str) -> None:
        print(f"cdadt: {line}", file=sys.stderr, flush=True)

    # SciPy's FutureWarning about an OpenMDAO internal is noise to a user of this command.
    warnings.filterwarnings("ignore", category=FutureWarning, module=r"scipy\.sparse")
    from cdadt.adapter import Study

    study = Study(case, progress=progress, iprint=2 if args.verbose else -1)
    from cdadt.adapter.mission.engine_surrogate import prepare_engine_surrogate

    prepare_engine_surrogate(progress)  # a first run trains it: one line instead of its optimizer's log
    result = study.run()
    if plot_path is not None:
        from cdadt.adapter.plots.profile import plot_profile

        progress(f"wrote {plot_profile(result, plot_path, title=case.title or None)}")

    checked = _flown_check(study, progress) if args.check and result.converged else None
    if args.json:
        document = {**result.as_dict(), "error": None, "provenance": provenance}
        if args.check:
            document["check"] = checked
        args.output.document(document)
    else:
        print(_summary(result), file=stdout)
        if checked is not None:
            print(_check_summary(checked), file=stdout)
    if not result.converged:
        print(f"cdadt: {result.message}", file=sys.stderr)
        if result.diagnosis is not None:
            print(f"cdadt: what to change: {result.diagnosis.advice}", file=sys.stderr)
        return NOT_CONVERGED
    if checked is not None and not checked["passed"]:
        print(f"cdadt: the model's gradient is off at the flown points: {checked['where']}", file=sys.stderr)
        return GRADIENTS_WRONG
    return 0


def _flown_check(study: Any, progress: Any) -> dict[str, Any]:
    """Return the worst gradient error of the study's model at the nodes its mission flew."""
    from cdadt.adapter import flown_conditions
    from cdadt.conformance import GRADIENT_RTOL
    from cdadt.conformance.case_panel import flown_gradient_errors

    flown = flown_conditions(study.problem)
    nodes = sum(len(phase.condition) for phase in flown.phases)
    progress(f"checking the drag gradients at the {nodes} flown nodes ({len(flown.phases)} phases)")
    errors = flown_gradient_errors(study.model, flown)
    worst = max(errors.values(), key=lambda found: found.error, default=None)
    return {
        "worst_error": None if worst is None else worst.error,
        "tolerance": GRADIENT_RTOL,
        "passed": worst is None or worst.error <= GRADIENT_RTOL,
        "gradient": None if worst is None else worst.name,
        "where": None if worst is None else worst.where,
        "nodes": nodes,
        "by_name": {name: found.error for name, found in errors.items()},
    }


def _check_summary(checked: dict[str, Any]) -> str:
    if checked["worst_error"] is None:
        return "gradient check              no declared gradient"
    verdict = "within" if checked["passed"] else "BEYOND"
    return (
        f"worst gradient error        {checked['worst_error']:.2g} (d CD/d {checked['gradient']}, {verdict} the "
        f"tolerance {checked['tolerance']:g}) at {checked['nodes']} flown nodes\n"
        f"  at {checked['where']}"
    )


def refusal(args: argparse.Namespace, error: str) -> dict[str, Any]:
    """Return the JSON document of a run that could not start or finish: no results, the error."""
    from cdadt.adapter.solve.result import StudyResult
    from cdadt.provenance import build_provenance

    document: dict[str, Any] = dict.fromkeys(StudyResult.SUMMARY_KEYS)
    document.update(model=args.model, converged=False, error=error)
    document["provenance"] = build_provenance(command=getattr(args, "command_line", None))
    return document


def _summary(result: StudyResult) -> str:
    def shown(value: float, units: str) -> str:
        # An unconverged iterate is not a result: never print it as one.
        return f"{value:,.1f} {units}" if result.converged else "- (not converged)"

    rows = (
        ("model", result.model),
        ("MTOW", shown(result.mtow_kg, "kg")),
        ("OEW", shown(result.oew_kg, "kg")),
        ("block fuel", shown(result.block_fuel_kg, "kg")),
        ("total fuel with reserves", shown(result.total_fuel_kg, "kg")),
        ("takeoff field length", shown(result.tofl_m, "m")),
        ("converged", "yes" if result.converged else "NO"),
        ("wall time", f"{result.wall_time_s:.1f} s"),
    )
    if result.trim is not None:
        rows = (*rows[:-2], *_trim_rows(result.trim), *rows[-2:])
    width = max(len(label) for label, _ in rows)
    return "\n".join(f"{label.ljust(width)}  {value}" for label, value in rows)


def _trim_rows(trim: Any) -> tuple[tuple[str, str], ...]:
    """Return the trim block's rows of the summary table (``-`` for a number that is not a result)."""
    if trim["static_margin"] is None:
        return (("trimmed", "yes"),)
    low, high = trim["tail_CL"]
    forward, aft = trim["cg_range_mac"]
    at_aft = " (at the aft CG)" if aft != forward else ""
    cg = f"{forward:.3f} MAC" if aft == forward else f"{forward:.3f} to {aft:.3f} MAC (flown at the forward)"
    return (
        ("trimmed", "yes"),
        (f"static margin (minimum){at_aft}", f"{trim['static_margin']:.3f} MAC"),
        ("neutral point", f"{trim['neutral_point_mac']:.3f} MAC"),
        ("CG", cg),
        ("tail CL", f"{low:.3f} to {high:.3f}"),
        ("trim drag (mid-cruise)", f"{trim['trim_drag_counts']:.1f} counts"),
    )
