"""Time the cdadt polar mission against OpenConcept's own B738_sizing, in the same process.

    .venv/bin/python benchmarks/mission_polar.py [--repeat 5] [--num-nodes 11]

Each repetition flies OpenConcept's ``run_738_sizing_analysis`` and the cdadt ``Study`` of the
shipped B738 case (``parabolic_polar``), alternating which goes first so that drift in machine
load falls on both; both have their Newton output captured and OpenMDAO's reports off. One
untimed run of each comes first (imports, the CFM56 surrogate). Then ``compute_totals`` of block
fuel with respect to the five wing/polar inputs is timed on each converged problem. Printed: the
median and best of each and the ratio cdadt / OpenConcept (target <= 1.05), in process CPU time
(the solve is single-threaded; CPU time is what other jobs on a shared machine disturb least)
and in wall time; the ratios are kept for the verification page (``ratios.py``).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import time

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported; the example would write reports

from openconcept.examples.B738_sizing import run_738_sizing_analysis
from ratios import RatioLog

from cdadt.adapter import Study
from cdadt.adapter.mission.analysis import BLOCK_FUEL
from cdadt.adapter.mission.engine_surrogate import install_engine_deck
from cdadt.cases import load_case

WING = ["ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper", "ac|aero|polar|e"]


class Stopwatch:
    """Wall and process CPU time of a block."""

    def __enter__(self):
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.wall, time.process_time() - self.cpu


def fly_reference(num_nodes: int):
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        problem = run_738_sizing_analysis(num_nodes=num_nodes)
    return watch, problem


def fly_cdadt(num_nodes: int):
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        # iprint=2 as the example sets it, so the two solvers do identical work.
        study = Study(load_case(settings=[f"mission.num_nodes={num_nodes}"]), iprint=2)
        result = study.run()
    if not result.converged:
        raise SystemExit(f"cdadt mission did not converge: {result.message}")
    return watch, study.problem


def time_totals(problem, repeat: int) -> list[Stopwatch]:
    watches = []
    for _ in range(repeat):
        with Stopwatch() as watch:
            problem.compute_totals(of=[BLOCK_FUEL], wrt=WING)
        watches.append(watch)
    return watches


TARGET = 1.05
"""cdadt's mission at most 5 % dearer than OpenConcept's own (median CPU time)."""


def report(
    label: str, reference: list[Stopwatch], cdadt: list[Stopwatch], log: RatioLog, target: float | None = None
) -> None:
    print(label)
    for clock in ("cpu", "wall"):
        ref = [getattr(w, clock) for w in reference]
        new = [getattr(w, clock) for w in cdadt]
        ref_median, new_median = statistics.median(ref), statistics.median(new)
        print(
            f"  {clock:4s} OpenConcept B738_sizing  median {ref_median:8.4f} s  best {min(ref):8.4f} s  (n={len(ref)})"
        )
        print(
            f"  {clock:4s} cdadt parabolic_polar    median {new_median:8.4f} s  best {min(new):8.4f} s  (n={len(new)})"
        )
        ratio = log.add(
            f"{label}, {clock}: cdadt / OpenConcept B738_sizing (median)",
            new_median / ref_median,
            *(("<=", target) if target is not None and clock == "cpu" else ()),
        )
        print(
            f"  {clock:4s} ratio cdadt/OpenConcept  median {ratio.value:.3f} best {min(new) / min(ref):.3f}  "
            f"{ratio.verdict()}"
        )


def main() -> None:
    install_engine_deck()  # OpenConcept's reference flies cdadt's shipped CFM56 deck too
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed missions of each (default 5)")
    parser.add_argument("--num-nodes", type=int, default=11, help="nodes per phase (default 11)")
    args = parser.parse_args()

    fly_reference(args.num_nodes)
    fly_cdadt(args.num_nodes)

    reference_times, cdadt_times, reference_totals, cdadt_totals = [], [], [], []
    for repetition in range(args.repeat):
        runs = [("reference", fly_reference), ("cdadt", fly_cdadt)]
        if repetition % 2:
            runs.reverse()
        for name, fly in runs:
            elapsed, problem = fly(args.num_nodes)
            totals = time_totals(problem, 3)
            if name == "reference":
                reference_times.append(elapsed)
                reference_totals.extend(totals)
            else:
                cdadt_times.append(elapsed)
                cdadt_totals.extend(totals)
        done = f"{repetition + 1}/{args.repeat}"
        print(f"repetition {done}: reference {reference_times[-1].cpu:.2f} s, cdadt {cdadt_times[-1].cpu:.2f} s (CPU)")

    print(f"\nB738 sizing mission, {args.num_nodes} nodes per phase (setup + staged solves)")
    log = RatioLog(__file__)
    report("mission", reference_times, cdadt_times, log, target=TARGET)
    report("compute_totals of block fuel w.r.t. S_ref, AR, c4sweep, taper, e", reference_totals, cdadt_totals, log)
    log.save()


if __name__ == "__main__":
    main()
