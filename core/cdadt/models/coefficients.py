"""The six aerodynamic coefficients a loads model reports, at one or many flight points."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models._pointwise import Pointwise
from cdadt.models.errors import LoadsError
from cdadt.models.validation import finite_vector


class AeroCoefficients(Pointwise):
    """Lift, drag, sideforce and the three moment coefficients, at one or many flight points.

    Every component is stored as a 1-D array, so a whole mission phase and a single point are
    the same object with different lengths.

    Parameters
    ----------
    CL, CD : array_like
        Lift and drag coefficients. Required.
    CY, Cl, Cm, Cn : array_like, optional
        Sideforce, rolling-, pitching- and yawing-moment coefficients. Default zero: what a
        symmetric model in symmetric flight reports. The pitching moment ``Cm`` is taken about
        the quarter chord of the wing's mean aerodynamic chord, positive nose-up, and made
        dimensionless by dynamic pressure, reference area and mean aerodynamic chord; a model's
        aerodynamic centre therefore lies ``0.25 - dCm/dCL`` mean aerodynamic chords aft of the
        chord's leading edge.

    Raises
    ------
    ValueError
        If the components have different lengths (a length-1 component broadcasts).
    LoadsError
        If any component is NaN or infinite: a model must fail loudly, not hand a NaN on.

    Examples
    --------
    >>> coefficients = AeroCoefficients(CL=[0.5, 0.6], CD=[0.02, 0.024])
    >>> coefficients.CD
    array([0.02 , 0.024])
    >>> len(coefficients)
    2
    >>> coefficients.lateral_directional
    False
    """

    NAMES: ClassVar[tuple[str, ...]] = ("CL", "CD", "CY", "Cl", "Cm", "Cn")

    __slots__ = ()

    def __init__(
        self,
        CL: ArrayLike,
        CD: ArrayLike,
        CY: ArrayLike = 0.0,
        Cl: ArrayLike = 0.0,
        Cm: ArrayLike = 0.0,
        Cn: ArrayLike = 0.0,
    ) -> None:
        given = dict(zip(self.NAMES, (CL, CD, CY, Cl, Cm, Cn), strict=True))
        super().__init__({name: finite_vector(name, value, LoadsError) for name, value in given.items()})

    @property
    def CL(self) -> np.ndarray:
        """Lift coefficient."""
        return self._values["CL"]

    @property
    def CD(self) -> np.ndarray:
        """Drag coefficient: the one the mission consumes."""
        return self._values["CD"]

    @property
    def CY(self) -> np.ndarray:
        """Sideforce coefficient."""
        return self._values["CY"]

    @property
    def Cl(self) -> np.ndarray:
        """Rolling-moment coefficient."""
        return self._values["Cl"]

    @property
    def Cm(self) -> np.ndarray:
        """Pitching-moment coefficient (about the quarter chord of the mean aerodynamic chord, nose-up)."""
        return self._values["Cm"]

    @property
    def Cn(self) -> np.ndarray:
        """Yawing-moment coefficient."""
        return self._values["Cn"]

    @property
    def lateral_directional(self) -> bool:
        """Whether anything out of the symmetric plane (CY, Cl, Cn) is non-zero."""
        return bool(any(np.any(self._values[name] != 0.0) for name in ("CY", "Cl", "Cn")))
