r"""The parabolic drag polar, the same equation OpenConcept's ``PolarDrag`` evaluates, and a linear moment polar.

.. math:: C_D = C_{D_0} + \frac{C_L^2}{\pi e A\!R}, \qquad
   C_m = C_{m_0} + \left(\tfrac{1}{4} - x_{ac}\right) C_L

Reproducing the reference exactly is what proves the machinery around a model faithful before
new physics rides on it. The moment, about the quarter chord of the mean aerodynamic chord, is
that of a wing whose aerodynamic centre lies ``x_ac`` mean aerodynamic chords aft of the chord's
leading edge and whose moment there is ``cm0``; by default the centre is at the quarter chord
and the moment zero, so Cm is zero as it always was.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.validation import finite_float, finite_vector, per_point, positive_float

__all__ = ["PolarLoads"]


class PolarLoads(AerodynamicLoads):
    """Drag from a parabolic polar, given a zero-lift drag coefficient and a span efficiency.

    Parameters
    ----------
    span_efficiency : float
        Oswald span efficiency ``e``, positive.
    zero_lift_drag : array_like, optional
        CD0: one value or one per flight point. Default 0 (induced drag only).

    Raises
    ------
    LoadsError
        If the span efficiency is not positive, or a value is not finite.

    .. rubric:: Options

    cm0 : float
        Pitching moment about the aerodynamic centre, positive nose-up. Default 0.
    x_ac : float
        Aerodynamic centre, in mean aerodynamic chords aft of the chord's leading edge. Default
        0.25, the quarter chord (thin-airfoil theory's), where ``Cm`` does not change with lift.

    Examples
    --------
    >>> from cdadt.models.planform import TrapezoidalPlanform
    >>> loads = PolarLoads(span_efficiency=0.82, zero_lift_drag=0.02)
    >>> wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45)
    >>> condition = FlightCondition(CL=0.5, mach=0.78)
    >>> round(float(loads.coefficients(condition, wing).CD[0]), 6)
    0.030269
    """

    model_name: ClassVar[str] = "parabolic_polar"
    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 1)
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "e", "AR")
    """Sweep, taper and area are not in the equation, so no partials are declared for them."""
    MOMENT_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL",)
    """The moment polar is a line in CL (its slope is zero with the default ``x_ac``)."""
    OPTIONS: ClassVar[Mapping[str, Any]] = {"cm0": 0.0, "x_ac": 0.25}
    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = (
        # A cambered wing whose aerodynamic centre lies aft of the quarter chord: a moment that
        # moves with lift, which the defaults' zero moment cannot show.
        {"cm0": -0.05, "x_ac": 0.32},
    )

    def __init__(self, span_efficiency: float, zero_lift_drag: ArrayLike = 0.0) -> None:
        self._span_efficiency = positive_float("span_efficiency", span_efficiency, LoadsError)
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # A variant names this class's options: a subclass that replaces them states its own.
        if "OPTIONS" in cls.__dict__ and "CHECK_OPTIONS" not in cls.__dict__:
            cls.CHECK_OPTIONS = ()

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Refuse a moment polar that is not finite."""
        for name in ("cm0", "x_ac"):
            if name in options:  # a subclass may replace OPTIONS: its moment is then the default's
                finite_float(f"{cls.model_name}: option {name}", options[name], LoadsError)

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> PolarLoads:
        """Build from ``e`` and CD0; the wing reaches this model only through its aspect ratio.

        ``planform`` and ``workspace`` are accepted and not used: an equation has nothing
        expensive to keep.
        """
        return cls(span_efficiency, zero_lift_drag)  # type: ignore[arg-type]

    @property
    def span_efficiency(self) -> float:
        """Oswald span efficiency."""
        return self._span_efficiency

    @property
    def zero_lift_drag(self) -> np.ndarray:
        """Zero-lift drag coefficient, as given."""
        return self._zero_lift_drag

    def induced_drag_factor(self, planform: Planform) -> float:
        """Return K in CD = CD0 + K CL^2, which is 1 / (pi e AR)."""
        return 1.0 / (np.pi * self._span_efficiency * planform.aspect_ratio)

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    def moment_slope(self) -> float:
        """Return dCm/dCL, which is ``0.25 - x_ac``: the arm from the aerodynamic centre to the quarter chord."""
        return 0.25 - self.options.get("x_ac", 0.25)

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL, CD and Cm at every point; the polar carries no sideforce or lateral moments."""
        cd = self._cd0(condition) + self.induced_drag_factor(planform) * condition.CL**2
        cm = self.options.get("cm0", 0.0) + self.moment_slope() * condition.CL
        return AeroCoefficients(CL=condition.CL, CD=cd, Cm=cm)

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return dCm/dCL, the line's slope, at every point."""
        self._cd0(condition)  # the same length check as coefficients()
        return {"CL": np.full_like(condition.CL, self.moment_slope())}

    def moment_slope_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the derivatives of dCm/dCL: zero, the line's slope is an option."""
        self._cd0(condition)  # the same length check as coefficients()
        return {"CL": np.zeros_like(condition.CL)}

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the analytic derivatives of CD; area, sweep and taper are explicitly zero."""
        self._cd0(condition)  # the same length check as coefficients()
        cl = condition.CL
        induced = self.induced_drag_factor(planform) * cl**2
        zeros = np.zeros_like(cl)
        return {
            "CL": 2.0 * self.induced_drag_factor(planform) * cl,
            "CD0": np.ones_like(cl),
            "e": -induced / self._span_efficiency,
            "area": zeros,
            "AR": -induced / planform.aspect_ratio,
            "sweep": zeros.copy(),
            "taper": zeros.copy(),
        }
