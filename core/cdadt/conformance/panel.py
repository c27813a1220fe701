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
from types import MappingProxyType
from typing import Any

import numpy as np

from cdadt.conformance.outcomes import CheckSkipped
from cdadt.models import AerodynamicLoads, CompositeLoads, FlightCondition, TrapezoidalPlanform
from cdadt.models.envelope import envelope_problem, inside_envelope

__all__ = [
    "CD_FLOOR",
    "CHECKED_NAMES",
    "LOWER_BOUNDS",
    "NAME_SCALES",
    "PANEL_ATTRIBUTE",
    "PANEL_ENVELOPE",
    "PANEL_RANGES",
    "PANEL_SEED",
    "PANEL_SPAN_EFFICIENCY",
    "PANEL_ZERO_LIFT_DRAG",
    "RANDOM_WINGS",
    "PanelWing",
    "checked_envelope",
    "dynamic_pressure",
    "envelope_wings",
    "evaluable_envelope",
    "own_panel",
    "panel_condition",
    "panel_wings",
    "random_wings",
    "standard_pressure",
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

# One row per point: the envelope a sizing mission flies. The ground roll and rotation near the
# takeoff CLmax (CL 1.9 to 2.2: OpenConcept's B738 rotates at 0.83 CLmax_TO with CLmax_TO 2.27),
# the second segment, a push-over at negative lift, climb, cruise and a high, fast cruise to
# Mach 0.9 and 13 km; dynamic pressures q = 0.7 p M^2 in the standard atmosphere (dynamic_pressure()).
_POINTS = {
    "CL": (2.2, 1.9, 1.5, -0.3, 0.0, 0.6, 0.8, 0.45),
    "mach": (0.0, 0.2, 0.25, 0.45, 0.3, 0.6, 0.8, 0.9),
    "altitude": (0.0, 0.0, 500.0, 2000.0, 3000.0, 7000.0, 11000.0, 13000.0),
    "dynamic_pressure": (0.0, 2840.0, 4180.0, 11270.0, 4420.0, 10350.0, 10140.0, 9360.0),
}


def standard_pressure(altitude: np.ndarray) -> np.ndarray:
    """Return the static pressure of the standard atmosphere, Pa, at ``altitude`` (m, up to 20 km)."""
    h = np.asarray(altitude, dtype=float)
    troposphere = 101325.0 * np.clip(1.0 - 2.25577e-5 * h, 0.0, None) ** 5.25588
    return np.where(h <= 11000.0, troposphere, 22632.06 * np.exp(-(h - 11000.0) / 6341.62))


def dynamic_pressure(mach: np.ndarray, altitude: np.ndarray) -> np.ndarray:
    """Return q = 0.7 p M^2 (gamma / 2 p M^2) in the standard atmosphere, rounded to 10 Pa."""
    return np.round(0.7 * standard_pressure(altitude) * np.asarray(mach, dtype=float) ** 2, -1)


PANEL_ENVELOPE: Mapping[str, tuple[float, float]] = MappingProxyType(
    {name: (min(_POINTS[name]), max(_POINTS[name])) for name in ("CL", "mach", "altitude")}
)
"""The flight envelope the panel's points span: CL -0.3 to 2.2, Mach 0 to 0.9, altitude 0 to 13 km."""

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
    "mach": (0.0, 0.9),
}
"""Where the random wings are drawn: area log-uniform (m²), the others uniform (sweep in degrees).

Intersected with a model's ENVELOPE where it states one.
"""


@dataclass(frozen=True)
class PanelWing:
    """One wing of the panel, its label in messages, the flight points and the build arguments.

    ``condition`` defaults to :func:`panel_condition`'s points; ``span_efficiency`` and
    ``zero_lift_drag`` (one value, or one per point) to the panel's. A case's flown wing
    (``cdadt check --case``) carries the mission's own.
    """

    label: str
    planform: TrapezoidalPlanform
    condition: FlightCondition = field(default=None)  # type: ignore[assignment]
    span_efficiency: float = PANEL_SPAN_EFFICIENCY
    zero_lift_drag: float | np.ndarray = PANEL_ZERO_LIFT_DRAG

    def __post_init__(self) -> None:
        if self.condition is None:
            object.__setattr__(self, "condition", panel_condition())

    def zero_lift_drag_at(self, keep: np.ndarray | slice) -> float | np.ndarray:
        """Return the zero-lift drag of the points ``keep`` selects (one value stays one value)."""
        if np.ndim(self.zero_lift_drag) == 0:
            return self.zero_lift_drag
        return np.asarray(self.zero_lift_drag, dtype=float)[keep]

    def with_points(self, keep: np.ndarray | slice, label: str | None = None) -> PanelWing:
        """Return this wing at the points ``keep`` selects (a boolean mask, indices or a slice)."""
        kept = {name: np.atleast_1d(values[keep]) for name, values in self.condition.as_dict().items()}
        return PanelWing(
            self.label if label is None else label,
            self.planform,
            FlightCondition(**kept),
            self.span_efficiency,
            self.zero_lift_drag_at(keep),
        )


PANEL_ATTRIBUTE = "_conformance_panel"
"""The class attribute a checked model carries its own panel under (:mod:`cdadt.conformance.subject`).

A tuple of :class:`PanelWing`: a case's flown wings replace the fixed and random wings.
"""


