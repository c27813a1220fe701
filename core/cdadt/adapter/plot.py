"""The mission-profile figure of a study: altitude, Mach number, CL and drag against range."""

from __future__ import annotations

from pathlib import Path

from cdadt.adapter.study import StudyResult

__all__ = ["plot_profile"]

_PANELS = (
    ("altitude_ft", "Altitude (ft)", 1.0),
    ("mach", "Mach number", 1.0),
    ("CL", "Lift coefficient", 1.0),
    ("drag_N", "Drag (kN)", 1e-3),
)


def plot_profile(result: StudyResult, path: str | Path, title: str | None = None) -> Path:
    """Write the profile of every flight phase of ``result`` to ``path`` and return the path.

    The format follows the file suffix (png, pdf, svg, ...). Drawn with matplotlib's Agg
    backend, so no display is needed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(10, 6.5))
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, 2, sharex=True).ravel()
    for (key, label, scale), ax in zip(_PANELS, axes, strict=True):
        for phase, values in result.profile.items():
            reserve = phase.startswith("reserve") or phase == "loiter"
            ax.plot(values["range_nmi"], values[key] * scale, color="tab:orange" if reserve else "tab:blue")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("Range (nmi)")
    status = "" if result.converged else " (NOT CONVERGED)"
    figure.suptitle(f"{title or 'Sizing mission'}: {result.model}{status}  (blue: mission, orange: reserve)")
    figure.tight_layout()
    path = Path(path)
    figure.savefig(path)
    return path
