r"""Compressibility drag from the Korn equation with Lock's fourth-power drag rise.

The drag-divergence Mach number of a swept wing from the Korn equation, extended to sweep by
simple sweep theory (Mason 1990; Malone and Mason 1995):

.. math:: M_{dd} = \frac{\kappa_A}{\cos\Lambda} - \frac{t/c}{\cos^2\Lambda} - \frac{C_L}{10\cos^3\Lambda}

and the drag rise above the critical Mach number from Lock's fourth-power law, with the
critical Mach number placed so that :math:`dC_D/dM = 0.1` at :math:`M_{dd}` (Gur, Mason and
Schetz 2010):

.. math:: M_{crit} = M_{dd} - \left(\frac{0.1}{80}\right)^{1/3}, \qquad
   \Delta C_D = 20\,(M - M_{crit})^4 \ \text{for}\ M > M_{crit},\ 0\ \text{below}.

:math:`\Lambda` is the **quarter-chord** sweep, the case file's ``ac|geom|wing|c4sweep`` (the
sweep OpenAeroStruct's ``WaveDrag`` averages over its panels, which for a straight-tapered wing
is that same angle), so the drag depends on CL, sweep and Mach and not on the aspect ratio or
taper. :math:`t/c` is one streamwise thickness ratio for the wing and :math:`C_L` the wing's.
The rise is C3 at :math:`M_{crit}` (its fourth derivative jumps), smooth enough for a Newton
solver and an optimizer.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.validation import finite_vector, per_point

__all__ = ["CRITICAL_MACH_OFFSET", "KornWaveLoads"]

CRITICAL_MACH_OFFSET = (0.1 / 80.0) ** (1.0 / 3.0)
"""M_dd - M_crit: where 20 (M - M_crit)^4 has the slope 0.1 that defines drag divergence."""

_RISE = 20.0
_PER_DEGREE = np.pi / 180.0


class KornWaveLoads(AerodynamicLoads):
    r"""CD0 plus the wave drag of the Korn equation: an increment for a drag buildup.

    Parameters
    ----------
    zero_lift_drag : array_like
        CD0, one value or one per flight point.

    Raises
    ------
    LoadsError
        From :meth:`coefficients` and :meth:`drag_gradients` at Mach 1 or above, where the
        equation (a transonic drag rise) says nothing.

    Examples
    --------
    >>> from cdadt.models import TrapezoidalPlanform
    >>> wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
    >>> korn = KornWaveLoads(zero_lift_drag=0.0)
    >>> condition = FlightCondition(CL=0.5, mach=[0.70, 0.78, 0.82])
    >>> korn.drag_divergence_mach(condition, wing).round(4)
    array([0.835, 0.835, 0.835])
    >>> (korn.coefficients(condition, wing).CD * 1e4).round(2)  # drag counts
    array([ 0.  ,  1.55, 14.81])

    .. rubric:: Options

    technology_factor : float
        Korn's airfoil technology factor :math:`\kappa_A`: 0.95 for a supercritical section
        (default), 0.87 for a NACA 6-series one.
    thickness_to_chord : float
        Streamwise thickness ratio of the wing; default 0.12, the B738 case's
        ``ac|geom|wing|toverc``.
    """

    model_name: ClassVar[str] = "korn_wave"
    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 1)
    ROLE: ClassVar[str] = "increment"
    """CD0 plus one contribution: added to a complete model's drag, never flown alone."""
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "sweep", "mach")
    """Quarter-chord sweep enters through cos(sweep) alone: no aspect ratio, taper or area."""
    OPTIONS: ClassVar[Mapping[str, Any]] = {"technology_factor": 0.95, "thickness_to_chord": 0.12}
    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = (
        # A NACA 6-series section, thicker: the drag rise starts lower, over more of the panel.
        {"technology_factor": 0.87, "thickness_to_chord": 0.15},
    )

    def __init__(self, zero_lift_drag: ArrayLike) -> None:
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Refuse a non-positive technology factor and a thickness ratio outside (0, 1)."""
        kappa, thickness = options["technology_factor"], options["thickness_to_chord"]
        if not (np.isfinite(kappa) and kappa > 0.0):
            raise LoadsError(f"{cls.model_name}: technology_factor must be positive, got {kappa!r}")
        if not (np.isfinite(thickness) and 0.0 < thickness < 1.0):
            raise LoadsError(f"{cls.model_name}: thickness_to_chord must lie in (0, 1), got {thickness!r}")

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> KornWaveLoads:
        """Build from CD0; the span efficiency and the workspace are not used (an equation)."""
        return cls(zero_lift_drag)  # type: ignore[arg-type]

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    def _mach(self, condition: FlightCondition) -> np.ndarray:
        mach = condition.mach
        if (mach >= 1.0).any():
            raise LoadsError(
                f"{self.model_name}: Mach {mach[mach >= 1.0][0]!r} is not subsonic; the Korn equation "
                "estimates a transonic drag rise and holds only below Mach 1"
            )
        return mach

    def drag_divergence_mach(self, condition: FlightCondition, planform: Planform) -> np.ndarray:
        """Return the Korn equation's M_dd at every point (it depends on CL and the sweep)."""
        cos = np.cos(np.radians(_sweep(planform)))
        kappa, thickness = self.options["technology_factor"], self.options["thickness_to_chord"]
        return kappa / cos - thickness / cos**2 - condition.CL / (10.0 * cos**3)

    def wave_drag(self, condition: FlightCondition, planform: Planform) -> np.ndarray:
        """Return the increment alone: 20 (M - M_crit)^4 above M_crit, zero below."""
        excess = self._mach(condition) - (self.drag_divergence_mach(condition, planform) - CRITICAL_MACH_OFFSET)
        return _RISE * np.where(excess > 0.0, excess, 0.0) ** 4

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL and CD = CD0 + wave drag; no moments (an increment's lift is the base's)."""
        return AeroCoefficients(CL=condition.CL, CD=self._cd0(condition) + self.wave_drag(condition, planform))

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives; all but CD0 vanish below M_crit."""
        cd0 = self._cd0(condition)
        mach, cl = self._mach(condition), condition.CL
        sweep = np.radians(_sweep(planform))
        cos, sin = np.cos(sweep), np.sin(sweep)
        kappa, thickness = self.options["technology_factor"], self.options["thickness_to_chord"]
        excess = mach - (self.drag_divergence_mach(condition, planform) - CRITICAL_MACH_OFFSET)
        # d wave / d excess: zero below M_crit, and so continuous (with two more derivatives).
        slope = 4.0 * _RISE * np.where(excess > 0.0, excess, 0.0) ** 3
        d_mdd_d_sweep = kappa * sin / cos**2 - 2.0 * thickness * sin / cos**3 - 0.3 * cl * sin / cos**4
        zeros = np.zeros_like(cl)
        return {
            "CL": slope / (10.0 * cos**3),
            "CD0": np.ones_like(cd0),
            "e": zeros,
            "area": zeros.copy(),
            "AR": zeros.copy(),
            "sweep": -slope * d_mdd_d_sweep * _PER_DEGREE,
            "taper": zeros.copy(),
            "mach": slope,
        }


def _sweep(planform: Planform) -> float:
    """Return the quarter-chord sweep in degrees, which only a trapezoidal planform states."""
    sweep = getattr(planform, "sweep", None)
    if sweep is None:
        raise LoadsError(f"korn_wave needs the wing's quarter-chord sweep, which {planform!r} does not state")
    return float(sweep)
