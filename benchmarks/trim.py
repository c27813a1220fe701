"""Time the B738 sizing mission with vortex_lattice flown trimmed and untrimmed, in one process.

    .venv/bin/python benchmarks/trim.py [--repeat 3] [--num-nodes 11]

The two missions fly the same aircraft with the same lattice and the same staged start; the
trimmed one (``b738_trim.toml``, the CG at 0.30 MAC) solves at every node for the wing's and the
tail's lift (Newton's method on the lattice's own moment) and adds the tail's induced drag. Each
repetition is a fresh study (a cold workspace: new solvers, no solved polars), so the lattice's
solves are paid by both; repetitions alternate the order. One untimed mission of each comes first
(imports, the first solver). Printed per repetition and as medians: wall and CPU time and the
ratio trimmed / untrimmed, against the target <= 1.1.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import resource
import statistics
import time
from importlib import resources

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported

from ratios import RatioLog

from cdadt.adapter import Study
from cdadt.adapter.mission.engine_surrogate import install_engine_deck
from cdadt.cases import load_case

TARGET_RATIO = 1.1
KINDS = ("untrimmed", "trimmed")


def _case_path(kind: str) -> str | None:
    if kind == "untrimmed":
        return None  # the shipped b738.toml
    return str(resources.files("cdadt.cases").joinpath("b738_trim.toml"))


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    return own.ru_utime + own.ru_stime


def fly(kind: str, num_nodes: int) -> tuple[float, float, float]:
    """Return wall time, CPU time and block fuel (kg) of a fresh vortex_lattice study of ``kind``."""
    case = load_case(_case_path(kind), model="vortex_lattice", settings=[f"mission.num_nodes={num_nodes}"])
    wall, cpu = time.perf_counter(), _cpu()
    with contextlib.redirect_stdout(io.StringIO()):
        study = Study(case)
        result = study.run()
    wall, cpu = time.perf_counter() - wall, _cpu() - cpu
    if not result.converged:
        raise SystemExit(f"the {kind} mission did not converge: {result.message}")
    study.workspace.close()  # type: ignore[union-attr]
    return wall, cpu, result.block_fuel_kg


def main() -> None:
    install_engine_deck()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed missions of each (default 3)")
    parser.add_argument("--num-nodes", type=int, default=11, help="nodes per phase (default 11)")
    args = parser.parse_args()

    print(f"B738 sizing mission, vortex_lattice, {args.num_nodes} nodes per phase (setup + staged solves)")
    print("untimed first missions (imports, first solver):")
    for kind in KINDS:
        wall, cpu, fuel = fly(kind, args.num_nodes)
        print(f"  {kind:10s} wall {wall:7.2f} s  cpu {cpu:7.2f} s  block fuel {fuel:9.1f} kg")

    times: dict[str, list[tuple[float, float]]] = {kind: [] for kind in KINDS}
    for repetition in range(args.repeat):
        order = KINDS if repetition % 2 == 0 else KINDS[::-1]
        for kind in order:
            times[kind].append(fly(kind, args.num_nodes)[:2])
        line = ", ".join(f"{k} {times[k][-1][0]:.2f} s wall / {times[k][-1][1]:.2f} s cpu" for k in KINDS)
        print(f"repetition {repetition + 1}/{args.repeat}: {line}")

    log = RatioLog(__file__)
    for index, clock in enumerate(("wall", "cpu")):
        median = {kind: statistics.median(t[index] for t in times[kind]) for kind in KINDS}
        ratio = log.add(
            f"mission, {clock}: trimmed / untrimmed (median)",
            median["trimmed"] / median["untrimmed"],
            "<=",
            TARGET_RATIO,
        )
        print(f"\n{clock} time, median of {args.repeat}:")
        for kind in KINDS:
            print(f"  {kind:10s} {median[kind]:8.2f} s")
        print(f"  trimmed / untrimmed {ratio.value:8.3f}  {ratio.verdict()}")
    log.save()


if __name__ == "__main__":
    main()
