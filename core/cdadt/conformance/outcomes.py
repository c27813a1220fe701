"""How a check reports: pass by returning, fail by asserting, warn, or skip; and what a run records."""

from __future__ import annotations

import math
import unittest
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal

__all__ = [
    "COVERAGE_NAMES",
    "PROBING_CHECKS",
    "STATUSES",
    "CheckResult",
    "CheckSkipped",
    "ConformanceReport",
    "ConformanceWarning",
    "Measurement",
    "Status",
    "merge_coverage",
]

COVERAGE_NAMES: tuple[str, ...] = (
    "CL",
    "mach",
    "altitude",
    "dynamic_pressure",
    "area",
    "AR",
    "sweep",
    "taper",
    "e",
    "CD0",
)
"""The inputs a report's ``coverage`` states: the flight condition's, the wing's, then the build arguments."""

PROBING_CHECKS: tuple[str, ...] = ("bad_input", "physical_drag")
"""Checks that probe beyond the panel on purpose (Mach 5, aspect ratio 200, a NaN span efficiency).

Their points count in a report's ``points`` but not in its ``coverage``, which states the
envelope the model was checked over; each one's own result states its own.
"""


Status = Literal["passed", "failed", "warning", "skipped", "error"]

STATUSES: tuple[Status, ...] = ("passed", "failed", "warning", "skipped", "error")
"""Every status a check can end in. ``failed`` and ``error`` fail a model; ``warning`` only under ``--strict``."""


class ConformanceWarning(UserWarning):
    """Issued (with :func:`warnings.warn`) by a check that found something suspicious but not wrong.

    Under pytest it appears in the warnings summary; ``-W error::cdadt.conformance.ConformanceWarning``
    turns it into a failure, which is what ``cdadt check --strict`` does.
    """


class CheckSkipped(unittest.SkipTest):
    """Raised by a check that cannot judge the model, e.g. because a precondition another check owns fails.

    A subclass of :class:`unittest.SkipTest`, so pytest reports it as a skip without any glue.
    """


@dataclass(frozen=True)
class Measurement:
    """What a check that measures an error returns when it passes: the worst error and the tolerance.

    Attributes
    ----------
    worst_error : float
        The largest error found, in the check's own measure.
    tolerance : float
        The largest it may be.
    detail : str
        Where the worst error is, and anything else worth reporting on a pass.
    """

    worst_error: float
    tolerance: float
    detail: str = ""

    def summary(self) -> str:
        """Return the one line a passed check's message carries."""
        text = f"worst error {self.worst_error:.2g} (tolerance {self.tolerance:g})"
        return f"{text}: {self.detail}" if self.detail else text


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check on one model.

    Attributes
    ----------
    check : str
        The check id, e.g. ``"gradient_accuracy"``.
    status : str
        One of :data:`STATUSES`.
    message : str
        What was found, in one or a few sentences; on a pass, empty or the measurement's summary.
    seconds : float
        Wall time the check took.
    worst_error, tolerance : float or None
        For a check that measures an error (the derivative checks) and did not fail: the worst
        error found and its tolerance. ``None`` otherwise.
    evaluations : int
        Calls of the model's ``coefficients`` and ``drag_gradients`` the check made (evaluations
        it shared with an earlier check of the run are not repeated, and not counted).
    points : int
        Flight points those calls were asked for, summed over the calls.
    coverage : dict of str to [float, float]
        Every input's lowest and highest value over those calls
        (:data:`~cdadt.conformance.subject.COVERAGE_NAMES`); empty when nothing was evaluated.
    """

    check: str
    status: Status
    message: str
    seconds: float
    worst_error: float | None = None
    tolerance: float | None = None
    evaluations: int = 0
    points: int = 0
    coverage: Mapping[str, Sequence[float]] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """Return the record ``cdadt check --json`` prints for this check."""
        record = asdict(self)
        record["seconds"] = round(self.seconds, 4)
        record["coverage"] = {name: [float(low), float(high)] for name, (low, high) in self.coverage.items()}
        return record


@dataclass(frozen=True)
class ConformanceReport:
    """Every check's result for one model."""

    model: str
    results: tuple[CheckResult, ...]

    @property
    def checks_run(self) -> int:
        """How many checks ran (skipped ones included: they ran and chose not to judge)."""
        return len(self.results)

    def passed(self, strict: bool = False) -> bool:
        """Whether no check failed or errored (and, when ``strict``, none warned)."""
        bad: Sequence[str] = ("failed", "error", "warning") if strict else ("failed", "error")
        return not any(result.status in bad for result in self.results)

    def count(self, status: Status) -> int:
        """Return how many checks ended in ``status``."""
        return sum(result.status == status for result in self.results)

    @property
    def points(self) -> int:
        """Flight points evaluated over every check (what each check's ``points`` sums to)."""
        return sum(result.points for result in self.results)

    @property
    def coverage(self) -> dict[str, list[float]]:
        """Every input's lowest and highest value evaluated: ``{name: [lowest, highest]}``.

        Over every check but those of :data:`PROBING_CHECKS`, whose out-of-domain inputs say
        nothing about where the model was checked.
        """
        return merge_coverage([r.coverage for r in self.results if r.check not in PROBING_CHECKS])


def merge_coverage(coverages: Sequence[Mapping[str, Sequence[float]]]) -> dict[str, list[float]]:
    """Return the union of several coverages: each input from its lowest to its highest."""
    merged: dict[str, list[float]] = {}
    for coverage in coverages:
        for name, (low, high) in coverage.items():
            old = merged.get(name, [math.inf, -math.inf])
            merged[name] = [min(old[0], low), max(old[1], high)]
    return {name: merged[name] for name in COVERAGE_NAMES if name in merged}
