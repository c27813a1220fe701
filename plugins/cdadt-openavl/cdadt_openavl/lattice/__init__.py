# SPDX-License-Identifier: GPL-3.0-or-later
r"""Vortex-lattice engine: exact induced-drag polars of a trapezoidal half wing via optvl.

This package depends only on numpy and optvl (imported lazily). It turns a two-section
half wing into the coefficients of the drag polar the loads model reports,

.. math:: C_D = C_{D,min} + k\,(C_L - C_{L,minD})^2, \qquad C_m = C_{m0} + \frac{dC_m}{dC_L} C_L,

with exact derivatives from optvl's adjoint, and validates every input before any
Fortran runs (several bad inputs make optvl return garbage or end the process).
CL and CD of the polar are the Trefftz-plane pair (CLff, CDff), for which the quadratic
is exact; the near-field CL differs by ~0.3 % and its CD is not exactly quadratic.

One module per job:

* :mod:`~cdadt_openavl.lattice.inputs` - :class:`HalfWing` (validated geometry and reference
  data) and the checks of Mach, density and angle of attack against optvl's limits.
* :mod:`~cdadt_openavl.lattice.polar` - :class:`Polar`, the result of a solve, and the fits
  behind it.
* :mod:`~cdadt_openavl.lattice.engine` - :class:`LatticeEngine`, which owns one reusable
  ``OVLSolver`` per lattice density: :meth:`~LatticeEngine.solve` (values),
  :meth:`~LatticeEngine.solve_with_derivatives`, :meth:`~LatticeEngine.evaluate` (raw
  coefficients at one angle of attack).
* :mod:`~cdadt_openavl.lattice.loading` - how optvl is imported, and what loading its library
  leaves on disk (removed, or repaired when another process left it dangling).
* :mod:`~cdadt_openavl.lattice.mach` - :func:`mach_weights`, :func:`interpolate`: the
  polynomial in beta = sqrt(1 - M^2) between Mach samples, and :func:`chebyshev_samples`
  to place them.
* :mod:`~cdadt_openavl.lattice.stability` - :func:`neutral_points`: AVL's own neutral point at a
  lift coefficient, the reference of the loads model's aerodynamic centre.
* :class:`LatticeError`, :class:`LatticeInputError` - the only exceptions raised on purpose.
"""

from .engine import LatticeEngine
from .errors import LatticeError, LatticeInputError
from .inputs import (
    DEFAULT_ALPHAS_DEG,
    DEFAULT_NCHORD,
    DEFAULT_NSPAN,
    INPUT_NAMES,
    MACH_MAX,
    MAX_VORTICES,
    HalfWing,
    check_density,
)
from .mach import chebyshev_samples, interpolate, lebesgue_constant, mach_weights
from .polar import OUTPUT_NAMES, Polar
from .stability import neutral_points

__all__ = [
    "DEFAULT_ALPHAS_DEG",
    "DEFAULT_NCHORD",
    "DEFAULT_NSPAN",
    "INPUT_NAMES",
    "MACH_MAX",
    "MAX_VORTICES",
    "OUTPUT_NAMES",
    "HalfWing",
    "LatticeEngine",
    "LatticeError",
    "LatticeInputError",
    "Polar",
    "chebyshev_samples",
    "check_density",
    "interpolate",
    "lebesgue_constant",
    "mach_weights",
    "neutral_points",
]
