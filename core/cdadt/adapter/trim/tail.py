"""The horizontal tail of a trimmed mission: its shape and efficiencies, from a case and its aircraft.

Its area and arm are inputs of :class:`~cdadt.adapter.trim.TrimmedLoadsComp` (the aircraft's
``ac|geom|hstab|S_ref`` and ``c4_to_wing_c4``); :class:`TailSettings` is the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["TailSettings", "tail_settings"]


@dataclass(frozen=True)
class TailSettings:
    r"""The horizontal tail's shape and efficiencies (its area and arm are inputs of the component).

    Defaults are the B738 case's tail (``ac|geom|hstab|AR``, ``c4sweep``, ``taper``).

    Attributes
    ----------
    aspect_ratio : float
        Tail aspect ratio. Default 6.16.
    sweep_deg : float
        Tail quarter-chord sweep, degrees. Default 30.
    taper : float
        Tail taper ratio, for its half-chord sweep. Default 0.203.
    span_efficiency : float
        Oswald efficiency of the tail's induced drag. Default 0.8.
    efficiency : float
        Dynamic pressure at the tail over the freestream's, :math:`\eta_h`. Default 0.9
        (Raymer's typical value for a tail behind the wing).
    downwash_gradient : float or None
        :math:`d\varepsilon/d\alpha` at the tail; ``None`` (default) computes it from the wing
        (:func:`~cdadt.adapter.trim.relations.downwash_gradient`).
    """

    aspect_ratio: float = 6.16
    sweep_deg: float = 30.0
    taper: float = 0.203
    span_efficiency: float = 0.8
    efficiency: float = 0.9
    downwash_gradient: float | None = None


def tail_settings(trim: Any, aircraft: Any) -> TailSettings:
    """Return the tail of a case's ``[trim]`` section (``TrimSettings``) on its aircraft data.

    The shape is the aircraft's (``ac|geom|hstab|AR``, ``c4sweep`` in degrees, ``taper``), the
    efficiencies and the downwash gradient the section's.
    """
    sweep = aircraft["ac|geom|hstab|c4sweep"]
    if sweep.units not in (None, "deg"):
        raise ValueError(f"ac|geom|hstab|c4sweep must be given in degrees for trim, got units {sweep.units!r}")
    return TailSettings(
        aspect_ratio=float(aircraft["ac|geom|hstab|AR"].value),
        sweep_deg=float(sweep.value),
        taper=float(aircraft["ac|geom|hstab|taper"].value),
        span_efficiency=trim.tail_span_efficiency,
        efficiency=trim.tail_efficiency,
        downwash_gradient=trim.downwash_gradient,
    )
