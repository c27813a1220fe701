"""``cdadt sweep``: fly a case over a design of experiments, serially or on MPI ranks, and record it.

``mpirun -n N cdadt sweep ...`` spreads the points over N ranks; ``--jobs N`` starts exactly that
itself. Progress goes to stderr (every rank's), and so does anything OpenMDAO or OpenConcept
prints, so that ``--json`` leaves one JSON object on stdout (rank 0's). Exit status: 0 when the
record holds every point (failed points included: they are results too), 1 when the sweep could
not be run, 130 when interrupted (``--resume`` then finishes it).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import os
import signal
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from cdadt.cli._case_arguments import add_model_and_settings
from cdadt.cli._mpi_launch import RANK0_STDOUT, available_cores, mpi_rank, under_mpi
from cdadt.cli._output import checked

if TYPE_CHECKING:
    from cdadt.adapter.drivers.sweep import SweepOutcome, SweepPlan


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` subcommand."""
    parser = subparsers.add_parser(
        "sweep",
        help="fly a case over a design of experiments (serially or on MPI ranks) and record every point",
        description=(
            "Fly the sizing mission at every point of a full-factorial, Latin-hypercube or explicit-list "
            "design through OpenMDAO's DOEDriver, recording each point in an OpenMDAO SqliteRecorder "
            "database. Under `mpirun -n N` (or with --jobs N) the points are spread over N ranks."
        ),
    )
    parser.add_argument(
        "case", nargs="?", default=None, help="TOML case file, [sweep] section included (default: b738)"
    )
    parser.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=LOW:HIGH:N",
        help="sweep an aircraft input over N levels (NAME=LOW:HIGH with --samples), in the analysis's units; "
        "replaces the case's [sweep.vary] (repeatable)",
    )
    parser.add_argument("--samples", metavar="lhs:N", help="a Latin hypercube of N points instead of a full factorial")
    parser.add_argument(
        "--seed", type=checked("--seed", _whole_number), metavar="S", help="the Latin hypercube's random seed"
    )
    add_model_and_settings(parser, set_examples="'overrides.ac|geom|wing|taper=0.2', mission.num_nodes=5")
    parser.add_argument("--record", metavar="FILE", help="the OpenMDAO record to write (default: sweep.db)")
    parser.add_argument(
        "--resume", metavar="FILE", help="finish the sweep recorded in FILE: fly only its missing points"
    )
    parser.add_argument(
        "--force",
        action="store_true",
        help="with --resume: go on although the record was flown with other versions, case or model "
        "(the record then holds both provenances)",
    )
    parser.add_argument("--csv", metavar="FILE", help="also write every point as a row of FILE")
    parser.add_argument("--plot", metavar="FILE", help="draw the result over the first two swept inputs to FILE")
    parser.add_argument("--result", metavar="NAME", help="what --plot shows (default: the case's, block_fuel_kg)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument(
        "--jobs", type=checked("--jobs", _positive_int), default=1, metavar="N", help="run on N MPI ranks via mpiexec"
    )
    parser.set_defaults(func=run, refusal=refusal)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _whole_number(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None


def say(line: str) -> None:
    """Write one progress line to stderr."""
    print(f"cdadt: {line}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Check everything, plan or resume the sweep, fly it, report on rank 0; return the exit status."""
    if under_mpi():
        if mpi_rank() != 0:
            args.output.silent = True  # one document, rank 0's
        elif os.environ.get(RANK0_STDOUT):
            # Started by --jobs: the parent process prints what rank 0 writes here.
            args.output.stream = open(os.environ[RANK0_STDOUT], "w", buffering=1)
    if args.force and not args.resume:
        from cdadt.cases import CaseError

        raise CaseError("--force goes with --resume: it lets a resume go on across a changed provenance")
    if args.resume:
        given = [flag for flag, value in _design_options(args) if value]
        if given:
            from cdadt.cases import CaseError

            raise CaseError(f"--resume flies the recorded plan unchanged; it takes no {', '.join(given)}")
    # OpenMDAO and OpenConcept print to stdout (an import-time hint, recorder notes): keep it for the result.
    with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module=r"scipy\.sparse")
        # Everything is judged here, once, before mpiexec starts N interpreters or a point flies.
        plan, record, csv_path, plot_path, points = _checked(args)
        if args.jobs > 1 and not under_mpi():
            cores = available_cores()
            if args.jobs > cores:
                raise ValueError(
                    f"--jobs {args.jobs}: this machine gives this process {cores} core(s); each rank flies whole "
                    f"missions, so use at most --jobs {cores}"
                )
            if args.jobs > points:
                say(f"--jobs {args.jobs}: the sweep has {points} point(s), so {args.jobs - points} rank(s) will idle")
            from cdadt.cli._mpi_launch import launch

            launched = launch(args.jobs, _without_jobs(args.argv), args.output, say)
            if launched is not None:
                return launched
        from cdadt.adapter.drivers.sweep import run_sweep, world_communicator

        comm = world_communicator()
        if comm is None:
            say(
                "MPI is not in use: the points are flown one after another in this process "
                "(mpirun -n N cdadt sweep ..., or --jobs N, spreads them; needs cdadt[mpi])"
            )
        try:
            command = getattr(args, "command_line", None)
            outcome = run_sweep(record, plan, comm=comm, progress=say, command=command, force=args.force)
            if outcome is not None:
                _outputs(args, outcome, csv_path, plot_path)
        except BaseException as exc:
            from cdadt.cases import CaseError

            # A CaseError is raised on every rank alike (rank 0's is broadcast): each exits with it.
            if comm is not None and comm.size > 1 and not isinstance(exc, SystemExit | CaseError):
                # The other ranks may be waiting for this one: take the whole run down.
                print(f"cdadt: error on rank {comm.rank}: {exc!r}", file=sys.stderr, flush=True)
                comm.Abort(_abort_status(exc))
            raise
    if outcome is None:
        return 0
    _report(args, outcome)
    return 0


def _abort_status(exc: BaseException) -> int:
    """Return the exit status of a rank that takes the run down: 130/143 for a signal, 1 for an error."""
    from cdadt._interrupts import Terminated, exit_status

    if isinstance(exc, KeyboardInterrupt):
        return exit_status(signal.SIGINT)
    if isinstance(exc, Terminated):
        return exit_status(exc.signum)
    return 1


def refusal(args: argparse.Namespace, error: str) -> dict[str, object]:
    """Return the JSON document of a sweep that could not start or finish: no results, the error."""
    from cdadt.provenance import build_provenance

    document: dict[str, object] = dict.fromkeys(JSON_KEYS)
    document.update(complete=False)
    document["provenance"] = build_provenance(command=getattr(args, "command_line", None))
    document["error"] = error
    return document


JSON_KEYS = (
    "record",
    "design",
    "variables",
    "points",
    "recorded",
    "computed",
    "converged",
    "failed",
    "feasible",
    "complete",
    "ranks",
    "limits",
    "wall_time_s",
    "results",
)
"""The keys of ``cdadt sweep --json``'s document, before ``provenance`` and ``error``."""


def _design_options(args: argparse.Namespace) -> list[tuple[str, object]]:
    return [
        ("CASE", args.case),
        ("--vary", args.vary),
        ("--samples", args.samples),
        ("--seed", args.seed is not None),
        ("--model", args.model),
        ("--set", args.settings),
        ("--record", args.record),
    ]


def _checked(args: argparse.Namespace) -> tuple[SweepPlan | None, Path, Path | None, Path | None, int]:
    """Return the plan (``None`` to resume), the record, the checked --csv and --plot paths and the points.

    The record is judged on rank 0 only (the others would see rank 0's plan being written); the
    number of points is 0 on the other ranks.
    """
    from cdadt.adapter.drivers.sweep import check_record
    from cdadt.cli._paths import check_distinct, output_file, plot_file

    plan = None if args.resume else _plan(args)
    record = Path(args.resume or args.record or plan.settings.record)
    plan_source, points = None, 0
    if not under_mpi() or mpi_rank() == 0:
        resumed = check_record(record, resume=bool(args.resume))
        flown = plan if plan is not None else resumed
        assert flown is not None
        plan_source, points = flown.source, len(flown.points)
    csv_path = None if args.csv is None else output_file("--csv", args.csv)
    plot_path = None if args.plot is None else plot_file("--plot", args.plot)
    if args.result is not None and args.resume:
        _check_result(args.result)
    check_distinct(
        [
            ("CASE", plan_source if plan_source and Path(plan_source).exists() else None),
            ("--record" if not args.resume else "--resume", record),
            ("--csv", csv_path),
            ("--plot", plot_path),
        ]
    )
    return plan, record, csv_path, plot_path, points


def _plan(args: argparse.Namespace) -> SweepPlan:
    from cdadt.adapter.drivers.sweep import SweepPlan
    from cdadt.cases import CaseError
    from cdadt.cases.sweep import SweepSettings, parse_vary, with_command_line
    from cdadt.cli._case_arguments import load_from_arguments

    loaded = load_from_arguments(args)
    samples = None
    if args.samples is not None:
        kind, _, count = args.samples.partition(":")
        if kind != "lhs" or not count.isdigit() or int(count) < 1:
            raise CaseError(f"--samples expects lhs:N with N a positive integer, got {args.samples!r}")
        samples = int(count)
    settings = with_command_line(
        loaded.case.sweep or SweepSettings(),
        bands=[parse_vary(text) for text in args.vary],
        samples=samples,
        seed=args.seed,
        record=args.record,
    )
    if args.result is not None:
        from dataclasses import replace

        settings = replace(settings, result=_check_result(args.result))
    return SweepPlan.create(loaded.table, loaded.source, settings)


def _check_result(result: str) -> str:
    from cdadt.cases import CaseError
    from cdadt.cases.sweep import RESULTS

    if result not in RESULTS:
        raise CaseError(f"--result must be one of {', '.join(RESULTS)}, got {result!r}")
    return result


def _outputs(args: argparse.Namespace, outcome: SweepOutcome, csv_path: Path | None, plot_path: Path | None) -> None:
    limits = outcome.plan.settings.limits
    if csv_path is not None:
        rows = [result.as_dict(limits) for result in outcome.results]
        try:
            with open(csv_path, "w", newline="") as stream:
                writer = csv.DictWriter(stream, fieldnames=list(rows[0]) if rows else ["point"])
                writer.writeheader()
                writer.writerows(rows)
        except OSError as exc:
            raise OSError(f"--csv {args.csv!r} cannot be written: {exc.strerror or exc}") from None
        say(f"wrote {csv_path}")
    if plot_path is not None:
        from cdadt.adapter.plots.sweep import plot_sweep

        result = args.result or outcome.plan.settings.result
        plot_sweep(outcome, plot_path, result=result)
        say(f"wrote {plot_path}")


def _report(args: argparse.Namespace, outcome: SweepOutcome) -> None:
    settings = outcome.plan.settings
    results = outcome.results
    failed = [result for result in results if not result.converged]
    if args.json:
        document: dict[str, object] = {
            "record": str(outcome.record),
            "design": settings.design,
            "variables": [{"name": band.name, "units": band.units} for band in settings.bands],
            "points": len(outcome.plan.points),
            "recorded": len(results),
            "computed": outcome.computed,
            "converged": len(results) - len(failed),
            "failed": len(failed),
            "feasible": sum(result.feasible(settings.limits) for result in results),
            "complete": outcome.complete,
            "ranks": outcome.ranks,
            "limits": {"tofl_m": settings.limits.tofl_m, "span_m": settings.limits.span_m},
            "wall_time_s": outcome.wall_time_s,
            "results": [result.as_dict(settings.limits) for result in results],
            "provenance": outcome.provenance,
            "error": None,
        }
        args.output.document(document)
    else:
        from cdadt.cli._table import format_table

        names = [band.name.rsplit("|", 1)[-1] for band in settings.bands]
        rows = [
            (
                result.point,
                *(f"{value:.6g}" for value in result.inputs.values()),
                _kg(result.values["block_fuel_kg"]),
                _kg(result.values["mtow_kg"]),
                _kg(result.values["tofl_m"]),
                f"{result.values['span_m']:.2f}",
                _feasibility(result, settings.limits),
            )
            for result in results
        ]
        headers = ("point", *names, "block fuel kg", "MTOW kg", "TOFL m", "span m", "feasible")
        stream = args.output.stream
        print(format_table(headers, rows), file=stream, flush=True)
        print(
            f"\n{len(results)} of {len(outcome.plan.points)} points recorded, {len(failed)} failed; "
            f"{outcome.computed} flown now on {outcome.ranks} rank(s) in {outcome.wall_time_s:.1f} s",
            file=stream,
            flush=True,
        )
    say(f"record: {outcome.record} (om.CaseReader opens it; run segments in {outcome.record}.parts)")
    for result in failed:
        say(f"point {result.point} failed: {result.message}")


def _kg(value: float) -> str:
    return "-" if value != value else f"{value:,.1f}"


def _without_jobs(argv: list[str]) -> list[str]:
    kept: list[str] = []
    skip = False
    for arg in argv:
        if skip:
            skip = False
        elif arg == "--jobs":
            skip = True
        elif not arg.startswith("--jobs="):
            kept.append(arg)
    return kept


def _feasibility(result, limits) -> str:
    """Return the table's feasible column: yes, no with the limits exceeded, or FAILED."""
    if not result.converged:
        return "FAILED"
    violated = result.violated(limits)
    return f"no ({', '.join(violated)} beyond limit)" if violated else "yes"
