# SPDX-License-Identifier: GPL-3.0-or-later
"""AVL's own stability derivatives of a half wing: its neutral point at a lift coefficient.

The reference the loads model's aerodynamic centre is verified against (``0.25 - dCm/dCL`` from
the exact near-field moment polar): AVL trims the wing to each CL by its own angle-of-attack
constraint and reports the neutral point among its stability derivatives.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .engine import LatticeEngine
from .errors import LatticeInputError
from .inputs import DEFAULT_NCHORD, DEFAULT_NSPAN, HalfWing

__all__ = ["neutral_points"]


def neutral_points(
    wing: HalfWing, mach: float, lifts: Sequence[float], nchord: int = DEFAULT_NCHORD, nspan: int = DEFAULT_NSPAN
) -> np.ndarray:
    """Return AVL's neutral point of ``wing`` at each lift coefficient of ``lifts``.

    Parameters
    ----------
    wing : HalfWing
        The half wing.
    mach : float
        Its Mach number (validated as every solve's).
    lifts : sequence of float
        Lift coefficients AVL trims the wing to, by its angle of attack.
    nchord, nspan : int
        The lattice density.

    Returns
    -------
    numpy.ndarray
        The neutral point's x in AVL's axes (metres aft of the root's leading edge), per lift.

    Raises
    ------
    LatticeInputError
        A lift coefficient that is not a finite number, before any Fortran runs.

    Notes
    -----
    A solver of its own: the lift constraint would otherwise stay on a shared solver, whose
    polars are solved at given angles.
    """
    values = np.asarray(lifts, dtype=float).reshape(-1)
    if not np.all(np.isfinite(values)):
        raise LatticeInputError(f"lifts must be finite lift coefficients, got {values.tolist()}")
    engine = LatticeEngine(cache_size=0)
    try:
        with engine._session(wing, mach, nchord, nspan) as slot:
            found = []
            for lift in values:
                slot.solver.set_constraint("alpha", "CL", float(lift))
                slot.solver.execute_run()
                found.append(float(slot.solver.get_stab_derivs()["neutral point"]))
    finally:
        engine.close()
    return np.array(found)
