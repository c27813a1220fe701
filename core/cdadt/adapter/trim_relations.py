r"""The conceptual-design relations trim and static stability use beside the loads model.

Three textbook relations, each named where it is used, in numpy only:

* the lift-curve slope of a wing or tail by the DATCOM (Helmbold) relation, as given in Raymer,
  *Aircraft Design: A Conceptual Approach*, ch. 12 (subsonic lift-curve slope),

  .. math:: C_{L_\alpha} = \frac{2\pi A\!R}{2 + \sqrt{4 + \dfrac{A\!R^2 \beta^2}{\kappa^2}
     \left(1 + \dfrac{\tan^2\Lambda_{c/2}}{\beta^2}\right)}}, \qquad \beta^2 = 1 - M^2,

  per radian, with the airfoil efficiency :math:`\kappa = 0.95` and the half-chord sweep;
* the downwash gradient at the tail from the wing's lift slope, the elliptic-wing estimate
  :math:`d\varepsilon/d\alpha = 2 C_{L_\alpha,w} / (\pi A\!R_w)` (Nelson, *Flight Stability and
  Automatic Control*, ch. 2), unless a case gives it;
* the neutral point of wing and tail (Nelson, ch. 2; Raymer, ch. 16),

  .. math:: h_n = h_{ac,w} + \eta_h \bar V_h \frac{C_{L_\alpha,h}}{C_{L_\alpha,w}}
     \left(1 - \frac{d\varepsilon}{d\alpha}\right), \qquad
     \bar V_h = \frac{S_h\, l_h}{S\, \bar c},

  with the wing's aerodynamic centre :math:`h_{ac,w}` from the loads model (``0.25 - dCm/dCL``)
  and :math:`l_h` the distance between the wing's and the tail's quarter chords. Fuselage and
  nacelle contributions and the thrust line are neglected.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "AIRFOIL_EFFICIENCY",
    "downwash_gradient",
    "half_chord_sweep",
    "lift_curve_slope",
    "mean_aerodynamic_chord",
    "neutral_point",
]

AIRFOIL_EFFICIENCY = 0.95
"""The section's lift slope over 2 pi in the DATCOM relation (Raymer's typical value)."""


def half_chord_sweep(sweep_deg: float, aspect_ratio: float, taper: float) -> float:
    """Return the half-chord sweep (radians) of a straight-tapered wing of quarter-chord sweep ``sweep_deg``."""
    tangent = np.tan(np.radians(sweep_deg)) - (1.0 - taper) / (aspect_ratio * (1.0 + taper))
    return float(np.arctan(tangent))


def lift_curve_slope(aspect_ratio: float, half_chord_sweep_rad: float, mach: np.ndarray) -> np.ndarray:
    """Return the lift-curve slope per radian by the DATCOM relation, at each Mach number (below 1)."""
    beta_squared = 1.0 - np.asarray(mach, dtype=float) ** 2
    stretched = (
        aspect_ratio**2
        * beta_squared
        / AIRFOIL_EFFICIENCY**2
        * (1.0 + np.tan(half_chord_sweep_rad) ** 2 / beta_squared)
    )
    return 2.0 * np.pi * aspect_ratio / (2.0 + np.sqrt(4.0 + stretched))


def downwash_gradient(wing_slope: np.ndarray, aspect_ratio: float) -> np.ndarray:
    """Return the elliptic-wing estimate of the downwash gradient at the tail, ``2 CLa_w / (pi AR)``."""
    return 2.0 * np.asarray(wing_slope, dtype=float) / (np.pi * aspect_ratio)


def mean_aerodynamic_chord(area: float, aspect_ratio: float, taper: float) -> tuple[float, np.ndarray]:
    """Return the trapezoid's mean aerodynamic chord and its derivatives in (area, AR, taper).

    ``(4/3) sqrt(S/AR) (1 + t + t^2) / (1 + t)^2``, the same number as
    :attr:`cdadt.models.TrapezoidalPlanform.mean_aerodynamic_chord`.
    """
    shape = (1.0 + taper + taper**2) / (1.0 + taper) ** 2
    chord = 4.0 / 3.0 * np.sqrt(area / aspect_ratio) * shape
    per_taper = chord * ((1.0 + 2.0 * taper) / (1.0 + taper + taper**2) - 2.0 / (1.0 + taper))
    return float(chord), np.array([chord / (2.0 * area), -chord / (2.0 * aspect_ratio), per_taper])


def neutral_point(
    wing_centre: np.ndarray,
    tail_volume: float,
    tail_efficiency: float,
    wing_slope: np.ndarray,
    tail_slope: np.ndarray,
    downwash: np.ndarray,
) -> np.ndarray:
    """Return the neutral point of wing and tail, in mean aerodynamic chords aft of the chord's leading edge."""
    return wing_centre + tail_efficiency * tail_volume * tail_slope / wing_slope * (1.0 - downwash)
