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
import json
import math
import sys
import warnings
from typing import TYPE_CHECKING, Any, TextIO

from cdadt.cli._case_arguments import add_model_and_settings

if TYPE_CHECKING:
    from cdadt.adapter import StudyResult

NOT_CONVERGED = 3
"""Exit status of a mission that ran and did not converge."""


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
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate the case, fly it, report; return the exit status.

    Under ``--json`` a case that cannot be run still prints its one JSON document (results
    ``null``, ``error`` the reason) before the error propagates to the usual one-line message
    and exit status 1.
    """
    # OpenMDAO and OpenConcept print to stdout (solver iterations, surrogate training notes,
    # even on import): everything but the result goes to stderr.
    stdout = sys.stdout
    # Both for this command only: what it changes about output and warnings ends with it.
    with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
        try:
            return _run(args, stdout)
        except Exception as exc:  # an interrupt prints nothing on stdout (exit 130, see cdadt.cli)
            if args.json:
                print(json.dumps(_refusal(args, exc), allow_nan=False), file=stdout, flush=True)
            raise


def _run(args: argparse.Namespace, stdout: TextIO) -> int:
    from cdadt.cases import load_case

    case = load_case(args.case, model=args.model, settings=args.settings)
    from cdadt.provenance import build_provenance

    provenance = build_provenance(case, command=getattr(args, "command_line", None))
    plot_path = None
    if args.plot:
        # Refuse an unwritable path or an unknown format now, not after the whole mission.
        from cdadt.adapter.plots.profile import check_plot_path

        plot_path = check_plot_path(args.plot)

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

    if args.json:
        document = {**_json_safe(result.as_dict()), "error": None, "provenance": provenance}
        print(json.dumps(document, allow_nan=False), file=stdout)
    else:
        print(_summary(result), file=stdout)
    if not result.converged:
        print(f"cdadt: {result.message}", file=sys.stderr)
        if result.diagnosis is not None:
            print(f"cdadt: what to change: {result.diagnosis.advice}", file=sys.stderr)
        return NOT_CONVERGED
    return 0


def _refusal(args: argparse.Namespace, exc: Exception) -> dict[str, Any]:
    """Return the JSON document of a run that could not start or finish: no results, the error."""
    from cdadt.adapter.solve.result import StudyResult

    document: dict[str, Any] = dict.fromkeys(StudyResult.SUMMARY_KEYS)
    document.update(model=args.model, converged=False, error=str(exc))
    from cdadt.provenance import build_provenance

    document["provenance"] = build_provenance(command=getattr(args, "command_line", None))
    return document


def _json_safe(summary: dict[str, Any]) -> dict[str, Any]:
    """Return ``summary`` with every non-finite number ``None``."""
    # A diverged mission can leave NaN, which is not JSON; null says "no number" in JSON's terms.
    return {
        key: None if isinstance(value, float) and not math.isfinite(value) else value for key, value in summary.items()
    }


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
    width = max(len(label) for label, _ in rows)
    return "\n".join(f"{label.ljust(width)}  {value}" for label, value in rows)
