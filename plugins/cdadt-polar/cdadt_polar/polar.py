r"""The parabolic drag polar, the same equation OpenConcept's ``PolarDrag`` evaluates.

.. math:: C_D = C_{D_0} + \frac{C_L^2}{\pi e A\!R}

Reproducing the reference exactly is what proves the machinery around a model faithful before
new physics rides on it.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.validation import finite_vector, per_point, positive_float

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

    def __init__(self, span_efficiency: float, zero_lift_drag: ArrayLike = 0.0) -> None:
        self._span_efficiency = positive_float("span_efficiency", span_efficiency, LoadsError)
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)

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

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL and CD at every point; the polar carries no sideforce or moment."""
        cd = self._cd0(condition) + self.induced_drag_factor(planform) * condition.CL**2
        return AeroCoefficients(CL=condition.CL, CD=cd)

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
