r"""Lift-dependent profile (viscous) drag: the part of the drag polar an inviscid lattice misses.

The profile drag of a wing grows with lift as the boundary layer thickens on the suction side.
Kroo's drag buildup (*Aircraft Design: Synthesis and Analysis*, Stanford, 2001, "lift-dependent
viscous drag") models it as a fraction of the zero-lift profile drag growing with CL²:

.. math:: \Delta C_D = K\, C_{D_0}\, C_L^2, \qquad K \approx 0.38.

It depends on CL and CD0 only, so it carries no planform derivative of its own; added to a
vortex lattice's inviscid induced drag, it plays the role that a span efficiency below the
lattice's plays in a parabolic polar.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.validation import finite_vector, per_point

__all__ = ["ViscousLiftLoads"]


class ViscousLiftLoads(AerodynamicLoads):
    """CD0 (1 + K CL²): zero-lift drag plus its lift-dependent growth, an increment for a buildup.

    Parameters
    ----------
    zero_lift_drag : array_like
        CD0, one value or one per flight point.

    Examples
    --------
    >>> from cdadt.models import TrapezoidalPlanform
    >>> wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45)
    >>> viscous = ViscousLiftLoads(zero_lift_drag=0.02)
    >>> round(float(viscous.coefficients(FlightCondition(CL=0.5, mach=0.78), wing).CD[0]), 5)
    0.0219

    .. rubric:: Options

    factor : float
        K, not negative; default 0.38 (Kroo).
    """

    model_name: ClassVar[str] = "viscous_lift"
    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 1)
    ROLE: ClassVar[str] = "increment"
    """CD0 plus one contribution: added to a complete model's drag, never flown alone."""
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0")
    OPTIONS: ClassVar[Mapping[str, Any]] = {"factor": 0.38}
    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = ({"factor": 0.25},)
    ENVELOPE: ClassVar[Mapping[str, tuple[float, float]]] = {"CL": (0.0, 1.2)}
    """The clean wing's attached-flow range the correlation describes, to about its clean maximum
    lift. A flapped takeoff (rotation at CL ~2.5 in OpenConcept's mission) lies beyond: there the
    term is an extrapolation, and a mission says so."""

    def __init__(self, zero_lift_drag: ArrayLike) -> None:
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Refuse a negative or non-finite K (drag that falls with lift is not profile drag)."""
        factor = options["factor"]
        if not (np.isfinite(factor) and factor >= 0.0):
            raise LoadsError(f"{cls.model_name}: factor must be a finite number not below 0, got {factor!r}")

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> ViscousLiftLoads:
        """Build from CD0; the wing, the span efficiency and the workspace are not used."""
        return cls(zero_lift_drag)  # type: ignore[arg-type]

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL and CD = CD0 (1 + K CL²)."""
        cd0 = self._cd0(condition)
        return AeroCoefficients(CL=condition.CL, CD=cd0 * (1.0 + self.options["factor"] * condition.CL**2))

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives: 2 K CD0 CL and 1 + K CL²; the rest are zero."""
        cd0, cl, factor = self._cd0(condition), condition.CL, self.options["factor"]
        zeros = np.zeros_like(cl)
        return {
            "CL": 2.0 * factor * cd0 * cl,
            "CD0": 1.0 + factor * cl**2,
            "e": zeros,
            "area": zeros.copy(),
            "AR": zeros.copy(),
            "sweep": zeros.copy(),
            "taper": zeros.copy(),
        }
