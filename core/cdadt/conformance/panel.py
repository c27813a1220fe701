"""The wings and flight points every check evaluates a model on, and the scale of each input.

Two parts. The fixed wings (:func:`panel_wings`) are chosen corners: the shipped B738 wing, a
rectangular one (taper exactly 1), inverse taper, high and low aspect ratio. The seeded random
wings (:func:`random_wings`) fill the envelope between them, in area, aspect ratio, sweep,
taper and Mach, so that a derivative wrong only in some region is still met; the derivative
and physics checks use both (:func:`envelope_wings`). A model's
:attr:`~cdadt.models.AerodynamicLoads.ENVELOPE` is respected: wings and points outside it are
left out, and the random wings are drawn inside it.

Kept small on purpose: a vortex-lattice model pays a solve per new geometry, and the gradient
study perturbs each wing number several times.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cdadt.conformance.outcomes import CheckSkipped
from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform
from cdadt.models.envelope import envelope_problem, inside_envelope
from cdadt.schema import PLANFORM_FIELDS, planform_numbers

__all__ = [
    "CD_FLOOR",
    "CHECKED_NAMES",
    "LOWER_BOUNDS",
    "NAME_SCALES",
    "PANEL_RANGES",
    "PANEL_SEED",
    "PANEL_SPAN_EFFICIENCY",
    "PANEL_ZERO_LIFT_DRAG",
    "RANDOM_WINGS",
    "PanelWing",
    "envelope_wings",
    "panel_condition",
    "panel_wings",
    "random_wings",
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
    ("B738", 124.6, 9.45, 25.0, 0.159),  # the shipped case's wing (core/cdadt/cases/b738.toml)
    ("rectangular", 16.0, 8.0, 0.0, 1.0),
    ("tapered", 30.0, 8.0, 0.0, 0.45),
    ("inverse_taper", 20.0, 6.0, 5.0, 1.4),
    ("high_AR", 60.0, 18.0, 2.0, 0.4),
    ("low_AR", 50.0, 3.0, 35.0, 0.25),
)

PANEL_SEED = 20261215
"""The seed of the random wings: the same wings on every run, so a failure can be reproduced."""

RANDOM_WINGS = 4
"""How many random wings the derivative and physics checks add to the fixed ones."""

PANEL_RANGES: Mapping[str, tuple[float, float]] = {
    "area": (5.0, 500.0),
    "AR": (3.0, 20.0),
    "sweep": (-10.0, 40.0),
    "taper": (0.1, 1.5),
    "mach": (0.0, 0.85),
}
"""Where the random wings are drawn: area log-uniform (m²), the others uniform (sweep in degrees).

Intersected with a model's ENVELOPE where it states one.
"""


@dataclass(frozen=True)
class PanelWing:
    """One wing of the panel, its label in messages and the flight points it is evaluated at.

    ``condition`` defaults to :func:`panel_condition`'s four points.
    """

    label: str
    planform: TrapezoidalPlanform
    condition: FlightCondition = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.condition is None:
            object.__setattr__(self, "condition", panel_condition())


def _envelope(model: type[AerodynamicLoads] | None) -> Mapping[str, Any]:
    if model is None:
        return {}
    envelope = getattr(model, "ENVELOPE", {})
    problem = envelope_problem(envelope)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check envelope)")
    return dict(envelope)


def _inside(wing: PanelWing, envelope: Mapping[str, Any]) -> PanelWing | None:
    """Return ``wing`` with only its points inside ``envelope``; ``None`` if none are."""
    if not envelope:
        return wing
    planform, condition = wing.planform, wing.condition
    numbers = planform_numbers(planform)
    if not inside_envelope(envelope, numbers).all():
        return None
    keep = inside_envelope(envelope, {name: getattr(condition, name) for name in ("CL", "mach", "altitude")})
    if not keep.any():
        return None
    if keep.all():
        return wing
    kept = {name: values[keep] for name, values in condition.as_dict().items()}
    return PanelWing(wing.label, planform, FlightCondition(**kept))


def panel_wings(model: type[AerodynamicLoads] | None = None) -> Iterator[PanelWing]:
    """Yield the fixed wings: B738, rectangular, tapered, inverse taper, high and low aspect ratio.

    With ``model``, only those (and only the points) inside its ENVELOPE.
    """
    envelope = _envelope(model)
    for label, area, aspect_ratio, sweep, taper in _WINGS:
        planform = TrapezoidalPlanform(area=area, aspect_ratio=aspect_ratio, sweep=sweep, taper=taper)
        wing = _inside(PanelWing(label, planform), envelope)
        if wing is not None:
            yield wing


def random_wings(model: type[AerodynamicLoads] | None = None, count: int = RANDOM_WINGS) -> Iterator[PanelWing]:
    """Yield ``count`` seeded random wings, each with four points at random Mach numbers.

    Drawn in :data:`PANEL_RANGES` intersected with the model's ENVELOPE (a range the envelope
    excludes entirely is drawn from the envelope alone). The lift coefficients, altitudes and
    dynamic pressures are the panel's; CL outside the envelope is left out.
    """
    envelope = _envelope(model)
    rng = np.random.default_rng(PANEL_SEED)
    for number in range(count):
        drawn = {}
        for name, (low, high) in PANEL_RANGES.items():
            if name in envelope:
                bound_low, bound_high = (float(v) for v in envelope[name])
                low, high = max(low, bound_low), min(high, bound_high)
                if low > high:  # the envelope lies outside the panel's range: stay in the envelope
                    low, high = bound_low, bound_high
                    low, high = (high if not np.isfinite(low) else low), (low if not np.isfinite(high) else high)
            size = 4 if name == "mach" else None
            if name == "area":
                drawn[name] = np.exp(rng.uniform(np.log(low), np.log(high), size))
            else:
                drawn[name] = rng.uniform(low, high, size)
        # Four significant digits, so that the label states the wing exactly.
        planform = TrapezoidalPlanform(
            **{field: float(f"{drawn[name]:.4g}") for name, field in PLANFORM_FIELDS.items()}  # type: ignore[arg-type]
        )
        condition = FlightCondition(**{**_POINTS, "mach": np.round(np.sort(drawn["mach"]), 4)})
        label = (
            f"random_{number} (S {planform.area:.4g} m^2, AR {planform.aspect_ratio:.4g}, "
            f"sweep {planform.sweep:.4g} deg, taper {planform.taper:.4g})"
        )
        wing = _inside(PanelWing(label, planform, condition), envelope)
        if wing is not None:
            yield wing


def envelope_wings(model: type[AerodynamicLoads] | None = None) -> Iterator[PanelWing]:
    """Yield the fixed wings, then the random ones: what the derivative and physics checks use."""
    yield from panel_wings(model)
    yield from random_wings(model)


def panel_condition() -> FlightCondition:
    """Return the panel's four flight points as one vectorised condition."""
    return FlightCondition(**_POINTS)
