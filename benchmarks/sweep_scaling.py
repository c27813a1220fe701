"""Time a 16-point ``cdadt sweep`` on 1 and 2 MPI ranks, and the cost of a point against one mission.

    .venv/bin/python benchmarks/sweep_scaling.py [--levels 4] [--num-nodes 11] [--ranks 2]

The design is a full factorial of the B738 case over S_ref (126..141 m²; below about 124 m² this
mission's takeoff does not converge) and AR (8.5..10.5), ``levels`` x ``levels`` points.

First one mission is flown in this process (``Study.run``, what ``cdadt run`` does, after an
untimed one for the imports and the CFM56 surrogate): the reference cost of a point. Then the same
``cdadt sweep`` command runs as a user runs it, once serially and once under ``mpiexec -n RANKS``,
each in a fresh temporary directory, timed from outside (start-up, imports, the record and its
consolidation included).

Printed: the wall and CPU times (CPU of the child processes, every rank included), the speedup
(target >= 1.7 on 2 ranks), the per-point cost (wall time times ranks over points) and its ratio
to the single mission, the start-up and record overhead, and whether the two records agree
(everything but the mission's numbers identical; those to the Newton tolerance, since each run
warm-starts a point from a neighbour on its rank). Needs ``cdadt[mpi]`` for the parallel run.
On a shared machine read the load averages printed before and after: other jobs on the two
cores take directly from the speedup.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ratios import RatioLog

os.environ["OPENMDAO_REPORTS"] = "0"
MISSION_RESULTS = ("mtow_kg", "oew_kg", "block_fuel_kg", "total_fuel_kg", "tofl_m")


def one_mission(num_nodes: int) -> tuple[float, float]:
    from cdadt.adapter import Study
    from cdadt.cases import load_case

    case = load_case(settings=[f"mission.num_nodes={num_nodes}"])
    with contextlib.redirect_stdout(io.StringIO()):
        Study(case).run()  # untimed: imports, the surrogate
        start, cpu = time.perf_counter(), time.process_time()
        result = Study(case).run()
        elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
    if not result.converged:
        raise SystemExit(f"the reference mission did not converge: {result.message}")
    return elapsed, cpu


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def sweep(levels: int, num_nodes: int, ranks: int) -> tuple[float, float, dict]:
    design = [
        "--vary",
        f"ac|geom|wing|S_ref=126:141:{levels}",
        "--vary",
        f"ac|geom|wing|AR=8.5:10.5:{levels}",
        "--set",
        f"mission.num_nodes={num_nodes}",
    ]
    launcher = []
    if ranks > 1:
        mpiexec = Path(sys.executable).parent / "mpiexec"
        mpiexec = str(mpiexec) if mpiexec.exists() else shutil.which("mpiexec")
        if mpiexec is None:
            raise SystemExit("no mpiexec: install the MPI extra, pip install -e '.[mpi]'")
        launcher = [mpiexec, "-n", str(ranks)]
    with tempfile.TemporaryDirectory() as where:
        start, cpu = time.perf_counter(), children_cpu()
        completed = subprocess.run(
            [*launcher, sys.executable, "-m", "cdadt", "sweep", *design, "--json"],
            cwd=where,
            capture_output=True,
            text=True,
            check=False,
        )
        elapsed, cpu = time.perf_counter() - start, children_cpu() - cpu
    if completed.returncode != 0:
        raise SystemExit(f"the sweep on {ranks} rank(s) failed:\n{completed.stderr[-3000:]}")
    return elapsed, cpu, json.loads(completed.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", type=int, default=4, help="levels per variable (default 4: 16 points)")
    parser.add_argument("--num-nodes", type=int, default=11)
    parser.add_argument("--ranks", type=int, default=2)
    args = parser.parse_args()
    points = args.levels**2
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} CPUs)")

    mission, mission_cpu = one_mission(args.num_nodes)
    print(
        f"one mission in this process (Study.run, {args.num_nodes} nodes): "
        f"{mission:.2f} s wall, {mission_cpu:.2f} s CPU"
    )
    serial_wall, serial_cpu, serial = sweep(args.levels, args.num_nodes, 1)
    parallel_wall, parallel_cpu, parallel = sweep(args.levels, args.num_nodes, args.ranks)

    def others(document):
        """Every field but the wall times, the starts and the mission's numbers."""
        skipped = ("wall_time_s", "start", *MISSION_RESULTS)
        return [{k: v for k, v in row.items() if k not in skipped} for row in document["results"]]

    def largest_difference(first, second):
        """The largest relative difference of the mission's numbers (NaN-free rows), inf if one failed alone."""
        worst = 0.0
        for row, other in zip(first["results"], second["results"], strict=True):
            for key in MISSION_RESULTS:
                if (row[key] is None) != (other[key] is None):
                    return float("inf")
                if row[key] is not None:
                    worst = max(worst, abs(row[key] - other[key]) / abs(other[key]))
        return worst

    for label, wall, cpu, ranks, document in (
        ("1 rank ", serial_wall, serial_cpu, 1, serial),
        (f"{args.ranks} ranks", parallel_wall, parallel_cpu, args.ranks, parallel),
    ):
        point_times = [row["wall_time_s"] for row in document["results"]]
        per_point = wall * ranks / points
        overhead = wall - sum(point_times) / ranks
        print(
            f"{label}: {points} points in {wall:6.1f} s wall; {per_point:5.2f} s per point per rank "
            f"({per_point / mission:.2f} x one mission); median point {statistics.median(point_times):.2f} s; "
            f"start-up and record {overhead:4.1f} s; CPU {cpu:6.1f} s ({cpu / points:.2f} s per point, "
            f"{cpu / points / mission_cpu:.2f} x one mission's CPU); "
            f"{document['failed']} failed"
        )
    log = RatioLog(__file__)
    speedup = log.add(
        f"speedup on {args.ranks} ranks: serial wall / parallel wall", serial_wall / parallel_wall, ">=", 1.7
    )
    print(
        f"speedup on {args.ranks} ranks: {speedup.value:.2f} ({speedup.verdict()})  "
        f"efficiency {speedup.value / args.ranks:.0%}"
    )
    print(
        f"CPU cost of going parallel: {parallel_cpu / serial_cpu:.2f} x the serial run's CPU time "
        f"(what {args.ranks} ranks would cost on idle cores; the wall-time speedup above also depends on the load)"
    )
    # A point warm-starts from a neighbour on its rank, which the split decides: the mission's numbers
    # then agree with the serial run's to the Newton tolerance, not bit for bit.
    difference = log.add(
        f"{args.ranks} ranks against 1: largest relative difference of the mission results",
        largest_difference(parallel, serial),
        "<=",
        1e-8,
    )
    print(
        f"records agree: inputs, span and flags identical {others(serial) == others(parallel)}; mission results "
        f"to {difference.value:.1e} relative ({difference.verdict()})"
    )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    log.save()


if __name__ == "__main__":
    main()
