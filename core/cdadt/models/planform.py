"""The trapezoidal wing a case file declares, and the lifting surface it implies.

A case file states a wing as a designer does (area, aspect ratio, quarter-chord sweep, taper);
a vortex lattice needs section leading edges and chords. :meth:`TrapezoidalPlanform.geometry` is
the single statement of that translation, written against an injected array module so that the
lattice plugins can differentiate it (in forward mode, :mod:`cdadt.models.forward`, or with JAX)
while this module imports numpy only.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy

from cdadt.models.validation import finite_float, positive_float

__all__ = ["Planform", "TrapezoidalPlanform", "WingSection"]


class Planform(abc.ABC):
    """The wing shape a loads model is evaluated on."""

    @property
    @abc.abstractmethod
    def area(self) -> float:
        """Reference wing area, square metres."""

    @property
    @abc.abstractmethod
    def aspect_ratio(self) -> float:
        """Wing aspect ratio."""


@dataclass(frozen=True)
class WingSection:
    """One spanwise station: leading edge (x aft, y starboard, z up; metres) and chord.

    Raises
    ------
    ValueError
        If a coordinate is not finite or the chord is not positive.
    """

    x: float
    y: float
    z: float
    chord: float

    def __post_init__(self) -> None:
        for name in ("x", "y", "z"):
            object.__setattr__(self, name, finite_float(name, getattr(self, name)))
        object.__setattr__(self, "chord", positive_float("chord", self.chord))


class TrapezoidalPlanform(Planform):
    """A straight-tapered wing built from the four numbers a case file declares.

    Parameters
    ----------
    area : float
        Reference area, square metres.
    aspect_ratio : float
        Span squared over area.
    sweep : float, optional
        Quarter-chord sweep, degrees, strictly between -90 and 90. Default 0.
    taper : float, optional
        Tip chord over root chord. Default 1. Above 1 (inverse taper) is allowed: capping it
        would make the class non-differentiable at a bound an optimizer may sit on.

    Raises
    ------
    ValueError
        If area, aspect ratio or taper is not positive, or any value is not finite.

    Examples
    --------
    >>> wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
    >>> round(wing.span, 2)
    34.31
    >>> round(wing.root_chord, 3)
    6.266
    """

    __slots__ = ("_area", "_aspect_ratio", "_geometry", "_sweep", "_taper")

    def __init__(self, area: float, aspect_ratio: float, sweep: float = 0.0, taper: float = 1.0) -> None:
        self._area = positive_float("area", area)
        self._aspect_ratio = positive_float("aspect_ratio", aspect_ratio)
        self._sweep = finite_float("sweep", sweep)
        if not -90.0 < self._sweep < 90.0:
            raise ValueError(f"sweep must be between -90 and 90 degrees, got {self._sweep!r}")
        self._taper = positive_float("taper", taper)
        geometry = self._checked_geometry()
        self._geometry = MappingProxyType(geometry)  # set last: from here on the wing is frozen

    def __setattr__(self, name: str, value: Any) -> None:
        # A model is handed the caller's wing; changing it would change the caller's too.
        if hasattr(self, "_geometry"):
            raise AttributeError(f"TrapezoidalPlanform is immutable: cannot set {name!r}; make a new one")
        object.__setattr__(self, name, value)

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"TrapezoidalPlanform is immutable: cannot delete {name!r}")

    def _checked_geometry(self) -> dict[str, Any]:
        """Return the derived dimensions, refusing a wing whose chords or span overflow or vanish.

        Finite positive inputs can still be extreme enough (a taper of 1e300) that the span or a
        chord is not a finite positive number; say so by name instead of raising OverflowError.
        """
        try:
            with numpy.errstate(over="raise", invalid="raise", divide="raise", under="ignore"):
                geometry = self.geometry(self._area, self._aspect_ratio, self._sweep, self._taper)
            lengths = ("span", "root_chord", "tip_chord", "mean_aerodynamic_chord")
            usable = all(numpy.isfinite(value) for value in geometry.values()) and all(
                geometry[name] > 0.0 for name in lengths
            )
        except ArithmeticError:
            usable = False
        if not usable:
            raise ValueError(
                f"{self!r} has no finite wing geometry: its span and chords overflow or vanish; "
                "area, aspect_ratio and taper must be of ordinary magnitude"
            )
        return geometry

    def __repr__(self) -> str:
        return (
            f"TrapezoidalPlanform(area={self._area!r}, aspect_ratio={self._aspect_ratio!r}, "
            f"sweep={self._sweep!r}, taper={self._taper!r})"
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, TrapezoidalPlanform):
            return NotImplemented
        return self.key == other.key

    def __hash__(self) -> int:
        return hash(self.key)

    @property
    def key(self) -> tuple[float, float, float, float]:
        """The four defining numbers, ``(area, aspect_ratio, sweep, taper)``: a hashable identity."""
        return (self._area, self._aspect_ratio, self._sweep, self._taper)

    @property
    def area(self) -> float:
        """Reference wing area, square metres."""
        return self._area

    @property
    def aspect_ratio(self) -> float:
        """Wing aspect ratio."""
        return self._aspect_ratio

    @property
    def sweep(self) -> float:
        """Quarter-chord sweep, degrees."""
        return self._sweep

    @property
    def taper(self) -> float:
        """Tip chord over root chord."""
        return self._taper

    @property
    def span(self) -> float:
        """Wing span, metres."""
        return float(self._geometry["span"])

    @property
    def root_chord(self) -> float:
        """Centreline chord, metres: from S = b c_root (1 + taper) / 2."""
        return float(self._geometry["root_chord"])

    @property
    def tip_chord(self) -> float:
        """Tip chord, metres."""
        return float(self._geometry["tip_chord"])

    @property
    def mean_aerodynamic_chord(self) -> float:
        """Mean aerodynamic chord, metres: (2/3) c_root (1 + t + t^2) / (1 + t)."""
        return float(self._geometry["mean_aerodynamic_chord"])

    @staticmethod
    def geometry(area: Any, aspect_ratio: Any, sweep: Any, taper: Any, arrays: Any = numpy) -> dict[str, Any]:
        """Return the trapezoid's derived dimensions, evaluated in the array module given.

        Parameters
        ----------
        area, aspect_ratio, sweep, taper : Any
            As the constructor takes them (sweep in degrees): floats under numpy,
            :class:`~cdadt.models.forward.Tangent` numbers under
            :data:`~cdadt.models.forward.FORWARD`, tracers under ``jax.numpy``. Not validated
            here; the constructor validates.
        arrays : module, optional
            Anything providing ``sqrt``, ``tan`` and ``radians``. Default numpy.

        Returns
        -------
        dict
            ``span``, ``semi_span``, ``root_chord``, ``tip_chord``, ``mean_aerodynamic_chord``,
            ``mac_leading_edge``, ``mac_y`` and ``tip_leading_edge``.

        Notes
        -----
        The tip leading edge is placed so that the *quarter chord* carries the sweep, which is
        what ``ac|geom|wing|c4sweep`` means. The mean aerodynamic chord sits at spanwise station
        ``mac_y = (b/6)(1 + 2t)/(1 + t)`` with its leading edge at ``mac_leading_edge``.
        """
        span = arrays.sqrt(area * aspect_ratio)
        semi_span = span / 2.0
        root_chord = 2.0 * area / (span * (1.0 + taper))
        tip_chord = taper * root_chord
        quarter_chord_offset = semi_span * arrays.tan(arrays.radians(sweep))
        tip_leading_edge = 0.25 * root_chord + quarter_chord_offset - 0.25 * tip_chord
        mac = (2.0 / 3.0) * root_chord * (1.0 + taper + taper**2) / (1.0 + taper)
        mac_y = semi_span * (1.0 + 2.0 * taper) / (3.0 * (1.0 + taper))
        return {
            "span": span,
            "semi_span": semi_span,
            "root_chord": root_chord,
            "tip_chord": tip_chord,
            "mean_aerodynamic_chord": mac,
            "mac_y": mac_y,
            "mac_leading_edge": tip_leading_edge * mac_y / semi_span,
            "tip_leading_edge": tip_leading_edge,
        }

    def sections(self) -> tuple[WingSection, ...]:
        """Return the root and tip sections of the starboard semi-span."""
        g = self._geometry
        return (
            WingSection(0.0, 0.0, 0.0, float(g["root_chord"])),
            WingSection(float(g["tip_leading_edge"]), float(g["semi_span"]), 0.0, float(g["tip_chord"])),
        )

    def reference_point(self) -> tuple[float, float, float]:
        """Return the quarter point of the mean aerodynamic chord ``(x, y=0, z=0)``, metres."""
        g = self._geometry
        return (float(g["mac_leading_edge"] + 0.25 * g["mean_aerodynamic_chord"]), 0.0, 0.0)
