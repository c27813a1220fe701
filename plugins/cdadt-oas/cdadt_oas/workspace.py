"""The study-owned store of ``openaerostruct``: the planforms solved, with their polars and derivatives.

A :class:`OASWorkspace` holds, per planform, the lattice's polars at every Mach sample and mesh
level with their planform gradients (:class:`SolvedPlanform`), and the Mach splines of the
sample sets asked for; :data:`ALPHAS_DEG` are the angles each geometry is solved at.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from cdadt.models import LoadsError, TrapezoidalPlanform
from cdadt.models.store import SolvedStore
from cdadt_oas.engine import AeroEngine
from cdadt_oas.mesh import mesh_jacobian, moment_reference, reference_jacobian, wing_mesh
from cdadt_oas.polar import (
    MachSpline,
    even_polar_sensitivity,
    odd_polar_sensitivity,
    power_coefficients,
)

__all__ = ["ALPHAS_DEG", "PLANFORM_NAMES", "OASWorkspace", "SolvedPlanform", "solved_machs"]

ALPHAS_DEG = (4.0, 8.0, 12.0)
"""Angles the lattice is solved at. With the origin (the flat wing carries nothing at zero
incidence) they fix a cubic in CL²; 12 deg reaches CL ~1.3 on the B738 wing, beyond any
mission point but the takeoff rotation."""

PLANFORM_NAMES = ("area", "AR", "sweep", "taper")
"""The planform numbers, in the order of the planform gradients' last axis."""


@dataclass(frozen=True)
class SolvedPlanform:
    """The solutions of one planform at every Mach sample of one mesh.

    Attributes
    ----------
    CL, CD : numpy.ndarray
        ``[sample, angle]``: OpenAeroStruct's coefficients.
    gradients : numpy.ndarray or None
        ``[sample, angle, planform]``: ``dCD_j - p'(s_j) 2 CL_j dCL_j`` with respect to (area,
        AR, sweep, taper), the combination the polar's derivative needs (see
        :func:`~cdadt_oas.polar.even_polar_sensitivity`); ``None`` when solved for values only.
    polynomial : numpy.ndarray
        ``[sample, degree]``: the even polar at each Mach sample in powers of CL² (see
        :func:`~cdadt_oas.polar.power_coefficients`), what an evaluation reads.
    polynomial_gradients : numpy.ndarray or None
        ``[sample, degree, planform]``: the same map applied to ``gradients``: the polar's
        derivative in (area, AR, sweep, taper) in powers of CL².
    Cm : numpy.ndarray or None
        ``[sample, angle]``: the pitching moment about the quarter chord of the mean aerodynamic
        chord.
    moment_gradients : numpy.ndarray or None
        ``[sample, angle, planform]``: the moment polar's combination of the samples' derivatives
        (see :func:`~cdadt_oas.polar.odd_polar_sensitivity`); ``None`` unless solved with moments.
    """

    CL: np.ndarray
    CD: np.ndarray
    gradients: np.ndarray | None
    polynomial: np.ndarray
    polynomial_gradients: np.ndarray | None
    Cm: np.ndarray | None = None
    moment_gradients: np.ndarray | None = None


