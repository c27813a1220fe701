"""The figure of an optimization: convergence history, and the wing before and after, to scale."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cdadt.adapter.drivers.optimize import OptimizationResult
from cdadt.models import TrapezoidalPlanform

__all__ = ["planform_outline", "plot_optimization", "plot_planforms"]


def planform_outline(wing: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Return the closed top-view outline of the whole wing: spanwise y and chordwise x (aft), metres.

    ``wing`` holds ``area``, ``aspect_ratio``, ``sweep`` (degrees) and ``taper``; the root
    leading edge is at the origin and the quarter chord carries the sweep.
    """
    geometry = TrapezoidalPlanform.geometry(wing["area"], wing["aspect_ratio"], wing["sweep"], wing["taper"])
    half, root, tip = geometry["semi_span"], geometry["root_chord"], geometry["tip_chord"]
    tip_le = geometry["tip_leading_edge"]
    y = np.array([0.0, half, half, 0.0, -half, -half, 0.0])
    x = np.array([0.0, tip_le, tip_le + tip, root, tip_le + tip, tip_le, 0.0])
    return y, x


def plot_planforms(
    ax: Any,
    wings: Sequence[tuple[str, Mapping[str, float]]],
    *,
    span_limit: float | None = None,
    styles: Sequence[Mapping[str, Any]] = (),
    legend_columns: int = 1,
) -> None:
    """Draw each ``(label, wing)`` on ``ax`` to scale (equal axes), with an optional span limit.

    The axes keeps the box its layout gives it and widens its data limits to keep the scale, so
    a wide figure shows no empty band; the legend goes below the figure (``ax``'s figure must use
    the constrained layout), where it covers neither the wing nor an axis label.
    """
    defaults = ({"color": "0.45", "linestyle": "--"}, {"color": "tab:blue"}, {"color": "tab:orange"})
    for index, (label, wing) in enumerate(wings):
        style = dict(styles[index] if index < len(styles) else defaults[index % len(defaults)])
        y, x = planform_outline(wing)
        ax.plot(y, x, label=label, **style)
    if span_limit is not None:
        for side in (-1.0, 1.0):
            ax.axvline(side * span_limit / 2.0, color="tab:red", linewidth=0.8, linestyle=":")
        ax.plot([], [], color="tab:red", linewidth=0.8, linestyle=":", label=f"span limit {span_limit:g} m")
    ax.set_aspect("equal", adjustable="datalim")
    ax.invert_yaxis()  # top view, nose up
    ax.set_xlabel("spanwise (m)")
    ax.set_ylabel("chordwise, aft (m)")
    ax.grid(True, linewidth=0.3)
    handles, labels = ax.get_legend_handles_labels()
    ax.figure.legend(handles, labels, fontsize="small", loc="outside lower center", ncols=legend_columns)


def _wing_label(prefix: str, wing: Mapping[str, float]) -> str:
    return (
        f"{prefix}: S {wing['area']:.1f} m², AR {wing['aspect_ratio']:.2f}, "
        f"Λ {wing['sweep']:.1f}°, λ {wing['taper']:.3f}"
    )


def plot_optimization(result: OptimizationResult, path: str | Path, title: str | None = None) -> Path:
    """Write the convergence history and the planforms of ``result`` to ``path``; return the path.

    Left: the objective at every mission evaluation (failed ones marked at the top) and the worst
    constraint violation. Right: the wing at the start and at the optimum, to scale.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(12, 5.5), layout="constrained")
    FigureCanvasAgg(figure)
    grid = figure.add_gridspec(2, 2, width_ratios=(1.0, 1.2))
    ax_objective = figure.add_subplot(grid[0, 0])
    ax_violation = figure.add_subplot(grid[1, 0], sharex=ax_objective)
    ax_wing = figure.add_subplot(grid[:, 1])

    numbers = np.array([e.number for e in result.evaluations])
    objective = np.array([e.objective for e in result.evaluations])
    violation = np.array([e.worst_violation for e in result.evaluations])
    failed = np.array([e.failure is not None for e in result.evaluations], dtype=bool)
    ax_objective.plot(numbers[~failed], objective[~failed], marker="o", markersize=3)
    if failed.any():
        top = np.nanmax(objective) if np.isfinite(objective).any() else 1.0
        ax_objective.plot(numbers[failed], np.full(failed.sum(), top), "x", color="tab:red", label="failed evaluation")
        ax_objective.legend(fontsize="small")
    ax_objective.set_ylabel(f"{result.objective_name} ({result.objective_units})")
    ax_objective.grid(True, linewidth=0.3)
    ax_violation.semilogy(numbers[~failed], np.maximum(violation[~failed], 1e-12), marker="o", markersize=3)
    ax_violation.set_ylabel("worst violation (relative)")
    ax_violation.set_xlabel("mission evaluation")
    ax_violation.grid(True, which="both", linewidth=0.3)

    wings = [("start", result.planforms["initial"])]
    if result.optimum is not None:
        wings.append(("optimum", result.planforms["final"]))
    span = result.constraints.get("span")
    plot_planforms(
        ax_wing,
        [(_wing_label(label, wing), wing) for label, wing in wings],
        span_limit=None if span is None or span.units != "m" else span.upper,
    )
    status = "" if result.success else " (NOT CONVERGED)"
    change = f", {result.objective_name} {100.0 * result.objective_change:+.2f} %" if result.optimum else ""
    figure.suptitle(f"{title or 'Optimization'}: {result.model}{status}{change}")
    path = Path(path)
    figure.savefig(path, dpi=110)
    return path
