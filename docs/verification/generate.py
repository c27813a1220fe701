"""Generate the tables, figures and sentences of the verification report (docs/verification.rst).

    python docs/verification/generate.py            # everything, into docs/verification/_generated/
    python docs/verification/generate.py --quick    # no missions, coarse studies (CI's docs build)
    python docs/verification/generate.py --jobs 1   # one section at a time (default: one per core)
    python docs/verification/generate.py --only mesh trim  # those sections alone, provenance untouched

Run it before ``sphinx-build``: the page includes what this writes. Every number on the page
comes from here; nothing is pasted. The sections (in ``verification_missions.py``,
``verification_models.py``, ``verification_wave.py``, ``verification_trim.py`` and
``verification_performance.py`` beside this script, their shared constants and helpers in
``verification_common.py``):

parity
    OpenConcept's ``B738_sizing`` example and the cdadt study of the shipped B738 case with
    ``parabolic_polar``, flown in this process; then the same case with ``vortex_lattice``, and
    the mission results of every installed complete model in one table.
gradients
    Per shipped model and gradient name, the conformance suite's error measure against central
    finite differences at the best step (beyond the differences' spread), worst over the conformance panel.
step study
    The same error on the B738 wing at a cruise point, at each of a sweep of finite-difference steps.
mesh
    Span efficiency and induced drag at CL 0.5 of the B738 wing at four lattice densities.
lattices
    The same at four mesh densities for ``openaerostruct`` and ``vortex_lattice`` side by side.
polars
    CD against CL at cruise Mach for every installed model, on the B738 wing.
korn_oas
    korn_wave against OpenAeroStruct's WaveDrag on the same B738 wing over a grid of CL and Mach,
    and where the two definitions differ (symmetry, spanwise t/c, the sweep line).
drag_rise
    The drag rise CD(M) of the buildup vortex_lattice+korn_wave+viscous_lift and the
    drag-divergence Mach (dCD/dM = 0.1) of vortex_lattice+korn_wave on the B738 wing.
buildup_mission
    The B738 flown with the buildup, beside parabolic_polar and plain vortex_lattice.
optimize
    The shipped ``b738_wing`` optimization with ``parabolic_polar`` and with ``vortex_lattice``:
    optimum, constraints, counts and the planforms overlaid.
trim
    Trimmed flight: ``vortex_lattice``'s aerodynamic centre against AVL's own neutral point of the
    wing; the trimmed B738's block-fuel totals against central differences; trimmed against
    untrimmed missions of the polar, the lattice and the buildup; and the ``b738_wing`` optimum
    with the lattice beside the trimmed ``b738_trim_wing`` one.
performance
    The benchmarks' ratios against their targets, from each benchmark's last recorded run
    (``benchmarks/_results/``; the benchmarks themselves are run by hand).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import platform
import sys
import threading
import time
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from importlib import metadata
from pathlib import Path

# Before matplotlib and OpenMDAO are imported: no display, and no report files from the example.
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["OPENMDAO_REPORTS"] = "0"
# The sections live beside this script; it is run as a file and loaded by the tests as one.
sys.path.insert(0, str(Path(__file__).resolve().parent))

from verification_common import (
    CONFORMANCE_MODELS,
    OUTPUT_DIR,
    OUTPUTS,
    QUICK_SECTIONS,
    SHIPPED_MODELS,
    Context,
    write_csv,
    write_placeholders,
    write_text,
)
from verification_missions import section_buildup_mission, section_optimize, section_parity
from verification_models import (
    section_gradients,
    section_lattices,
    section_mach,
    section_mesh,
    section_polars,
    section_step_study,
)
from verification_performance import section_performance
from verification_trim import section_trim
from verification_wave import section_drag_rise, section_korn_oas

__all__ = ["CONFORMANCE_MODELS", "OUTPUTS", "QUICK_SECTIONS", "SECTIONS", "SHIPPED_MODELS", "Context", "main"]

# --------------------------------------------------------------------------- provenance


def section_provenance(context: Context, jobs: int = 1) -> None:
    versions = []
    for distribution in (
        "cdadt",
        "cdadt-polar",
        "cdadt-openavl",
        "cdadt-buildup",
        "cdadt-oas",
        "openconcept",
        "openmdao",
        "optvl",
        "openaerostruct",
        "numpy",
    ):
        try:
            versions.append(f"{distribution} {metadata.version(distribution)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{distribution} (not installed)")
    timings = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in context.timings.items())
    write_text(
        context.path("provenance.inc"),
        [
            f"Generated by ``docs/verification/generate.py{' --quick' if context.quick else ''}`` with "
            f"Python {platform.python_version()}, {', '.join(versions)}.",
            "",
            f"Time per section: {timings}; total {sum(context.timings.values()):.1f} s"
            f"{f', {jobs} sections at a time' if jobs > 1 else ''}.",
        ],
    )


# --------------------------------------------------------------------------- conformance coverage


def section_conformance(context: Context) -> None:
    """Each shipped model's conformance run: what it covered, and every check's evaluations."""
    from cdadt.conformance import run_checks
    from cdadt.conformance.outcomes import COVERAGE_NAMES
    from cdadt.plugins import get_model

    names = CONFORMANCE_MODELS[:1] if context.quick else CONFORMANCE_MODELS  # --quick: the polar alone
    reports = {name: run_checks(get_model(name)) for name in names}
    write_csv(
        context.path("conformance_coverage.csv"),
        ("Model", "Points", *COVERAGE_NAMES),
        [
            (name, report.points, *(_covered(report.coverage.get(quantity)) for quantity in COVERAGE_NAMES))
            for name, report in reports.items()
        ],
    )
    checks = [result.check for result in next(iter(reports.values())).results]
    by_model = {name: {r.check: r for r in report.results} for name, report in reports.items()}
    write_csv(
        context.path("conformance_evaluations.csv"),
        ("Check", *names),
        [
            (check, *(f"{by_model[n][check].evaluations} ({by_model[n][check].points})" for n in names))
            for check in checks
        ],
    )
    verdicts = ", ".join(f"``{name}`` {'passes' if r.passed(strict=True) else 'FAILS'}" for name, r in reports.items())
    write_text(context.path("conformance.inc"), [f"With ``--strict``: {verdicts}.", ""])


def _covered(bounds: Sequence[float] | None) -> str:
    if bounds is None:
        return ""
    low, high = bounds
    return f"{low:.4g}" if low == high else f"{low:.4g} to {high:.4g}"


SECTIONS: dict[str, Callable[[Context], None]] = {
    "parity": section_parity,
    "gradients": section_gradients,
    "step_study": section_step_study,
    "mesh": section_mesh,
    "lattices": section_lattices,
    "polars": section_polars,
    "mach": section_mach,
    "korn_oas": section_korn_oas,
    "drag_rise": section_drag_rise,
    "buildup_mission": section_buildup_mission,
    "optimize": section_optimize,
    "trim": section_trim,
    "performance": section_performance,
    "provenance": section_provenance,
    "conformance": section_conformance,
}


LONGEST_FIRST = ("parity", "conformance", "trim", "optimize", "gradients", "buildup_mission", "mesh", "step_study")
"""The slowest sections, slowest first (the timings on the page): a parallel run starts them first."""


def _exit_with_parent(parent: int) -> None:
    """In a section's process: end it when the generator is gone (killed, its sections are orphans)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def _expected_rank(name: str) -> int:
    return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)