class OASWorkspace:
    """The study-owned store of the OpenAeroStruct model.

    Holds an :class:`~cdadt_oas.engine.AeroEngine` (one nested OpenAeroStruct problem per mesh
    size, built once and reused for every geometry), the Mach splines, and the planforms solved
    on each mesh (a :class:`~cdadt.models.store.SolvedStore`: the last ``planforms`` solved with
    derivatives and, apart, the last ``planforms`` solved for values only), so that the many
    evaluations of a study at one geometry cost a lookup, and the wings a finite difference or a
    line search visits never push out the ones whose derivatives were solved. Create one per
    study with :meth:`OpenAeroStructLoads.new_workspace` and hand it to every build; one store
    handed to several studies or checks serves each wing it holds to all of them.
    """

    def __init__(self, planforms: int = 64) -> None:
        self.engine = AeroEngine()
        self._planforms = SolvedStore(planforms)
        self._splines: dict[tuple[float, ...], MachSpline] = {}
        self.solves = 0
        """Lattice solves run so far (one per angle, Mach sample and geometry)."""

    def __len__(self) -> int:
        return len(self._planforms)

    def close(self) -> None:
        """Release the nested problems and the solved planforms now rather than at collection."""
        self._planforms.clear()
        self.engine.close()

    def spline(self, samples: tuple[float, ...]) -> MachSpline:
        """Return the Mach spline over ``samples``, built once."""
        spline = self._splines.get(samples)
        if spline is None:
            spline = self._splines[samples] = MachSpline(samples)
        return spline

    def solved(
        self, planform: TrapezoidalPlanform, options: Mapping[str, Any], derivatives: bool, moments: bool = False
    ) -> SolvedPlanform:
        """Return (solving if needed) the planform's solutions at every Mach sample of ``options``.

        ``moments`` (with ``derivatives``) also differentiates the pitching moment: one adjoint
        more per angle and Mach sample than the drag's two.
        """
        chordwise, spanwise = options["chordwise_panels"], options["spanwise_panels"]
        machs = solved_machs(options)
        key = (planform.key, chordwise, spanwise, options["spacing"], options["compressible"], machs)
        moments = moments and derivatives
        hit = self._planforms.get(key, derivatives)
        if hit is not None and (hit.moment_gradients is not None or not moments):
            return hit
        mesh = wing_mesh(*planform.key, chordwise, spanwise, options["spacing"])
        reference = moment_reference(*planform.key, spanwise, options["spacing"])
        solver = self.engine.solver(mesh.shape, options["compressible"])
        solutions = [solver.solve(mesh, mach, ALPHAS_DEG, derivatives, reference[:3], moments) for mach in machs]
        self.solves += len(machs) * len(ALPHAS_DEG)
        cl = np.array([solution.CL for solution in solutions])
        cd = np.array([solution.CD for solution in solutions])
        cm = np.array([solution.CM for solution in solutions]) * reference[3]
        if not np.all(np.diff(np.concatenate([np.zeros((len(machs), 1)), cl], axis=1), axis=1) > 0.0):
            raise LoadsError(f"lift does not rise with incidence on this wing: CL = {cl.tolist()} at {ALPHAS_DEG} deg")
        gradients = moment_gradients = None
        if derivatives:
            jacobian = mesh_jacobian(planform, chordwise, spanwise, options["spacing"])
            gradients = np.empty((len(machs), len(ALPHAS_DEG), len(PLANFORM_NAMES)))
            for m, solution in enumerate(solutions):
                _, node_slope = even_polar_sensitivity(cl[m], cd[m], cl[m])
                combined = solution.dCD_dmesh - node_slope[:, None] * solution.dCL_dmesh
                gradients[m] = combined @ jacobian
            gradients.setflags(write=False)
        if moments:
            moment_gradients = _moment_gradients(planform, options, solutions, jacobian, cl, cm)
        polynomial = np.array([power_coefficients(cl[m], cd[m]) for m in range(len(machs))])
        polynomial_gradients = None
        if gradients is not None:
            polynomial_gradients = np.array([power_coefficients(cl[m], gradients[m]) for m in range(len(machs))])
        for array in (cl, cd, cm, polynomial, polynomial_gradients):
            if array is not None:
                array.setflags(write=False)
        entry = SolvedPlanform(cl, cd, gradients, polynomial, polynomial_gradients, cm, moment_gradients)
        self._planforms.put(key, entry, derivatives)
        return entry


def _moment_gradients(
    planform: TrapezoidalPlanform,
    options: Mapping[str, Any],
    solutions: list,
    jacobian: np.ndarray,
    cl: np.ndarray,
    cm: np.ndarray,
) -> np.ndarray:
    """Return ``[sample, angle, planform]``: the odd moment polar's combination of dCm and dCL.

    ``Cm_j = ratio CM_j``, so dCm_j is the ratio times CM's mesh and reference-point derivatives
    chained through their Jacobians, plus CM_j times the ratio's.
    """
    ratio = moment_reference(*planform.key, options["spanwise_panels"], options["spacing"])[3]
    reference = reference_jacobian(planform, options["spanwise_panels"], options["spacing"])
    chained = np.empty((len(solutions), len(ALPHAS_DEG), len(PLANFORM_NAMES)))
    for m, solution in enumerate(solutions):
        d_coefficient = solution.dCM_dmesh @ jacobian + solution.dCM_dreference @ reference[:3]
        d_cm = ratio * d_coefficient + (cm[m] / ratio)[:, None] * reference[3][None, :]
        d_cl = solution.dCL_dmesh @ jacobian
        _, per_moment, per_lift = odd_polar_sensitivity(cl[m], cm[m], cl[m])
        chained[m] = per_moment[:, None] * d_cm - per_lift[:, None] * d_cl
    chained.setflags(write=False)
    return chained


def solved_machs(options: Mapping[str, Any]) -> tuple[float, ...]:
    """Return the Mach numbers the lattice is solved at: the samples, or 0 alone when incompressible."""
    return tuple(options["mach_samples"]) if options["compressible"] else (0.0,)