_FIELDS = {"area": "area", "AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}


def checked_envelope(model: type[AerodynamicLoads] | None) -> dict[str, tuple[float, float]]:
    """Return where the checks evaluate ``model``: its ENVELOPE, or for a buildup the union of its parts'.

    A buildup's own ENVELOPE is where every part is valid (what a mission warns about leaving),
    but a mission flies the buildup wherever it goes, so its parts are checked over where any of
    them claims validity: a name is bounded only if every part bounds it, from the lowest of the
    parts' lower bounds to the highest of their upper bounds.
    """
    if model is None:
        return {}
    parts = model.parts() if isinstance(model, type) and issubclass(model, CompositeLoads) else (model,)
    envelopes = []
    for part in parts:
        envelope = getattr(part, "ENVELOPE", {})
        problem = envelope_problem(envelope)
        if problem:
            raise CheckSkipped(f"{problem} (judged by check envelope)")
        envelopes.append({name: (float(low), float(high)) for name, (low, high) in dict(envelope).items()})
    shared = set.intersection(*(set(envelope) for envelope in envelopes)) if envelopes else set()
    return {name: (min(e[name][0] for e in envelopes), max(e[name][1] for e in envelopes)) for name in sorted(shared)}


def evaluable_envelope(model: type[AerodynamicLoads] | None) -> dict[str, tuple[float, float]]:
    """Return where every part of ``model`` may be evaluated: each bound any part sets, the tightest.

    The same as :func:`checked_envelope` for a single model. For a buildup it is the
    intersection where that is the union: a buildup's parts are checked wherever one of them
    claims validity, but a finite difference there must not step where a part refuses (the
    lattice's last Mach sample under a wave-drag part that bounds no Mach).
    """
    if model is None:
        return {}
    if not (isinstance(model, type) and issubclass(model, CompositeLoads)):
        return checked_envelope(model)
    checked_envelope(model)  # a part's malformed envelope: skipped with its reason
    tightest: dict[str, tuple[float, float]] = {}
    for part in model.parts():
        for name, (low, high) in dict(getattr(part, "ENVELOPE", {})).items():
            before = tightest.get(name, (-np.inf, np.inf))
            tightest[name] = (max(before[0], float(low)), min(before[1], float(high)))
    return dict(sorted(tightest.items()))


def _inside(wing: PanelWing, envelope: Mapping[str, Any]) -> PanelWing | None:
    """Return ``wing`` with only its points inside ``envelope``; ``None`` if none are."""
    if not envelope:
        return wing
    planform, condition = wing.planform, wing.condition
    numbers = {"area": planform.area, "AR": planform.aspect_ratio, "sweep": planform.sweep, "taper": planform.taper}
    if not inside_envelope(envelope, numbers).all():
        return None
    keep = inside_envelope(envelope, {name: getattr(condition, name) for name in ("CL", "mach", "altitude")})
    if not keep.any():
        return None
    if keep.all():
        return wing
    return wing.with_points(keep)


def own_panel(model: type[AerodynamicLoads] | None) -> tuple[PanelWing, ...] | None:
    """Return the wings a checked model carries instead of the default panel, or ``None``."""
    wings = getattr(model, PANEL_ATTRIBUTE, None) if model is not None else None
    return tuple(wings) if wings is not None else None


def panel_wings(model: type[AerodynamicLoads] | None = None) -> Iterator[PanelWing]:
    """Yield the fixed wings: B738, rectangular, tapered, inverse taper, high and low aspect ratio.

    With ``model``, only those (and only the points) inside its ENVELOPE. A model checked with
    a panel of its own (a case's flown wings, see :data:`PANEL_ATTRIBUTE`) yields those instead.
    """
    envelope = checked_envelope(model)
    own = own_panel(model)
    if own is not None:
        for wing in own:
            inside = _inside(wing, envelope)
            if inside is not None:
                yield inside
        return
    for label, area, aspect_ratio, sweep, taper in _WINGS:
        planform = TrapezoidalPlanform(area=area, aspect_ratio=aspect_ratio, sweep=sweep, taper=taper)
        wing = _inside(PanelWing(label, planform), envelope)
        if wing is not None:
            yield wing


def random_wings(model: type[AerodynamicLoads] | None = None, count: int = RANDOM_WINGS) -> Iterator[PanelWing]:
    """Yield ``count`` seeded random wings, each at the panel's points with random Mach numbers.

    Drawn in :data:`PANEL_RANGES` intersected with the model's ENVELOPE (a range the envelope
    excludes entirely is drawn from the envelope alone). The lift coefficients and altitudes are
    the panel's, the dynamic pressures those of the random Mach numbers there
    (:func:`dynamic_pressure`); CL outside the envelope is left out.
    """
    envelope = checked_envelope(model)
    if own_panel(model) is not None:
        return  # a panel of its own (a case's flown wings) replaces the random wings too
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
            size = len(_POINTS["mach"]) if name == "mach" else None
            if name == "area":
                drawn[name] = np.exp(rng.uniform(np.log(low), np.log(high), size))
            else:
                drawn[name] = rng.uniform(low, high, size)
        # Four significant digits, so that the label states the wing exactly.
        planform = TrapezoidalPlanform(
            **{field: float(f"{drawn[name]:.4g}") for name, field in _FIELDS.items()}  # type: ignore[arg-type]
        )
        mach = np.round(np.sort(drawn["mach"]), 4)
        q = dynamic_pressure(mach, np.array(_POINTS["altitude"]))
        condition = FlightCondition(**{**_POINTS, "mach": mach, "dynamic_pressure": q})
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
    """Return the panel's flight points (:data:`PANEL_ENVELOPE`'s corners and between) as one condition."""
    return FlightCondition(**_POINTS)
