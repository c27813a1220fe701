"""What a benchmark measured against its targets, kept for the verification page's performance table.

Every benchmark prints its ratios as it measures them and, at the end of the run, writes them
with :meth:`RatioLog.save` to ``benchmarks/_results/<script>.json`` (git-ignored: a
measurement of one machine on one day, not a source). ``docs/verification/generate.py`` reads
the newest file of each script with :func:`load_results` and tabulates them; a benchmark that
has not been run there is listed as such.
"""

from __future__ import annotations

import json
import os
import platform
import sys
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path

__all__ = ["RESULTS_DIR", "Ratio", "RatioLog", "load_results"]

RESULTS_DIR = Path(__file__).resolve().with_name("_results")
"""Where each benchmark's last run is kept, one JSON file per script."""

SENSES = ("<=", ">=", "")
"""How a ratio is judged against its target: at most, at least, or not at all (reported only)."""


@dataclass(frozen=True)
class Ratio:
    """One measured ratio: what it compares, its value, and the target it is held to."""

    name: str
    value: float
    sense: str = ""
    target: float | None = None

    def __post_init__(self) -> None:
        if self.sense not in SENSES or (self.sense == "") != (self.target is None):
            raise ValueError(f"ratio {self.name!r}: sense {self.sense!r} and target {self.target!r} do not match")

    @property
    def met(self) -> bool | None:
        """Whether the value meets the target; None when there is no target."""
        if self.target is None:
            return None
        return self.value <= self.target if self.sense == "<=" else self.value >= self.target

    def verdict(self) -> str:
        """``"target <= 1.2: met"``, or an empty string without a target."""
        if self.target is None:
            return ""
        return f"target {self.sense} {self.target:g}: {'met' if self.met else 'NOT met'}"


@dataclass
class RatioLog:
    """The ratios of one benchmark run, in the order measured."""

    script: str
    ratios: list[Ratio] = field(default_factory=list)

    def add(self, name: str, value: float, sense: str = "", target: float | None = None) -> Ratio:
        """Record a ratio and return it (print its :meth:`Ratio.verdict` beside the number)."""
        ratio = Ratio(name, float(value), sense, target)
        self.ratios.append(ratio)
        return ratio

    def save(self, directory: Path = RESULTS_DIR) -> Path:
        """Write the run (ratios, command line, machine, time) to ``directory/<script>.json``."""
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"{Path(self.script).stem}.json"
        document = {
            "script": Path(self.script).name,
            "command": " ".join([Path(sys.argv[0]).name, *sys.argv[1:]]),
            "finished": datetime.now(UTC).isoformat(timespec="seconds"),
            "machine": {"cpus": os.cpu_count(), "python": platform.python_version(), "system": platform.system()},
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "ratios": [asdict(ratio) for ratio in self.ratios],
        }
        path.write_text(json.dumps(document, indent=2) + "\n")
        print(f"ratios written to {path}")
        return path


def load_results(directory: Path = RESULTS_DIR) -> dict[str, dict]:
    """Return each recorded benchmark run in ``directory``, by script name, its ratios as :class:`Ratio`.

    A file that cannot be read is returned as ``{"error": message}`` under its script's name,
    so that the table says so instead of dropping the benchmark.
    """
    runs: dict[str, dict] = {}
    for path in sorted(directory.glob("*.json")) if directory.is_dir() else []:
        script = f"{path.stem}.py"
        try:
            document = json.loads(path.read_text())
            document["ratios"] = [Ratio(**ratio) for ratio in document["ratios"]]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            runs[script] = {"error": f"{path.name}: {exc}"}
            continue
        runs[script] = document
    return runs
