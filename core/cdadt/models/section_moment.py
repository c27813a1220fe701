r"""The wing's zero-lift pitching moment from its airfoil's, by the DATCOM relation.

A lattice of flat sections carries no camber, so its wing has no moment at zero lift. A
cambered airfoil's section moment about its quarter chord, :math:`C_{m_0,\text{airfoil}}`
(negative, nose-down, for positive camber), is carried to the wing by

.. math:: C_{m_0,\text{wing}} = C_{m_0,\text{airfoil}}\,
   \frac{A\!R \cos^2\Lambda}{A\!R + 2\cos\Lambda},

with :math:`\Lambda` the quarter-chord sweep: USAF DATCOM's relation for an untwisted wing, as
given in Raymer, *Aircraft Design: A Conceptual Approach*, ch. 16 (the wing's pitching moment;
its twist term is absent here because the wings cdadt builds are untwisted). It tends to the
section value for an unswept wing of infinite span and falls with sweep and aspect ratio.
The moment is a constant in lift, so it adds to Cm without moving the aerodynamic centre.
"""

from __future__ import annotations

import math

__all__ = ["wing_zero_lift_moment"]


def wing_zero_lift_moment(section_cm0: float, aspect_ratio: float, sweep_deg: float) -> tuple[float, float, float]:
    """Return the wing's zero-lift Cm and its derivatives per unit aspect ratio and per degree of sweep.

    Parameters
    ----------
    section_cm0 : float
        The airfoil's zero-lift moment about its quarter chord, positive nose-up.
    aspect_ratio : float
        Wing aspect ratio, positive.
    sweep_deg : float
        Quarter-chord sweep, degrees.

    Returns
    -------
    tuple of float
        ``(Cm0_wing, dCm0/dAR, dCm0/dsweep)``, the last per degree.

    Examples
    --------
    >>> from cdadt.models.section_moment import wing_zero_lift_moment
    >>> value, per_ar, per_degree = wing_zero_lift_moment(-0.05, 9.45, 25.0)
    >>> round(value, 6), round(per_ar, 8), round(per_degree, 8)
    (-0.03446, -0.00058688, 0.00051577)
    """
    cosine = math.cos(math.radians(sweep_deg))
    denominator = aspect_ratio + 2.0 * cosine
    value = section_cm0 * aspect_ratio * cosine**2 / denominator
    per_ar = section_cm0 * 2.0 * cosine**3 / denominator**2
    per_cosine = section_cm0 * 2.0 * aspect_ratio * cosine * (aspect_ratio + cosine) / denominator**2
    per_degree = per_cosine * -math.sin(math.radians(sweep_deg)) * math.pi / 180.0
    return value, per_ar, per_degree
