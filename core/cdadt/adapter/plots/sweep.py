"""The trade-study figure: a result over two swept inputs, with the field-length and span limits.

The result is drawn as filled contours over the converged points (a triangulation, so a full
factorial grid, a Latin hypercube and an explicit list are drawn alike); each limit is drawn as
its boundary line, the side beyond it hatched as infeasible; failed points are marked with a
red cross. A sweep of one variable is drawn as the result against it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cdadt.adapter.drivers.sweep import SweepOutcome
from cdadt.schema import RESULTS, SPAN_KEY

__all__ = ["plot_sweep"]

_LABELS = {
    **{key: f"{entry.label[0].upper()}{entry.label[1:]} ({entry.units})" for key, entry in RESULTS.items()},
    SPAN_KEY: "Wing span (m)",
}


_INPUT_LABELS = {
    "ac|geom|wing|S_ref": "wing area S_ref",
    "ac|geom|wing|AR": "wing aspect ratio AR",
    "ac|geom|wing|c4sweep": "wing quarter-chord sweep Λ",
    "ac|geom|wing|taper": "wing taper ratio λ",
    "ac|aero|polar|e": "span efficiency e",
    "ac|propulsion|engine|rating": "engine rating",
    "ac|weights|W_payload": "payload",
}

_UNIT_LABELS = {"m**2": "m²", "deg": "°", "m**3": "m³", "kg": "kg", "m": "m", "lbf": "lbf", "kn": "kn"}


def input_label(name: str, units: str | None) -> str:
    """Return the axis label of a swept aircraft input: what it is in words, then its units.

    >>> input_label("ac|geom|wing|S_ref", "m**2")
    'wing area S_ref (m²)'
    >>> input_label("ac|geom|fuselage|length", "ft")
    'fuselage length (ft)'
    """
    parts = name.removeprefix("ac|").split("|")
    words = _INPUT_LABELS.get(name) or " ".join(parts[1:] if len(parts) > 1 else parts).replace("_", " ")
    return words + (f" ({_UNIT_LABELS.get(units, units)})" if units else "")


def plot_sweep(outcome: SweepOutcome, path: str | Path, result: str = "block_fuel_kg") -> Path:
    """Write the figure of ``outcome``'s ``result`` over its first two swept inputs; return the path.

    The format follows the file suffix (png, pdf, svg, ...); drawn with matplotlib's Agg backend.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    settings = outcome.plan.settings
    bands = settings.bands
    limits = settings.limits
    points = outcome.results
    figure = Figure(figsize=(8, 6.8))
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    names = [band.name for band in bands[:2]]
    labels = [input_label(name, band.units) for name, band in zip(names, bands, strict=False)]
    converged = [p for p in points if p.converged and np.isfinite(p.values[result])]
    failed = [p for p in points if not p.converged]
    value = np.array([p.values[result] for p in converged])

    if len(names) == 1:
        x = np.array([p.inputs[names[0]] for p in converged])
        order = np.argsort(x)
        ax.plot(x[order], value[order], "o-", color="tab:blue", label=_LABELS[result])
        infeasible = [p for p in converged if not p.feasible(limits)]
        if infeasible:
            ax.plot(
                [p.inputs[names[0]] for p in infeasible],
                [p.values[result] for p in infeasible],
                "o",
                mfc="white",
                mec="tab:red",
                ms=8,
                label="infeasible (TOFL or span beyond its limit)",
            )
        if failed:
            ax.plot(
                [p.inputs[names[0]] for p in failed],
                np.full(len(failed), np.nanmin(value) if len(value) else 0.0),
                "x",
                color="red",
                ms=9,
                mew=2,
                label="failed",
            )
        ax.set_xlabel(labels[0])
        ax.set_ylabel(_LABELS[result])
    else:
        _two_variables(ax, figure, names, labels, converged, failed, points, value, result, limits)
    ax.margins(0.06)
    ax.grid(True, alpha=0.3)
    # Below the axes, so that it hides no part of the design space.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize="small", frameon=False)
    feasible = sum(p.feasible(limits) for p in points)
    figure.suptitle(
        f"{_LABELS[result]}: {len(points)} points, {len(failed)} failed, {feasible} feasible "
        f"(TOFL ≤ {limits.tofl_m:g} m, span ≤ {limits.span_m:g} m)",
        fontsize="medium",
    )
    figure.tight_layout()
    path = Path(path)
    figure.savefig(path)
    return path


def _two_variables(ax, figure, names, labels, converged, failed, points, value, result, limits) -> None:
    from matplotlib.tri import Triangulation

    def grid(subset):
        x = np.array([p.inputs[names[0]] for p in subset])
        y = np.array([p.inputs[names[1]] for p in subset])
        return x, y

    def triangulation(subset):
        # Triangulate in coordinates scaled to the design box, so that the inputs' units do not skew it.
        x, y = grid(subset)
        if len(subset) < 3:
            return None
        try:
            scaled = Triangulation((x - x.min()) / np.ptp(x), (y - y.min()) / np.ptp(y))
            return Triangulation(x, y, triangles=scaled.triangles)
        except (ValueError, RuntimeError, ZeroDivisionError, FloatingPointError):
            return None

    with np.errstate(divide="ignore", invalid="ignore"):
        converged_mesh = triangulation(converged)
        all_mesh = triangulation(list(points))
    if converged_mesh is not None:
        filled = ax.tricontourf(converged_mesh, value, levels=12, cmap="viridis")
        figure.colorbar(filled, ax=ax, label=_LABELS[result])
        tofl = np.array([p.values["tofl_m"] for p in converged])
        _limit(ax, converged_mesh, tofl, limits.tofl_m, "tab:red", f"TOFL = {limits.tofl_m:g} m")
    if all_mesh is not None:
        span = np.array([p.values["span_m"] for p in points])
        _limit(ax, all_mesh, span, limits.span_m, "tab:orange", f"span = {limits.span_m:g} m")
    feasible = [p for p in converged if p.feasible(limits)]
    infeasible = [p for p in converged if not p.feasible(limits)]
    if feasible:
        ax.plot(*grid(feasible), "o", color="black", ms=4, label="feasible point")
    if infeasible:
        ax.plot(*grid(infeasible), "o", mfc="white", mec="black", ms=5, label="infeasible point")
    if failed:
        ax.plot(*grid(failed), "x", color="red", ms=9, mew=2, label="failed point")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    # The whole design box with a margin, so that markers on its edges stay whole.
    for values, set_limits in zip(grid(list(points)), (ax.set_xlim, ax.set_ylim), strict=True):
        low, high = float(values.min()), float(values.max())
        pad = 0.05 * (high - low) or 0.05 * abs(high) or 1.0
        set_limits(low - pad, high + pad)


def _limit(ax, mesh, values, limit, color, label) -> None:
    """Draw where ``values`` crosses ``limit`` and hatch the side beyond it."""
    if not np.any(values > limit):
        # Say so: a limit missing from the figure would read as a limit forgotten.
        ax.plot([], [], color=color, lw=2, ls=":", label=f"{label}: not reached (at most {np.nanmax(values):.5g})")
        return
    ceiling = max(float(np.nanmax(values)), limit) * 1.01
    ax.tricontourf(mesh, values, levels=[limit, ceiling], colors="none", hatches=["//"])
    ax.tricontourf(mesh, values, levels=[limit, ceiling], colors=["0.5"], alpha=0.25)
    if np.any(values < limit):
        ax.tricontour(mesh, values, levels=[limit], colors=[color], linewidths=2)
    ax.plot([], [], color=color, lw=2, label=f"{label} (beyond: infeasible, hatched)")
