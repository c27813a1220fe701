"""Time whole ``cdadt run`` processes: the polar against the vortex lattice, in pairs, in one run.

    .venv/bin/python benchmarks/startup.py [--pairs 3] [--model vortex_lattice]

Each pair runs ``python -m cdadt run`` (the shipped case with ``parabolic_polar``) and
``python -m cdadt run --model vortex_lattice`` as child processes, one after the other, the
order alternating from pair to pair so that a drift in the machine's load falls on both alike.
Measured per process, from the kernel's accounting of that child (``os.wait4``): CPU time (user
plus system), wall time and peak resident memory. Printed: every pair, the median of each
quantity, and the lattice-to-polar ratios (the median of the per-pair ratios, and the ratio of the
medians) against the target of 1.15. On a shared machine read CPU time: wall time includes the
waits for other processes' cores.

Also printed, from one more child each: what discovering the installed models costs
(``installed_models()``, CPU time) and which engines (optvl, OpenMDAO, OpenAeroStruct, JAX) it
imports — none, as each plugin imports its engine only when a model is evaluated.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

from ratios import RatioLog

TARGET = 1.15
"""Whole-process cost of ``cdadt run --model vortex_lattice`` over ``cdadt run``, at most."""

ENGINES = ("optvl", "openmdao", "openaerostruct", "jax", "openconcept")

DISCOVERY = """
import sys, time
start = time.process_time()
from cdadt.plugins import installed_models
records = installed_models()
cpu = time.process_time() - start
loaded = sorted({name.split('.')[0] for name in sys.modules} & set(sys.argv[1:]))
print(f"{cpu:.3f} {len(records)} {','.join(loaded) or '-'}")
"""


@dataclass(frozen=True)
class Measured:
    """One child process: CPU seconds (user + system), wall seconds, peak memory in MiB, exit status."""

    cpu: float
    wall: float
    memory: float
    status: int


def run_child(arguments: list[str]) -> Measured:
    """Run ``arguments`` with output discarded and return what the kernel accounted to it."""
    start = time.perf_counter()
    child = subprocess.Popen(arguments, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - start
    child.returncode = os.waitstatus_to_exitcode(status)  # reaped here: keep Popen from waiting again
    return Measured(usage.ru_utime + usage.ru_stime, wall, usage.ru_maxrss / 1024.0, child.returncode)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=3, help="pairs of processes to run (default 3)")
    parser.add_argument("--model", default="vortex_lattice", help="the model timed against the polar")
    args = parser.parse_args()
    base = [sys.executable, "-m", "cdadt", "run"]
    commands = {"parabolic_polar": base, args.model: [*base, "--model", args.model]}
    names = list(commands)

    print(f"cdadt run, whole process: {args.pairs} pairs of {' / '.join(names)}")
    print(f"{'pair':>4}  {'model':<16} {'CPU s':>7} {'wall s':>7} {'peak MiB':>9}")
    results: dict[str, list[Measured]] = {name: [] for name in names}
    for pair in range(args.pairs):
        for name in names if pair % 2 == 0 else reversed(names):
            measured = run_child(commands[name])
            if measured.status != 0:
                print(f"{' '.join(commands[name][2:])} exited with status {measured.status}", file=sys.stderr)
                return 1
            results[name].append(measured)
            print(f"{pair + 1:>4}  {name:<16} {measured.cpu:7.2f} {measured.wall:7.2f} {measured.memory:9.1f}")

    polar, model = (results[name] for name in names)
    print()
    print(f"{'median':<22} {'CPU s':>7} {'wall s':>7} {'peak MiB':>9}")
    for name in names:
        runs = results[name]
        print(
            f"{name:<22} {statistics.median(r.cpu for r in runs):7.2f} "
            f"{statistics.median(r.wall for r in runs):7.2f} {statistics.median(r.memory for r in runs):9.1f}"
        )
    print()
    print(f"ratio {args.model} / parabolic_polar (target <= {TARGET}):")
    log = RatioLog(__file__)
    for label, field in (("CPU", "cpu"), ("wall", "wall"), ("peak memory", "memory")):
        per_pair = [getattr(m, field) / getattr(p, field) for m, p in zip(model, polar, strict=True)]
        of_medians = statistics.median(getattr(m, field) for m in model) / statistics.median(
            getattr(p, field) for p in polar
        )
        target = () if field == "memory" else ("<=", TARGET)
        ratio = log.add(
            f"whole process, {label}: {args.model} / parabolic_polar (median of pairs)",
            statistics.median(per_pair),
            *target,
        )
        print(
            f"  {label:<12} median of pairs {ratio.value:.3f}  "
            f"(pairs {', '.join(f'{r:.3f}' for r in per_pair)}; ratio of medians {of_medians:.3f})  {ratio.verdict()}"
        )

    completed = subprocess.run(
        [sys.executable, "-c", DISCOVERY, *ENGINES], capture_output=True, text=True, check=True
    ).stdout.split()
    print()
    print(
        f"discovery (installed_models(), {completed[1]} models): {completed[0]} s CPU; "
        f"engines imported: {completed[2].replace(',', ', ') if completed[2] != '-' else 'none'}"
    )
    log.save()
    return 0


if __name__ == "__main__":
    sys.exit(main())