def run_section(name: str, output: Path, quick: bool) -> tuple[list[Path], float]:
    """Run one section in this process; return the files it wrote and its wall time (s)."""
    context = Context(output=output, quick=quick, written=[], timings={}, section=name)
    start = time.perf_counter()
    with warnings.catch_warnings():
        # scipy's sparse-matrix deprecation notices from inside OpenConcept; not ours to fix.
        warnings.simplefilter("ignore", FutureWarning)
        SECTIONS[name](context)
    return context.written, time.perf_counter() - start


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--quick", action="store_true", help="skip the missions (their files say so), reduce every study: CI's docs"
    )
    parser.add_argument("--output", type=Path, default=OUTPUT_DIR, help=f"output directory (default {OUTPUT_DIR})")
    parser.add_argument(
        "--jobs",
        type=int,
        default=len(os.sched_getaffinity(0)),
        help="sections run at once, each in a process of its own (default: the cores available)",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        choices=[name for name in SECTIONS if name != "provenance"],
        metavar="SECTION",
        help="run only these sections (also those --quick skips); provenance.inc is not rewritten",
    )
    args = parser.parse_args(argv)
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    args.output.mkdir(parents=True, exist_ok=True)
    context = Context(output=args.output, quick=args.quick, written=[], timings={})
    # The sections are independent (none reads another's files); provenance, which reports the
    # others' times, runs last in this process.
    if args.only:
        chosen = [name for name in SECTIONS if name in args.only]
    else:
        chosen = [name for name in SECTIONS if (not args.quick or name in QUICK_SECTIONS) and name != "provenance"]
    order = {name: number for number, name in enumerate(chosen, start=1)}

    def done(name: str, written: list[Path], seconds: float) -> None:
        context.written.extend(written)
        context.timings[name] = seconds
        finished = f"section {order[name]}/{len(chosen)}: {name} done in {seconds:.1f} s"
        print(f"generate: {finished}", file=sys.stderr, flush=True)

    if args.jobs == 1:
        for name in chosen:
            print(f"generate: section {order[name]}/{len(chosen)}: {name} ...", file=sys.stderr, flush=True)
            done(name, *run_section(name, args.output, args.quick))
    else:
        # Fresh interpreters (spawn): OpenMDAO and the engines are not forked half-initialized.
        with ProcessPoolExecutor(
            args.jobs,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        ) as pool:
            futures = {}
            # The longest first, so that the last to finish is a short one.
            print(f"generate: {len(chosen)} sections, {args.jobs} at a time", file=sys.stderr, flush=True)
            for name in sorted(chosen, key=_expected_rank):
                futures[pool.submit(run_section, name, args.output, args.quick)] = name
            for future in as_completed(futures):
                done(futures[future], *future.result())
    context.timings = {name: context.timings[name] for name in chosen}  # the page lists them in section order
    if args.quick and not args.only:
        # The page includes every section's files: those --quick skips say so instead.
        for name in SECTIONS:
            if name not in QUICK_SECTIONS:
                context.section = name
                write_placeholders(context)
    if not args.only and (not args.quick or "provenance" in QUICK_SECTIONS):
        context.section = "provenance"
        section_provenance(context, jobs=args.jobs)
    for path in context.written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
