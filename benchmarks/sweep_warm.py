"""Time the shipped 16-point ``cdadt sweep`` warm-started against the same sweep flown cold, on 1 and 2 ranks.

    .venv/bin/python benchmarks/sweep_warm.py [--num-nodes 11] [--ranks 1,2]

The design is the shipped case's ``[sweep]`` (a 4 x 4 full factorial over S_ref 126..141 m² and
AR 8.5..10.5). For each rank count, the same ``cdadt sweep --json`` command runs twice, as a user
runs it, each in a fresh temporary directory and timed from outside: once with ``--cold`` (every
point flies the staged start, as before warm starts) and once warm (the default: each point
solved once from the converged state of the nearest point its rank has flown).

Printed per run: the wall and CPU time (of the child processes, every rank included), the wall
per point (wall time x ranks / points, start-up and record included), the median of the points'
own wall times, and how many points started warm; then, per rank count, the warm / cold ratios
(target: per-point wall <= 0.5) and the largest relative difference between the warm and the
cold numbers (block fuel, TOFL, MTOW; the Newton tolerance bounds it, target <= 1e-8).
On a shared machine read the load averages printed before and after, and the CPU ratio beside
the wall ratio: other jobs on the cores take from the wall times of whichever run they overlap.
"""

from __future__ import annotations

import argparse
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
COMPARED = ("block_fuel_kg", "tofl_m", "mtow_kg")


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def launcher(ranks: int) -> list[str]:
    if ranks == 1:
        return []
    beside = Path(sys.executable).parent / "mpiexec"
    mpiexec = str(beside) if beside.exists() else shutil.which("mpiexec")
    if mpiexec is None:
        raise SystemExit("no mpiexec: install the MPI extra, pip install -e '.[mpi]'")
    return [mpiexec, "-n", str(ranks)]


def sweep(num_nodes: int, ranks: int, cold: bool) -> tuple[float, float, dict]:
    """Run the shipped sweep once; return its wall time, its CPU time and its JSON document."""
    command = [sys.executable, "-m", "cdadt", "sweep", "--set", f"mission.num_nodes={num_nodes}", "--json"]
    if cold:
        command.append("--cold")
    with tempfile.TemporaryDirectory() as where:
        start, cpu = time.perf_counter(), children_cpu()
        completed = subprocess.run([*launcher(ranks), *command], cwd=where, capture_output=True, text=True, check=False)
        elapsed, cpu = time.perf_counter() - start, children_cpu() - cpu
    if completed.returncode != 0:
        raise SystemExit(
            f"the {'cold' if cold else 'warm'} sweep on {ranks} rank(s) failed:\n{completed.stderr[-3000:]}"
        )
    return elapsed, cpu, json.loads(completed.stdout)


def largest_difference(warm: dict, cold: dict) -> float:
    """Return the largest relative difference of the compared numbers between two documents."""
    worst = 0.0
    for hot, reference in zip(warm["results"], cold["results"], strict=True):
        for key in COMPARED:
            if hot[key] is None or reference[key] is None:
                if (hot[key] is None) != (reference[key] is None):
                    return float("inf")  # converged in one, failed in the other
                continue
            worst = max(worst, abs(hot[key] - reference[key]) / abs(reference[key]))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--num-nodes", type=int, default=11, help="nodes per phase (default 11, the case's)")
    parser.add_argument("--ranks", default="1,2", help="comma-separated rank counts (default 1,2)")
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}  ({os.cpu_count()} CPUs)")
    log = RatioLog(__file__)
    for ranks in (int(text) for text in args.ranks.split(",")):
        runs = {}
        for label, cold in (("cold", True), ("warm", False)):
            wall, cpu, document = sweep(args.num_nodes, ranks, cold)
            points = document["points"]
            rows = document["results"]
            warm_points = sum(row["start"].startswith("from point") for row in rows)
            per_point = wall * ranks / points
            median = statistics.median(row["wall_time_s"] for row in rows)
            runs[label] = (per_point, cpu, median, document)
            print(
                f"{ranks} rank(s), {label}: {points} points ({document['failed']} failed, {warm_points} started warm) "
                f"in {wall:6.1f} s wall, {cpu:6.1f} s CPU; {per_point:5.2f} s wall per point per rank, "
                f"median point {median:5.2f} s"
            )
        (cold_point, cold_cpu, cold_median, cold_doc), (warm_point, warm_cpu, warm_median, warm_doc) = (
            runs["cold"],
            runs["warm"],
        )
        ratio = log.add(f"{ranks} rank(s), per-point wall: warm / cold", warm_point / cold_point, "<=", 0.5)
        difference = log.add(
            f"{ranks} rank(s), warm against cold: largest relative difference in {', '.join(COMPARED)}",
            largest_difference(warm_doc, cold_doc),
            "<=",
            1e-8,
        )
        print(
            f"{ranks} rank(s), warm / cold: per-point wall {ratio.value:.2f} ({ratio.verdict()}), "
            f"median point {warm_median / cold_median:.2f}, CPU {warm_cpu / cold_cpu:.2f}; "
            f"largest relative difference in {', '.join(COMPARED)}: {difference.value:.1e} ({difference.verdict()})"
        )
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    log.save()


if __name__ == "__main__":
    main()
