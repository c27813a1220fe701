"""The mission-profile figure of a study: altitude, Mach number, CL and drag against range.

A trimmed mission adds a panel of the tail's lift coefficient.
"""

from __future__ import annotations

import os
from pathlib import Path

from cdadt.adapter.solve.result import StudyResult

__all__ = ["check_plot_path", "plot_profile"]

_PANELS = (
    ("altitude_ft", "Altitude (ft)", 1.0),
    ("mach", "Mach number", 1.0),
    ("CL", "Lift coefficient", 1.0),
    ("drag_N", "Drag (kN)", 1e-3),
)
_TAIL_PANEL = ("CL_tail", "Tail lift coefficient", 1.0)


def check_plot_path(path: str | Path) -> Path:
    """Return the file a profile plot will be written to, or raise before any mission is flown.

    A path without a suffix gets ``.png`` (what matplotlib would write, now said). A suffix no
    matplotlib backend writes, a directory that does not exist or cannot be written to, and a
    path that is a directory are refused with :class:`ValueError` naming the path.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = Path(path)
    if path.is_dir() or not path.name:
        raise ValueError(f"--plot {str(path)!r} is a directory; give a file name")
    if not path.suffix:
        path = path.with_name(path.name + ".png")
    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    suffix = path.suffix[1:].lower()
    if suffix not in formats:
        raise ValueError(
            f"--plot {str(path)!r}: unknown figure format {suffix!r}; use one of {', '.join(sorted(formats))}"
        )
    folder = path.parent
    if not folder.is_dir():
        raise ValueError(f"--plot {str(path)!r}: the directory {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ValueError(f"--plot {str(path)!r} cannot be written (permission denied)")
    return path


def plot_profile(result: StudyResult, path: str | Path, title: str | None = None) -> Path:
    """Write the profile of every flight phase of ``result`` to ``path`` and return the file written.

    The format follows the file suffix (png, pdf, svg, ...; none means png, and the returned
    path has it). Drawn with matplotlib's Agg backend, so no display is needed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    path = check_plot_path(path)

    trimmed = any("CL_tail" in values for values in result.profile.values())
    panels = (*_PANELS, _TAIL_PANEL) if trimmed else _PANELS
    rows = (len(panels) + 1) // 2
    figure = Figure(figsize=(10, 3.25 * rows))
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, 2, sharex=True).ravel()
    for ax in axes[len(panels) :]:
        ax.set_visible(False)
    axes = axes[: len(panels)]
    for (key, label, scale), ax in zip(panels, axes, strict=True):
        for phase, values in result.profile.items():
            reserve = phase.startswith("reserve") or phase == "loiter"
            ax.plot(values["range_nmi"], values[key] * scale, color="tab:orange" if reserve else "tab:blue")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    for ax in axes[-2:]:
        ax.set_xlabel("Range (nmi)")
        ax.tick_params(labelbottom=True)  # with an odd number of panels, one of these is not in the bottom row
    status = "" if result.converged else " (NOT CONVERGED)"
    figure.suptitle(f"{title or 'Sizing mission'}: {result.model}{status}  (blue: mission, orange: reserve)")
    figure.tight_layout()
    figure.savefig(path)
    return path
