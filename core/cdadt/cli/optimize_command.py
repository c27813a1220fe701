"""``cdadt optimize``: minimize a sizing quantity over a case's design bands, with exact gradients.

The case's ``[optimize]`` section names the objective, the bands, the constraints and the
driver (default case: the shipped ``b738_wing.toml``). Progress goes to stderr, one line per
mission evaluation of the driver; the final table (or, with ``--json``, one JSON object) goes to
stdout. Exit status: 0 a converged optimum, 1 the case was rejected, 3 the baseline mission did
not converge, 4 the optimizer did not converge (its message, or the design where the mission
failed and it could not back off).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import warnings
from typing import TYPE_CHECKING, Any

from cdadt.cli._case_arguments import add_model_and_settings
from cdadt.cli._table import format_table

if TYPE_CHECKING:
    from cdadt.adapter.drivers.optimize import Evaluation, OptimizationResult

BASELINE_NOT_CONVERGED = 3
"""Exit status when the starting design's mission does not converge."""

NOT_CONVERGED = 4
"""Exit status when the optimizer stops without a converged optimum."""


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``optimize`` subcommand."""
    parser = subparsers.add_parser(
        "optimize",
        help="minimize fuel or weight over a case's design bands (default: the B738 wing)",
        description="Gradient-based design on OpenConcept's full sizing mission with an installed loads model: "
        "the case's [optimize] section gives the objective, the design bands, the constraints and the driver.",
    )
    parser.add_argument(
        "case", nargs="?", default=None, help="TOML case file with an [optimize] section (default: b738_wing.toml)"
    )
    add_model_and_settings(
        parser, set_examples="optimize.driver.maxiter=20, 'optimize.design.ac|geom|wing|AR={lower=7, upper=11}'"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument(
        "--plot", metavar="FILE", help="write the convergence history and the planform before and after to FILE"
    )
    parser.add_argument(
        "--record", metavar="FILE", help="record every driver iteration to FILE (OpenMDAO SqliteRecorder)"
    )
    parser.add_argument("--verbose", action="store_true", help="show the Newton solver's iterations on stderr")
    parser.set_defaults(func=run, refusal=refusal)


def run(args: argparse.Namespace) -> int:
    """Validate the case and the output paths, fly the baseline, optimize, report; return the exit status."""
    from cdadt.cases import optimize_case_path
    from cdadt.cli._case_arguments import load_from_arguments
    from cdadt.cli._paths import check_distinct, output_file, plot_file

    loaded = load_from_arguments(args, default=optimize_case_path())
    case = loaded.case
    from cdadt.provenance import build_provenance

    provenance = build_provenance(case, command=getattr(args, "command_line", None))
    # Refuse an unwritable output now, not after the whole optimization.
    plot = None if args.plot is None else plot_file("--plot", args.plot)
    record = None if args.record is None else output_file("--record", args.record).resolve()
    check_distinct([("CASE", loaded.source), ("--plot", plot), ("--record", record)])

    def progress(line: str) -> None:
        print(f"cdadt: {line}", file=sys.stderr, flush=True)

    def iteration(evaluation: Evaluation) -> None:
        progress(_progress_line(evaluation, objective))

    objective = case.optimize.objective if case.optimize is not None else ""
    # Both for this command only: what it changes about output and warnings ends with it.
    with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
        # SciPy's FutureWarning about an OpenMDAO internal is noise to a user of this command.
        warnings.filterwarnings("ignore", category=FutureWarning, module=r"scipy\.sparse")
        from cdadt.adapter.drivers.optimize import OptimizationStudy
        from cdadt.adapter.mission.engine_surrogate import prepare_engine_surrogate

        # An absolute record path: OpenMDAO puts a relative one under the problem's output directory.
        study = OptimizationStudy(
            case,
            progress=progress,
            on_evaluation=iteration,
            record=record,
            iprint=2 if args.verbose else -1,
            provenance=provenance,
        )
        prepare_engine_surrogate(progress)  # a first run trains it: one line instead of its optimizer's log
        result = study.optimize()
        for line in result.optimum.envelope_warnings if result.optimum is not None else ():
            progress(f"warning: the optimum is outside {result.model}'s envelope: {line}")
        if record is not None and result.baseline.converged:
            progress(f"recorded {result.mission_evaluations} driver iterations to {args.record}")
        if plot is not None and result.evaluations:
            from cdadt.adapter.plots.optimization import plot_optimization

            plot_optimization(result, plot, title=case.title or None)
            progress(f"wrote {plot}")

    if args.json:
        args.output.document({**result.as_dict(), "provenance": provenance, "error": None})
    else:
        print(summary(result))
    if not result.baseline.converged:
        print(f"cdadt: the starting design: {result.baseline.message}", file=sys.stderr)
        return BASELINE_NOT_CONVERGED
    if not result.success:
        print(f"cdadt: the optimizer did not converge: {result.message}", file=sys.stderr)
        return NOT_CONVERGED
    return 0


REFUSAL_KEYS = (
    "model",
    "optimizer",
    "success",
    "message",
    "iterations",
    "mission_evaluations",
    "failed_evaluations",
    "gradient_evaluations",
    "objective",
    "design",
    "constraints",
    "kkt_residual",
    "kkt_relative",
    "failed_design",
    "baseline",
    "optimum",
    "wall_time_s",
)
"""The keys of ``cdadt optimize --json``'s document (:meth:`OptimizationResult.as_dict`), before
``provenance`` and ``error``."""


def refusal(args: argparse.Namespace, error: str) -> dict[str, Any]:
    """Return the JSON document of an optimization that could not start or finish: no results, the error."""
    from cdadt.provenance import build_provenance

    document: dict[str, Any] = dict.fromkeys(REFUSAL_KEYS)
    document.update(model=args.model, success=False)
    document["provenance"] = build_provenance(command=getattr(args, "command_line", None))
    document["error"] = error
    return document


def _progress_line(evaluation: Evaluation, objective: str) -> str:
    head = f"evaluation {evaluation.number:3d}  iteration {evaluation.iteration:3d}"
    if evaluation.failure is not None:
        return f"{head}  FAILED, backing off: {evaluation.failure}"
    where = f" ({evaluation.worst_constraint})" if evaluation.worst_constraint else ""
    return f"{head}  {objective} {evaluation.objective:,.3f}  worst violation {evaluation.worst_violation:.2e}{where}"


def _number(value: float | None) -> str:
    if value is None:
        return ""
    if not math.isfinite(value):
        return "--"
    return f"{value:,.6g}" if abs(value) < 1e4 else f"{value:,.1f}"


def summary(result: OptimizationResult) -> str:
    """Return the final table: design, objective, constraints and the run's counts."""
    lines = [f"model {result.model}, optimizer {result.optimizer}: {result.message}", ""]
    if result.design:
        rows = [
            (
                name,
                _number(report.initial),
                _number(report.final),
                f"[{_number(report.lower)}, {_number(report.upper)}]",
                report.units or "",
                report.active or "",
            )
            for name, report in result.design.items()
        ]
        lines += [format_table(("design variable", "initial", "optimum", "band", "units", "active"), rows), ""]
    change = "" if not math.isfinite(result.objective_final) else f"{100.0 * result.objective_change:+.2f} %"
    lines += [
        format_table(
            ("objective", "initial", "optimum", "units", "change"),
            [
                (
                    result.objective_name,
                    _number(result.objective_initial),
                    _number(result.objective_final),
                    result.objective_units,
                    change,
                )
            ],
        ),
        "",
    ]
    if result.constraints:
        rows = []
        for name, report in result.constraints.items():
            limits = " ".join(
                text
                for text in (
                    f">= {_number(report.lower)}" if report.lower is not None else "",
                    f"<= {_number(report.upper)}" if report.upper is not None else "",
                )
                if text
            )
            rows.append(
                (
                    name,
                    _number(report.initial),
                    _number(report.final),
                    limits,
                    report.units or "",
                    "yes" if report.active else "",
                )
            )
        lines += [format_table(("constraint", "initial", "optimum", "limit", "units", "active"), rows), ""]
    if result.failed_design is not None:
        where = ", ".join(f"{name} = {value:.6g}" for name, value in result.failed_design.items())
        lines += [f"failed at {where}", ""]
    rows = [
        ("iterations", str(result.iterations)),
        ("mission evaluations", f"{result.mission_evaluations} ({result.failed_evaluations} failed)"),
        ("gradient evaluations", str(result.gradient_evaluations)),
        (
            "KKT residual",
            f"{result.kkt_residual:.2e} (relative {result.kkt_relative:.2e})"
            if math.isfinite(result.kkt_residual)
            else "-",
        ),
        ("converged", "yes" if result.success else "NO"),
        ("wall time", f"{result.wall_time_s:.1f} s"),
    ]
    width = max(len(label) for label, _ in rows)
    lines += [f"{label.ljust(width)}  {value}" for label, value in rows]
    return "\n".join(lines)
