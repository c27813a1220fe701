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
import importlib.util
import json
import os
import shutil
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from cdadt.cli._case_arguments import add_model_and_settings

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
    parser.add_argument("--seed", type=int, metavar="S", help="the Latin hypercube's random seed")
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
    parser.add_argument("--jobs", type=_positive_int, default=1, metavar="N", help="run on N MPI ranks via mpiexec")
    parser.set_defaults(func=run)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def say(line: str) -> None:
    """Write one progress line to stderr."""
    print(f"cdadt: {line}", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Plan or resume the sweep, fly it, report on rank 0; return the exit status."""
    if args.jobs > 1 and not _under_mpi():
        relaunched = _relaunch(args.jobs)
        if relaunched is not None:
            return relaunched
    if args.force and not args.resume:
        from cdadt.cases import CaseError

        raise CaseError("--force goes with --resume: it lets a resume go on across a changed provenance")
    if args.resume:
        given = [flag for flag, value in _design_options(args) if value]
        if given:
            from cdadt.cases import CaseError

            raise CaseError(f"--resume flies the recorded plan unchanged; it takes no {', '.join(given)}")
    # OpenMDAO prints to stdout (recorder notes): keep it for --json. Both for this command only.
    with contextlib.redirect_stdout(sys.stderr), warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=FutureWarning, module=r"scipy\.sparse")
        plan = None if args.resume else _plan(args)
        record = Path(args.resume or args.record or plan.settings.record)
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
                _outputs(args, outcome)
        except BaseException as exc:
            from cdadt.cases import CaseError

            # A CaseError is raised on every rank alike (rank 0's is broadcast): each exits with it.
            if comm is not None and comm.size > 1 and not isinstance(exc, SystemExit | CaseError):
                # The other ranks may be waiting for this one: take the whole run down.
                print(f"cdadt: error on rank {comm.rank}: {exc!r}", file=sys.stderr, flush=True)
                comm.Abort(130 if isinstance(exc, KeyboardInterrupt) else 1)
            raise
    if outcome is None:
        return 0
    _report(args, outcome)
    return 0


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


def _plan(args: argparse.Namespace) -> SweepPlan:
    from cdadt.adapter.drivers.sweep import SweepPlan
    from cdadt.cases import CaseError, apply_settings, default_case_path, parse_case, read_case_table
    from cdadt.cases.sweep import SweepSettings, parse_vary, with_command_line

    source = str(default_case_path() if args.case is None else args.case)
    table = read_case_table(args.case)
    if args.model is not None:
        table.setdefault("model", {})["name"] = args.model
    try:
        apply_settings(table, args.settings)
    except CaseError as exc:
        raise CaseError(f"{source}: {exc}") from None
    case = parse_case(table, source)
    samples = None
    if args.samples is not None:
        kind, _, count = args.samples.partition(":")
        if kind != "lhs" or not count.isdigit() or int(count) < 1:
            raise CaseError(f"--samples expects lhs:N with N a positive integer, got {args.samples!r}")
        samples = int(count)
    settings = with_command_line(
        case.sweep or SweepSettings(),
        bands=[parse_vary(text) for text in args.vary],
        samples=samples,
        seed=args.seed,
        record=args.record,
    )
    if args.result is not None:
        from dataclasses import replace

        from cdadt.cases.sweep import RESULTS

        if args.result not in RESULTS:
            raise CaseError(f"--result must be one of {', '.join(RESULTS)}, got {args.result!r}")
        settings = replace(settings, result=args.result)
    return SweepPlan.create(table, source, settings)


def _outputs(args: argparse.Namespace, outcome: SweepOutcome) -> None:
    limits = outcome.plan.settings.limits
    if args.csv:
        rows = [result.as_dict(limits) for result in outcome.results]
        with open(args.csv, "w", newline="") as stream:
            writer = csv.DictWriter(stream, fieldnames=list(rows[0]) if rows else ["point"])
            writer.writeheader()
            writer.writerows(rows)
        say(f"wrote {args.csv}")
    if args.plot:
        from cdadt.adapter.plots.sweep import plot_sweep

        result = args.result or outcome.plan.settings.result
        plot_sweep(outcome, args.plot, result=result)
        say(f"wrote {args.plot}")


def _report(args: argparse.Namespace, outcome: SweepOutcome) -> None:
    settings = outcome.plan.settings
    results = outcome.results
    failed = [result for result in results if not result.converged]
    if args.json:
        document = {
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
        }
        print(json.dumps(document, allow_nan=False), flush=True)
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
        print(format_table(headers, rows), flush=True)
        print(
            f"\n{len(results)} of {len(outcome.plan.points)} points recorded, {len(failed)} failed; "
            f"{outcome.computed} flown now on {outcome.ranks} rank(s) in {outcome.wall_time_s:.1f} s"
        )
    sys.stdout.flush()  # before MPI_Finalize at exit: mpiexec may stop forwarding after it
    say(f"record: {outcome.record} (om.CaseReader opens it; run segments in {outcome.record}.parts)")
    for result in failed:
        say(f"point {result.point} failed: {result.message}")


def _kg(value: float) -> str:
    return "-" if value != value else f"{value:,.1f}"


def _under_mpi() -> bool:
    # The launchers' environment (MPICH/Hydra's PMI, Open MPI's, Slurm's PMIx) before importing mpi4py.
    return any(key in os.environ for key in ("PMI_SIZE", "PMI_RANK", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK"))


def _relaunch(jobs: int) -> int | None:
    """Replace this process by ``mpiexec -n jobs`` running the same command; ``None`` if MPI is absent."""
    launcher = Path(sys.executable).parent / "mpiexec"
    launcher = str(launcher) if launcher.exists() else shutil.which("mpiexec")
    if launcher is None or importlib.util.find_spec("mpi4py") is None:
        say(f"--jobs {jobs}: MPI is not installed (pip install 'cdadt[mpi]'), so the sweep runs serially")
        return None
    argv = _without_jobs(sys.argv[1:])
    command = [launcher, "-n", str(jobs), sys.executable, "-m", "cdadt", *argv]
    say(f"starting {' '.join(command)}")
    sys.stderr.flush()
    sys.stdout.flush()
    # One core per rank: BLAS threads of N ranks would otherwise compete for the same cores.
    environment = dict(os.environ)
    for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        environment.setdefault(variable, "1")
    os.execve(launcher, command, environment)
    return 1  # not reached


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
