r"""OpenAeroStruct loads: the case's wing solved by OpenAeroStruct's vortex lattice, exact derivatives.

For each geometry (and, with Prandtl-Glauert, each Mach sample) the lattice is solved at three
angles of attack; the mission's CL is met by the even polar through those solutions
(:mod:`cdadt_oas.polar`), and the case's CD0 is added:

.. math:: C_D = C_{D_0} + \sum_k v_k \sum_m w_m(M) \sum_j C_{D,kmj}\, L_{kmj}(C_L^2)

where :math:`k` runs over the meshes of the Richardson extrapolation to the converged mesh
(:mod:`cdadt_oas.extrapolation`, weights :math:`v_k`; one mesh of weight 1 without it).

Derivatives: OpenAeroStruct's analytic partials, assembled by ``compute_totals`` of the nested
problem (:mod:`cdadt_oas.engine`) with respect to every mesh coordinate, chained through the
mesh's Jacobian in (area, AR, sweep, taper) (:func:`cdadt_oas.mesh.mesh_jacobian`, forward mode
through :meth:`~cdadt.models.TrapezoidalPlanform.geometry`) and through the polar fit and the Mach
spline in closed form. No finite differences.

The pitching moment is OpenAeroStruct's ``CM`` of the wing about the quarter chord of the mean
aerodynamic chord (its ``cg`` input), rescaled from its strip-wise estimate of that chord to the
planform's (0.1 % apart on the B738 wing at 4 x 12; :func:`cdadt_oas.mesh.moment_reference`),
met at the mission's CL by the odd moment polar of the same solves
(:func:`cdadt_oas.polar.odd_polar`) and combined over the meshes with the drag's weights
:math:`v_k`, plus the camber moment of the option ``section_cm0``
(:func:`cdadt.models.section_moment.wing_zero_lift_moment`). Its derivatives come from the
nested problem's ``compute_totals`` of ``CM`` with respect to the mesh and the reference point,
asked for only by :meth:`OpenAeroStructLoads.moment_gradients`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform, TrapezoidalPlanform
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt.models.validation import finite_float, finite_vector, per_point
from cdadt_oas.engine import EngineError
from cdadt_oas.extrapolation import mesh_levels, refusal
from cdadt_oas.mesh import SPACINGS, mesh_jacobian, wing_mesh
from cdadt_oas.polar import (
    odd_polar,
    odd_polar_sensitivity,
    powers,
)
from cdadt_oas.workspace import ALPHAS_DEG, PLANFORM_NAMES, OASWorkspace, SolvedPlanform

__all__ = ["ALPHAS_DEG", "MACH_MAX", "MAX_PANELS", "OASWorkspace", "OpenAeroStructLoads"]

MACH_MAX = 0.9
"""Largest Mach sample: Prandtl-Glauert is singular at 1 and meaningless well before."""

MAX_PANELS = 2000
"""Cap on chordwise x spanwise panels. OpenAeroStruct assembles its influence matrix and its
partials densely in Python: measured on the B738 wing, one solve takes ~0.03 s at 6 x 20,
~4 s at 12 x 40 and ~15 s at 16 x 52; beyond 2000 panels a single geometry costs minutes."""

_SWEEP_MAX_DEG = 80.0
# Leading-edge sweep beyond which the mesh's panels are slivers; no transport wing comes near.

# An inviscid lattice's coefficients are scale-invariant (OpenAeroStruct normalises by the
# mesh's own projected area): at fixed AR, sweep and taper the area changes size, not shape.
_SHAPE_NAMES = ("AR", "sweep", "taper")


class OpenAeroStructLoads(AerodynamicLoads):
    r"""Induced drag from OpenAeroStruct's vortex lattice of the trapezoidal wing, plus the case's CD0.

    The span efficiency comes from the lattice, so the ``e`` offered to :meth:`build` is not read
    and its gradient is exactly zero. OpenAeroStruct's aerodynamics is incompressible unless its
    Prandtl-Glauert transformation is asked for (``AeroPoint(compressible=True)``: the geometry
    is stretched by :math:`1/\sqrt{1-M^2}` streamwise, solved incompressibly, and the forces
    scaled back). This model asks for it by default (option ``compressible``), and then declares
    and differentiates ``mach``; with ``compressible = false`` the drag does not move with Mach
    and ``mach`` is not declared.

    .. rubric:: Options

    chordwise_panels, spanwise_panels : int
        Panels of the half wing, chordwise (uniform) and spanwise. Default 4 x 12; the product is
        capped at :data:`MAX_PANELS`.
    mesh_extrapolation : bool
        Richardson-extrapolate the drag to the converged mesh from this mesh and the two with
        half and three quarters of its panels (default true: e within 0.35 % of its converged
        value on the wings measured, against 7 to 9 % too high at 4 x 12 alone; see
        :mod:`cdadt_oas.extrapolation`). The panel counts must then be multiples of 4.
    spacing : str
        Spanwise spacing, ``"uniform"`` (default) or ``"cosine"`` (see :data:`~cdadt_oas.mesh.SPACINGS`).
    compressible : bool
        Prandtl-Glauert (default true) or the incompressible lattice.
    mach_samples : tuple of float
        Mach numbers the compressible lattice is solved at, strictly increasing within
        ``[0, MACH_MAX]``; flight Mach numbers must lie within them. Not used when incompressible.
    with_wave : bool
        Add OpenAeroStruct's wave drag (``WaveDrag``, Korn's equation) at every point. Default
        false. The case's CD0 (OpenConcept's parasite buildup) has no wave drag, so nothing is
        counted twice; it makes the drag move with Mach even when incompressible.
    thickness_to_chord : float
        Streamwise thickness of every panel strip, for the wave drag only. Default 0.12.
    section_cm0 : float
        The airfoil's zero-lift moment about its quarter chord, positive nose-up. Default 0: the
        flat mesh carries none. Added to Cm as the wing's, by
        :func:`~cdadt.models.section_moment.wing_zero_lift_moment`.
    """

    model_name: ClassVar[str] = "openaerostruct"
    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 1)
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "AR", "sweep", "taper", "mach")
    """Not ``e`` (the lattice computes its own) and not ``area`` (the coefficients are
    scale-invariant); ``mach`` only with Prandtl-Glauert or wave drag, set per configuration."""
    MOMENT_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "AR", "sweep", "taper", "mach")
    """The drag's names but CD0; ``mach`` only with Prandtl-Glauert (wave drag has no moment)."""
    OPTIONS: ClassVar[Mapping[str, Any]] = {
        "chordwise_panels": 4,
        "spanwise_panels": 12,
        "mesh_extrapolation": True,
        "spacing": "uniform",
        "compressible": True,
        "mach_samples": (0.0, 0.3, 0.5, 0.65, 0.75, 0.82, 0.9),
        "with_wave": False,
        "thickness_to_chord": 0.12,
        "section_cm0": 0.0,
    }

    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = (
        # The other branch of every switch, on a small mesh: incompressible (no Mach samples), the
        # wave drag on, cosine spacing.
        {
            "chordwise_panels": 2,
            "spanwise_panels": 6,
            "spacing": "cosine",
            "compressible": False,
            "with_wave": True,
            "mesh_extrapolation": False,
        },
    )
    ENVELOPE: ClassVar[Mapping[str, tuple[float, float]]] = MappingProxyType({"mach": (0.0, 0.9)})
    """Compressible: the Mach numbers solved, from the first to the last of ``mach_samples``."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # configured() makes a subclass per option set: declare Mach exactly when CD moves with it.
        shape = ("CL", "CD0", *_SHAPE_NAMES)
        moves_with_mach = cls.options["compressible"] or cls.options["with_wave"]
        cls.DRAG_DEPENDS_ON = (*shape, "mach") if moves_with_mach else shape
        moment = ("CL", *_SHAPE_NAMES)
        cls.MOMENT_DEPENDS_ON = (*moment, "mach") if cls.options["compressible"] else moment
        samples = cls.options["mach_samples"]
        compressible = cls.options["compressible"]
        cls.ENVELOPE = MappingProxyType({"mach": (float(samples[0]), float(samples[-1]))} if compressible else {})

    def __init__(self, zero_lift_drag: ArrayLike, workspace: OASWorkspace) -> None:
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)
        self._workspace = workspace

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Refuse panel counts, spacings and Mach samples the lattice cannot honour, before any solve."""
        name = cls.model_name
        for option in ("chordwise_panels", "spanwise_panels"):
            if options[option] < 1:
                raise LoadsError(f"{name}: {option} must be >= 1, got {options[option]}")
        panels = options["chordwise_panels"] * options["spanwise_panels"]
        if panels > MAX_PANELS:
            raise LoadsError(
                f"{name}: chordwise_panels * spanwise_panels = {panels} exceeds the cap of {MAX_PANELS} panels"
            )
        if options["mesh_extrapolation"]:
            problem = refusal(options["chordwise_panels"], options["spanwise_panels"])
            if problem:
                raise LoadsError(f"{name}: {problem}")
        if options["spacing"] not in SPACINGS:
            raise LoadsError(f"{name}: spacing must be one of {SPACINGS}, got {options['spacing']!r}")
        samples = options["mach_samples"]
        if len(samples) < 2 or not all(b > a for a, b in itertools.pairwise(samples)):
            raise LoadsError(f"{name}: mach_samples must be at least two strictly increasing values, got {samples}")
        if samples[0] < 0.0 or samples[-1] > MACH_MAX:
            raise LoadsError(f"{name}: mach_samples must lie in [0, {MACH_MAX}], got {samples}")
        if not 0.0 < options["thickness_to_chord"] < 0.5:
            raise LoadsError(f"{name}: thickness_to_chord must be in (0, 0.5), got {options['thickness_to_chord']}")
        finite_float(f"{name}: option section_cm0", options["section_cm0"], LoadsError)

    @classmethod
    def new_workspace(cls) -> OASWorkspace:
        """Return a fresh store: the nested OpenAeroStruct problems and solved polars of one study."""
        return OASWorkspace()

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> OpenAeroStructLoads:
        """Build from CD0 and the study's workspace; ``span_efficiency`` is the lattice's own.

        With ``workspace=None`` a private store is made, which builds its own nested problem: a
        study should pass :meth:`new_workspace`'s.

        Raises
        ------
        LoadsError
            For a workspace that is not an :class:`OASWorkspace`, naming what was given (another
            model's store holds another code's answers for the same wing).
        """
        if workspace is None:
            workspace = cls.new_workspace()
        elif not isinstance(workspace, OASWorkspace):
            raise LoadsError(
                f"{cls.model_name} needs the workspace from its own new_workspace(), got {type(workspace).__name__}"
            )
        return cls(zero_lift_drag, workspace)

    @property
    def workspace(self) -> OASWorkspace:
        """The store this model solves in (the one it was built with)."""
        return self._workspace

    # -- evaluation ------------------------------------------------------------------------

    def _solved(
        self, planform: Planform, derivatives: bool, moments: bool = False
    ) -> list[tuple[float, SolvedPlanform]]:
        """Return ``(weight, solutions)`` of every mesh the drag combines (one without extrapolation)."""
        if not isinstance(planform, TrapezoidalPlanform):
            raise LoadsError(f"{self.model_name} builds its mesh from a TrapezoidalPlanform, got {planform!r}")
        g = TrapezoidalPlanform.geometry(*planform.key)
        sweep = math.degrees(math.atan2(float(g["tip_leading_edge"]), float(g["semi_span"])))
        if abs(sweep) > _SWEEP_MAX_DEG:
            raise LoadsError(f"{self.model_name}: leading-edge sweep {sweep:.2f} deg exceeds +-{_SWEEP_MAX_DEG} deg")
        options = self.options
        levels = mesh_levels(options["chordwise_panels"], options["spanwise_panels"], options["mesh_extrapolation"])
        try:
            return [
                (
                    weight,
                    self._workspace.solved(
                        planform, {**options, "chordwise_panels": c, "spanwise_panels": s}, derivatives, moments
                    ),
                )
                for weight, c, s in levels
            ]
        except EngineError as exc:
            raise LoadsError(f"{self.model_name}: {exc}") from None

    def _weights(self, condition: FlightCondition) -> tuple[np.ndarray, np.ndarray]:
        mach = condition.mach
        if not self.options["compressible"]:
            if (mach >= 1.0).any():
                raise LoadsError(f"{self.model_name}: Mach {mach[mach >= 1.0][0]!r} is not subsonic")
            ones = np.ones((len(mach), 1))
            return ones, np.zeros_like(ones)
        samples = tuple(self.options["mach_samples"])
        outside = (mach < samples[0]) | (mach > samples[-1])
        if outside.any():
            raise LoadsError(
                f"{self.model_name}: Mach {mach[outside][0]!r} is outside the solved range "
                f"[{samples[0]}, {samples[-1]}] (set the option mach_samples to cover it)"
            )
        return self._workspace.spline(samples).weights(mach)

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL as asked, CD with CD0 added and Cm about the quarter MAC; no lateral loads."""
        cd0 = self._cd0(condition)
        weights, _ = self._weights(condition)
        cl = condition.CL
        levels = self._solved(planform, derivatives=False)
        polynomial = sum(weight * solved.polynomial for weight, solved in levels)
        induced = np.einsum("pm,md,pd->p", weights, polynomial, powers(cl, polynomial.shape[1])[0])
        if self.options["with_wave"]:
            induced += self._wave(condition, planform, derivatives=False)[0]
        moment = np.zeros(len(cl))
        for level, solved in levels:
            for m in range(len(solved.CL)):
                moment += level * weights[:, m] * odd_polar(solved.CL[m], solved.Cm[m], cl)[0]
        camber, _, _ = wing_zero_lift_moment(self.options["section_cm0"], planform.aspect_ratio, planform.sweep)
        return AeroCoefficients(CL=cl, CD=cd0 + induced, Cm=moment + camber)

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of Cm: OpenAeroStruct's partials, the Jacobians, the fit and spline."""
        self._cd0(condition)
        weights, d_weights = self._weights(condition)
        cl = condition.CL
        d_cl = np.zeros(len(cl))
        d_mach = np.zeros(len(cl))
        d_planform = np.zeros((len(cl), len(PLANFORM_NAMES)))
        # Combined over the meshes with the drag's weights, like the drag: so are its derivatives.
        for level, solved in self._solved(planform, derivatives=True, moments=True):
            for m in range(len(solved.CL)):
                moment, slope = odd_polar(solved.CL[m], solved.Cm[m], cl)
                basis, _, _ = odd_polar_sensitivity(solved.CL[m], solved.Cm[m], cl)
                d_cl += level * weights[:, m] * slope
                d_mach += level * d_weights[:, m] * moment
                d_planform += level * weights[:, m, None] * (basis @ solved.moment_gradients[m])
        _, per_ar, per_degree = wing_zero_lift_moment(
            self.options["section_cm0"], planform.aspect_ratio, planform.sweep
        )
        camber = {"AR": per_ar, "sweep": per_degree, "taper": 0.0}
        gradients = {"CL": d_cl}
        for column, name in enumerate(PLANFORM_NAMES):
            if name in _SHAPE_NAMES:
                gradients[name] = d_planform[:, column] + camber[name]
        if "mach" in self.MOMENT_DEPENDS_ON:
            gradients["mach"] = d_mach
        return gradients

    def _wave(self, condition: FlightCondition, planform: TrapezoidalPlanform, derivatives: bool) -> tuple:
        """OpenAeroStruct's wave drag at every point, and its derivatives (CL, Mach, planform) if asked."""
        options = self.options
        mesh = wing_mesh(*planform.key, options["chordwise_panels"], options["spanwise_panels"], options["spacing"])
        solver = self._workspace.engine.wave_solver(mesh.shape)
        try:
            cdw, d_cl, d_mach, d_mesh = solver.solve(
                mesh, options["thickness_to_chord"], condition.mach, condition.CL, derivatives
            )
        except EngineError as exc:
            raise LoadsError(f"{self.model_name}: {exc}") from None
        d_planform = None
        if derivatives:
            d_planform = d_mesh @ mesh_jacobian(
                planform, options["chordwise_panels"], options["spanwise_panels"], options["spacing"]
            )
        return cdw, d_cl, d_mach, d_planform

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of CD: OpenAeroStruct's partials, the mesh Jacobian, the fit and spline."""
        self._cd0(condition)
        weights, d_weights = self._weights(condition)
        cl = condition.CL
        levels = self._solved(planform, derivatives=True)
        # The extrapolated drag is a fixed linear combination of the meshes' drags: so are its derivatives.
        polynomial = sum(weight * solved.polynomial for weight, solved in levels)
        polynomial_gradients = sum(weight * solved.polynomial_gradients for weight, solved in levels)
        power, power_slope = powers(cl, polynomial.shape[1])
        d_cl = np.einsum("pm,md,pd->p", weights, polynomial, power_slope)
        d_mach = np.einsum("pm,md,pd->p", d_weights, polynomial, power)
        d_planform = np.einsum("pm,mdk,pd->pk", weights, polynomial_gradients, power)
        if self.options["with_wave"]:
            _, wave_cl, wave_mach, wave_planform = self._wave(condition, planform, derivatives=True)
            d_cl = d_cl + wave_cl
            d_mach = d_mach + wave_mach
            d_planform = d_planform + wave_planform
        gradients = {
            "CL": d_cl,
            "CD0": np.ones_like(cl),
            "e": np.zeros_like(cl),
            "area": np.zeros_like(cl),  # scale invariance, exactly (see _SHAPE_NAMES)
        }
        for column, name in enumerate(PLANFORM_NAMES):
            if name in _SHAPE_NAMES:
                gradients[name] = d_planform[:, column]
        if "mach" in self.DRAG_DEPENDS_ON:
            gradients["mach"] = d_mach
        return gradients
