"""The parts of ``cdadt check``'s summary that say what was evaluated: coverage and evaluations per check."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from cdadt.cli._table import format_table

COVERAGE_COLUMNS = (
    ("CL", "CL", "{:.3g}"),
    ("mach", "Mach", "{:.3g}"),
    ("altitude", "altitude (m)", "{:.0f}"),
    ("dynamic_pressure", "q (Pa)", "{:.0f}"),
    ("area", "area (m^2)", "{:.4g}"),
    ("AR", "AR", "{:.4g}"),
    ("sweep", "sweep (deg)", "{:.3g}"),
    ("taper", "taper", "{:.3g}"),
    ("e", "e", "{:.3g}"),
    ("CD0", "CD0", "{:.3g}"),
)
"""Coverage name, column header, number format."""


def _span(coverage: Mapping[str, Sequence[float]], name: str, shown: str) -> str:
    if name not in coverage:
        return "-"
    low, high = coverage[name]
    return shown.format(low) if low == high else f"{shown.format(low)} to {shown.format(high)}"


def coverage_table(runs: Sequence[Any]) -> str:
    """Return one row per checked configuration: its points and each input's range evaluated."""
    rows = [
        (run.label, f"{run.report.points:,}", *(_span(run.report.coverage, n, f) for n, _, f in COVERAGE_COLUMNS))
        for run in runs
    ]
    return format_table(("model", "points", *(header for _, header, _ in COVERAGE_COLUMNS)), rows)


def evaluations_table(runs: Sequence[Any]) -> str:
    """Return one row per check: its evaluations (and points) in each configuration."""
    checks = list(dict.fromkeys(result.check for run in runs for result in run.results))
    by_run = [{result.check: result for result in run.results} for run in runs]
    rows = []
    for check in checks:
        cells = []
        for results in by_run:
            result = results.get(check)
            cells.append("" if result is None else f"{result.evaluations} ({result.points})")
        rows.append((check, *cells))
    return format_table(("check", *(run.label for run in runs)), rows)


def coverage_tables(runs: Sequence[Any]) -> str:
    """Return both tables with their headings, for the end of the summary."""
    shown = [run for run in runs if run.results and any(result.points for result in run.results)]
    if not shown:
        return ""
    return (
        "\ncoverage (lowest to highest over every point evaluated; bad_input's and physical_drag's probes aside):\n"
        + coverage_table(shown)
        + "\n\nevaluations of coefficients() and drag_gradients() per check (flight points):\n"
        + evaluations_table(shown)
    )
