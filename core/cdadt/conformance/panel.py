"""The wings and flight points every check evaluates a model on, and the scale of each input.

Kept small on purpose: a vortex-lattice model pays a solve per new geometry, and the gradient
study perturbs each wing number several times, so five wings and four points is the budget.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform

__all__ = [
    "CD_FLOOR",
    "CHECKED_NAMES",
    "LOWER_BOUNDS",
    "NAME_SCALES",
    "PANEL_SPAN_EFFICIENCY",
    "PANEL_ZERO_LIFT_DRAG",
    "PanelWing",
    "panel_condition",
    "panel_wings",
]

CHECKED_NAMES: tuple[str, ...] = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES
"""Every input a check differentiates: the seven gradient names, then Mach and altitude.

Taken from the base class, not the model, so a model that changed its own GRADIENT_NAMES is
still examined for all of them.
"""

PANEL_SPAN_EFFICIENCY = 0.8
"""The span efficiency every panel model is built with."""

PANEL_ZERO_LIFT_DRAG = 0.02
"""The zero-lift drag every panel model is built with (one value for every point)."""

CD_FLOOR = 1e-4
"""One drag count: the smallest change in CD the checks treat as physically meaningful."""

NAME_SCALES: dict[str, float] = {
    "CL": 0.1,
    "CD0": 0.01,
    "e": 0.1,
    "area": 1.0,
    "AR": 1.0,
    "sweep": 10.0,
    "taper": 0.1,
    "mach": 0.1,
    "altitude": 1000.0,
}
"""The smallest magnitude each input is measured against (units: m^2, degrees, metres).

A step or an error is taken relative to ``max(|x|, scale)``, so an input that sits at zero
(sweep 0, CL 0, Mach 0) still gets a step of a sensible size.
"""

LOWER_BOUNDS: dict[str, float] = {"mach": 0.0, "altitude": 0.0, "e": 0.0, "area": 0.0, "AR": 0.0, "taper": 0.0}
"""Where a central difference may not step below; a one-sided difference is used there instead."""

# One row per point: Mach 0 to 0.8 with CL from zero to high lift, at altitudes and dynamic
# pressures that roughly belong together (q = 0.7 p M^2 in the standard atmosphere).
_POINTS = {
    "CL": (0.6, 0.0, 0.35, 0.8),
    "mach": (0.0, 0.3, 0.6, 0.8),
    "altitude": (0.0, 3000.0, 7000.0, 11000.0),
    "dynamic_pressure": (0.0, 4400.0, 10400.0, 10100.0),
}

# (label, area m^2, aspect ratio, quarter-chord sweep deg, taper)
_WINGS = (
    ("swept", 124.6, 9.45, 25.0, 0.159),
    ("tapered", 30.0, 8.0, 0.0, 0.45),
    ("inverse_taper", 20.0, 6.0, 5.0, 1.4),
    ("high_AR", 60.0, 18.0, 2.0, 0.4),
    ("low_AR", 50.0, 3.0, 35.0, 0.25),
)


@dataclass(frozen=True)
class PanelWing:
    """One wing of the panel and its label in messages."""

    label: str
    planform: TrapezoidalPlanform


def panel_wings() -> Iterator[PanelWing]:
    """Yield the panel's wings: swept, tapered, inverse taper, high and low aspect ratio."""
    for label, area, aspect_ratio, sweep, taper in _WINGS:
        yield PanelWing(label, TrapezoidalPlanform(area=area, aspect_ratio=aspect_ratio, sweep=sweep, taper=taper))


def panel_condition() -> FlightCondition:
    """Return the panel's four flight points as one vectorised condition."""
    return FlightCondition(**_POINTS)
