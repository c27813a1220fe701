"""The performance section of the verification report: the benchmarks' ratios, as they last ran.

Part of ``docs/verification/generate.py``. The benchmarks (``benchmarks/``) take from minutes to
most of an hour each, so the report does not run them: each writes its ratios at the end of
a run (``benchmarks/ratios.py``), and this section tabulates the last run of every one, saying
when and how it ran, and which have not been run on this machine.
"""

from __future__ import annotations

import importlib.util
import sys
from datetime import datetime
from pathlib import Path
from types import ModuleType

from verification_common import Context, write_csv, write_text

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"
"""The benchmark scripts, and their results in ``_results/`` beside them."""


def _ratios_module() -> ModuleType:
    # Loaded from its file: benchmarks/ is scripts beside each other, not a package on the path.
    if "benchmark_ratios" in sys.modules:
        return sys.modules["benchmark_ratios"]
    spec = importlib.util.spec_from_file_location("benchmark_ratios", BENCHMARKS / "ratios.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses resolve their annotations through sys.modules
    spec.loader.exec_module(module)
    return module


NONE = "none"
"""What a cell without a number holds (no target, no verdict)."""


def _measured(value: float) -> str:
    return f"{value:.3g}" if abs(value) >= 1e-3 or value == 0.0 else f"{value:.1e}"


def _when(run: dict) -> str:
    finished = datetime.fromisoformat(run["finished"]).strftime("%Y-%m-%d %H:%M UTC")
    load = run.get("load_average")
    machine = run.get("machine", {})
    load_text = f", load average {load[0]:.1f}" if load else ""
    return f"``{run['command']}`` on {finished} ({machine.get('cpus', '?')} CPUs{load_text})"


def section_performance(context: Context, results: Path | None = None) -> None:
    """Every benchmark's last recorded ratios against their targets, and which benchmarks have none."""
    ratios = _ratios_module()
    runs = ratios.load_results(ratios.RESULTS_DIR if results is None else results)
    scripts = sorted(path.name for path in BENCHMARKS.glob("*.py") if path.name != "ratios.py")
    rows = []
    for script, run in runs.items():
        if "error" in run:
            rows.append((script, f"unreadable result: {run['error']}", NONE, NONE, NONE))
            continue
        for ratio in run["ratios"]:
            target = NONE if ratio.target is None else f"{ratio.sense} {_measured(ratio.target)}"
            met = NONE if ratio.met is None else ("yes" if ratio.met else "no")
            rows.append((script, ratio.name, _measured(ratio.value), target, met))
    if not rows:
        rows.append(("(none)", "no benchmark has recorded a run on this machine", NONE, NONE, NONE))
    write_csv(context.path("performance.csv"), ("Benchmark", "Ratio", "Measured", "Target", "Met"), rows)

    recorded = [f"``{script}``: {_when(run)}" for script, run in runs.items() if "error" not in run]
    missing = [f"``{script}``" for script in scripts if script not in runs]
    lines = ["Each benchmark's last run, as it recorded itself (``benchmarks/_results/``):", ""]
    lines += [f"- {line}" for line in recorded] or ["- none"]
    lines += ["", f"Not run on this machine: {', '.join(missing)}." if missing else "Every benchmark has been run.", ""]
    write_text(context.path("performance.inc"), lines)
