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

:func:`tail_contribution` is the neutral point's tail term with its analytic derivatives, which
a static-margin constraint's gradient is made of beside the model's moment slope.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "AIRFOIL_EFFICIENCY",
    "downwash_gradient",
    "half_chord_sweep",
    "lift_curve_slope",
    "lift_curve_slope_gradients",
    "mean_aerodynamic_chord",
    "neutral_point",
    "tail_contribution",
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


def lift_curve_slope_gradients(
    aspect_ratio: float, sweep_deg: float, taper: float, mach: np.ndarray
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    r"""Return :func:`lift_curve_slope` of a straight-tapered surface and its derivatives.

    Keyed ``AR``, ``sweep`` (per degree of quarter-chord sweep), ``taper`` and ``mach``, through
    the half-chord sweep's tangent :math:`T = \tan\Lambda_{c/4} - (1 - t)/(A\!R (1 + t))`, with which
    the relation's radicand is :math:`4 + A\!R^2 (\beta^2 + T^2)/\kappa^2`.
    """
    mach = np.asarray(mach, dtype=float)
    quarter = np.tan(np.radians(sweep_deg))
    tangent = quarter - (1.0 - taper) / (aspect_ratio * (1.0 + taper))
    beta_squared = 1.0 - mach**2
    kappa_squared = AIRFOIL_EFFICIENCY**2
    root = np.sqrt(4.0 + aspect_ratio**2 * (beta_squared + tangent**2) / kappa_squared)
    denominator = 2.0 + root
    slope = 2.0 * np.pi * aspect_ratio / denominator
    per_radicand = -slope / denominator / (2.0 * root)
    per_tangent = per_radicand * 2.0 * aspect_ratio**2 * tangent / kappa_squared
    tangent_per = {
        "AR": (1.0 - taper) / (aspect_ratio**2 * (1.0 + taper)),
        "sweep": (1.0 + quarter**2) * np.pi / 180.0,
        "taper": 2.0 / (aspect_ratio * (1.0 + taper) ** 2),
    }
    gradients = {
        "AR": slope / aspect_ratio
        + per_radicand * 2.0 * aspect_ratio * (beta_squared + tangent**2) / kappa_squared
        + per_tangent * tangent_per["AR"],
        "sweep": per_tangent * tangent_per["sweep"],
        "taper": per_tangent * tangent_per["taper"],
        "mach": per_radicand * aspect_ratio**2 * (-2.0 * mach) / kappa_squared,
    }
    return slope, gradients


def tail_contribution(
    wing: tuple[float, float, float, float],
    tail: tuple[float, float, float],
    tail_area: float,
    tail_arm: float,
    tail_efficiency: float,
    downwash: float | None,
    mach: np.ndarray,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return the tail's term of :func:`neutral_point` and its derivatives.

    ``wing`` is (area, AR, quarter-chord sweep in degrees, taper), ``tail`` (AR, sweep, taper);
    ``tail_arm`` is :math:`l_h` in metres; ``downwash`` ``None`` computes it from the wing
    (:func:`downwash_gradient`). Keys: ``area``, ``AR``, ``sweep``, ``taper``, ``tail_area``,
    ``tail_arm`` and ``mach`` (the Mach number the slopes are evaluated at).
    """
    area, aspect_ratio, sweep_deg, taper = wing
    chord, chord_gradient = mean_aerodynamic_chord(area, aspect_ratio, taper)
    per_chord = dict(zip(("area", "AR", "taper"), chord_gradient / chord, strict=True))
    volume = tail_area * tail_arm / (area * chord)
    wing_slope, wing_per = lift_curve_slope_gradients(aspect_ratio, sweep_deg, taper, mach)
    tail_slope, tail_per = lift_curve_slope_gradients(*tail, mach)
    if downwash is None:
        # ratio = a_t (1/a_w - 2/(pi AR)): the elliptic-wing downwash
        ratio = tail_slope * (1.0 / wing_slope - 2.0 / (np.pi * aspect_ratio))
        per_wing_slope = -tail_slope / wing_slope**2
        per_aspect_ratio = tail_slope * 2.0 / (np.pi * aspect_ratio**2)
        per_tail_slope = 1.0 / wing_slope - 2.0 / (np.pi * aspect_ratio)
    else:
        ratio = tail_slope / wing_slope * (1.0 - downwash)
        per_wing_slope = -ratio / wing_slope
        per_aspect_ratio = 0.0
        per_tail_slope = (1.0 - downwash) / wing_slope
    term = tail_efficiency * volume * ratio
    relative_volume = {
        "area": -1.0 / area - per_chord["area"],
        "AR": -per_chord["AR"],
        "sweep": 0.0,
        "taper": -per_chord["taper"],
        "tail_area": 1.0 / tail_area,
        "tail_arm": 1.0 / tail_arm,
    }
    ratio_per = {name: per_wing_slope * wing_per[name] for name in ("AR", "sweep", "taper")}
    ratio_per["AR"] = ratio_per["AR"] + per_aspect_ratio
    ratio_per["mach"] = per_wing_slope * wing_per["mach"] + per_tail_slope * tail_per["mach"]
    gradients = {name: term * relative for name, relative in relative_volume.items()}
    for name, value in ratio_per.items():
        gradients[name] = gradients.get(name, 0.0) + tail_efficiency * volume * value
    return term, gradients
