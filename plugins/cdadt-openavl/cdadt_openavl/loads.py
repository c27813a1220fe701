# SPDX-License-Identifier: GPL-3.0-or-later
r"""Vortex-lattice loads: the case file's wing solved by AVL (through optvl), with exact derivatives.

For each geometry and Mach sample the lattice is solved at three angles; the Trefftz-plane pair
gives the induced-drag polar exactly (the lattice is linear in circulation):

.. math:: C_D = C_{D_0} + C_{D,min} + k\,(C_L - C_{L,minD})^2

The pitching moment about the quarter chord of the mean aerodynamic chord is the lattice's
near-field moment at the angle where its near-field lift is the flight CL, from the exact
near-field moment polar of the same three solves (:mod:`~cdadt_openavl.lattice.moment`), plus
the wing's camber moment carried from the option ``section_cm0`` by the DATCOM relation
(:func:`cdadt.models.section_moment.wing_zero_lift_moment`). Its aerodynamic centre is AVL's own
neutral point of the wing.

Between Mach samples the polar coefficients are interpolated by the polynomial in
:math:`\beta = \sqrt{1-M^2}` through the samples (by default nine, at Chebyshev points of
:math:`\beta`): on the B738 wing CD is within 1e-10 of a direct solve at any Mach in range and
dCD/dM within 2e-5 of the lattice's exact derivative (relative to its largest value). The Mach derivative
reported is the interpolant's, so it is the exact derivative of the reported drag. Planform derivatives come from
optvl's adjoint with respect to section chords, leading edges and reference data, chained
through :meth:`~cdadt.models.TrapezoidalPlanform.geometry` differentiated in forward mode
(:func:`cdadt.models.forward.jacobian`). The moment's derivatives are made the same way, from the
adjoints of the moment and the near-field lift, asked for only when
:meth:`OpenAVLLoads.moment_gradients` is.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform, TrapezoidalPlanform
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt.models.validation import finite_float, finite_vector, per_point
from cdadt_openavl import lattice
from cdadt_openavl.lattice import LatticeError
from cdadt_openavl.lattice.mach import LEBESGUE_MAX
from cdadt_openavl.lattice.moment import MOMENT_TERMS, moment_at_lift, moment_slope_at_lift
from cdadt_openavl.workspace import DRAG_TERMS, PLANFORM_NAMES, LatticeWorkspace, SolvedPlanform

__all__ = ["LatticeWorkspace", "OpenAVLLoads"]

# An inviscid lattice's coefficients are scale-invariant: at fixed AR, sweep and taper the area
# changes the wing's size, not its shape, so dCD/darea is zero and not declared.
_SHAPE_NAMES = ("AR", "sweep", "taper")


def _check_mach_samples(model_name: str, samples: Any) -> None:
    """Raise :class:`LoadsError` naming ``mach_samples`` unless it is a usable set of samples."""
    allowed = f"at least 2 strictly increasing Mach numbers in [0, {lattice.MACH_MAX}]"
    if isinstance(samples, (str, bytes)) or not isinstance(samples, Sequence):
        raise LoadsError(f"{model_name}: mach_samples must be a list of {allowed}, got {samples!r}")
    for value in samples:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise LoadsError(f"{model_name}: mach_samples must be {allowed}, got {samples!r} (holds {value!r})")
    values = np.array(samples, dtype=float)
    if (
        values.size < 2
        or not np.all(np.isfinite(values))
        or not np.all(np.diff(values) > 0.0)
        or values[0] < 0.0
        or values[-1] > lattice.MACH_MAX
    ):
        raise LoadsError(f"{model_name}: mach_samples must be {allowed}, got {list(samples)!r}")
    amplification = lattice.lebesgue_constant(values)
    if amplification > LEBESGUE_MAX:
        raise LoadsError(
            f"{model_name}: mach_samples {list(samples)!r} would make the interpolating polynomial amplify "
            f"errors {amplification:.3g}-fold (at most {LEBESGUE_MAX:g}); use fewer samples or Chebyshev "
            "points, cdadt_openavl.lattice.chebyshev_samples(low, high, count)"
        )


class OpenAVLLoads(AerodynamicLoads):
    """Induced drag from an AVL vortex lattice of the trapezoidal wing, plus the case's CD0.

    The span efficiency comes from the lattice, so the ``e`` offered to :meth:`build` is not
    read and its gradient is exactly zero. Compressibility (Prandtl-Glauert) makes the drag move
    with Mach, which is declared and differentiated.

    .. rubric:: Options

    chordwise_panels, spanwise_panels : int
        Vortices per half wing, chordwise (cosine spacing) and spanwise (cosine). Default 6 x 20;
        the product is capped at :data:`~cdadt_openavl.lattice.MAX_VORTICES`.
    mach_samples : tuple of float
        Mach numbers the lattice is solved at, at least two, strictly increasing within
        ``[0, MACH_MAX]``; flight Mach numbers must lie within them. Default: nine at the
        Chebyshev points of beta over ``[0, 0.9]`` (:func:`~cdadt_openavl.lattice.chebyshev_samples`).
        Samples whose polynomial would amplify errors more than
        :data:`~cdadt_openavl.lattice.mach.LEBESGUE_MAX`-fold (many, equally spaced) are refused.
    section_cm0 : float
        The airfoil's zero-lift moment about its quarter chord, positive nose-up (about -0.05 for
        a moderately cambered section). Default 0: the lattice's flat sections carry none. Added
        to Cm as the wing's, by :func:`~cdadt.models.section_moment.wing_zero_lift_moment`.
    """

    model_name: ClassVar[str] = "vortex_lattice"
    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 1)
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "AR", "sweep", "taper", "mach")
    """Not ``e`` (the lattice computes its own) and not ``area``: the coefficients of an inviscid
    lattice do not change when the wing is scaled at fixed shape, so area reaches the drag force
    only through ``q S``, which the adapter differentiates."""
    MOMENT_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "AR", "sweep", "taper", "mach")
    """The same names as the drag's but ``CD0``: the moment is scale-invariant too."""
    OPTIONS: ClassVar[Mapping[str, Any]] = {
        "chordwise_panels": lattice.DEFAULT_NCHORD,
        "spanwise_panels": lattice.DEFAULT_NSPAN,
        "mach_samples": lattice.chebyshev_samples(0.0, lattice.MACH_MAX, 9),
        "section_cm0": 0.0,
    }
    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = (
        # A coarse lattice interpolated from five samples over a narrower range: other panel counts,
        # another polynomial in beta, an envelope that ends below the panel's Mach 0.9.
        {"chordwise_panels": 3, "spanwise_panels": 8, "mach_samples": lattice.chebyshev_samples(0.0, 0.85, 5)},
    )
    ENVELOPE: ClassVar[Mapping[str, tuple[float, float]]] = MappingProxyType({"mach": (0.0, lattice.MACH_MAX)})
    """The Mach numbers solved: from the first to the last of ``mach_samples`` (outside, a LoadsError)."""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # configured() makes a subclass per option set: its envelope is its own Mach samples' range.
        samples = cls.options["mach_samples"]
        try:
            low, high = float(samples[0]), float(samples[-1])
        except (TypeError, ValueError, IndexError):
            return  # not a sequence of numbers: check_options refuses it by name when the model is built
        cls.ENVELOPE = MappingProxyType({"mach": (low, high)})

    def __init__(self, zero_lift_drag: ArrayLike, workspace: LatticeWorkspace) -> None:
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)
        self._workspace = workspace

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Refuse panel counts and Mach samples the lattice cannot honour, before any solve."""
        try:
            lattice.check_density(
                options["chordwise_panels"], options["spanwise_panels"], ("chordwise_panels", "spanwise_panels")
            )
        except LatticeError as exc:
            raise LoadsError(f"{cls.model_name}: {exc}") from None
        _check_mach_samples(cls.model_name, options["mach_samples"])
        finite_float(f"{cls.model_name}: option section_cm0", options["section_cm0"], LoadsError)

    @classmethod
    def new_workspace(cls) -> LatticeWorkspace:
        """Return a fresh store: reusable solvers and solved polars for one study."""
        return LatticeWorkspace()

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> OpenAVLLoads:
        """Build from CD0 and the study's workspace; ``span_efficiency`` is the lattice's own.

        With ``workspace=None`` a private store is made, which costs a new solver (memory optvl
        never frees): a study should pass :meth:`new_workspace`'s.
        """
        if workspace is None:
            workspace = cls.new_workspace()
        elif not isinstance(workspace, LatticeWorkspace):
            raise LoadsError(
                f"{cls.model_name} needs the workspace from its own new_workspace(), got {type(workspace).__name__}"
            )
        return cls(zero_lift_drag, workspace)  # type: ignore[arg-type]

    @property
    def workspace(self) -> LatticeWorkspace:
        """The store this model solves in (the one it was built with)."""
        return self._workspace

    # -- evaluation ------------------------------------------------------------------------

    def _solved(self, planform: Planform, derivatives: bool, moments: bool = False) -> SolvedPlanform:
        """Solve (or recall) the polar at every Mach sample for this planform."""
        if not isinstance(planform, TrapezoidalPlanform):
            raise LoadsError(f"{self.model_name} builds its lattice from a TrapezoidalPlanform, got {planform!r}")
        try:
            return self._workspace.solved(planform, self.options, derivatives, moments)
        except LatticeError as exc:
            raise LoadsError(f"{self.model_name}: {exc}") from None

    def _moment(self, cl: np.ndarray, terms: Mapping[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, dict]:
        """Return the near-field moment at ``cl``, dCm/dCL and dCm/d(moment term), or refuse."""
        try:
            return moment_at_lift(cl, {name: terms[name] for name in MOMENT_TERMS})
        except LatticeError as exc:
            raise LoadsError(f"{self.model_name}: {exc}") from None

    def _weights(self, condition: FlightCondition) -> tuple[np.ndarray, np.ndarray]:
        samples = self.options["mach_samples"]
        mach = condition.mach
        outside = (mach < samples[0]) | (mach > samples[-1])
        if outside.any():
            raise LoadsError(
                f"{self.model_name}: Mach {mach[outside][0]!r} is outside the solved range "
                f"[{samples[0]}, {samples[-1]}] (set the option mach_samples to cover it)"
            )
        return self._workspace.mach_weights(samples, mach)

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    @staticmethod
    def _terms(solved: SolvedPlanform, weights: np.ndarray) -> dict[str, np.ndarray]:
        """Interpolate each polar coefficient to the flight points with the Mach weights."""
        return {term: weights @ values for term, values in solved.terms.items()}

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return the six coefficients: CD with CD0 added, Cm about the quarter MAC, no lateral loads."""
        cd0 = self._cd0(condition)
        weights, _ = self._weights(condition)
        terms = self._terms(self._solved(planform, derivatives=False), weights)
        cl = condition.CL
        cd = cd0 + terms["CDmin"] + terms["k"] * (cl - terms["CLminD"]) ** 2
        cm, _, _ = self._moment(cl, terms)
        camber, _, _ = wing_zero_lift_moment(self.options["section_cm0"], planform.aspect_ratio, planform.sweep)
        return AeroCoefficients(CL=cl, CD=cd, Cm=cm + camber)

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of Cm: lattice adjoint, planform Jacobian, Mach weights, camber relation."""
        self._cd0(condition)
        weights, d_weights = self._weights(condition)
        solved = self._solved(planform, derivatives=True, moments=True)
        cl = condition.CL
        _, per_cl, per_term = self._moment(cl, self._terms(solved, weights))
        mach_slopes = self._terms(solved, d_weights)
        planform_total = np.zeros((len(cl), len(PLANFORM_NAMES)))
        for index, term in enumerate(MOMENT_TERMS):
            planform_total += per_term[term][:, None] * (weights @ solved.moment_gradients[:, index, :])
        _, per_ar, per_degree = wing_zero_lift_moment(
            self.options["section_cm0"], planform.aspect_ratio, planform.sweep
        )
        camber = {"AR": per_ar, "sweep": per_degree, "taper": 0.0}
        gradients = {
            "CL": per_cl,
            "mach": sum(per_term[term] * mach_slopes[term] for term in MOMENT_TERMS),
        }
        for column, name in enumerate(PLANFORM_NAMES):
            if name in _SHAPE_NAMES:
                gradients[name] = planform_total[:, column] + camber[name]
        return gradients

    def moment_slope_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of dCm/dCL: the moment polar's, chained as :meth:`moment_gradients`'.

        The camber's moment does not change with lift, so it does not enter.
        """
        self._cd0(condition)
        weights, d_weights = self._weights(condition)
        solved = self._solved(planform, derivatives=True, moments=True)
        cl = condition.CL
        try:
            _, per_cl, per_term = moment_slope_at_lift(cl, self._terms(solved, weights))
        except LatticeError as exc:
            raise LoadsError(f"{self.model_name}: {exc}") from None
        mach_slopes = self._terms(solved, d_weights)
        planform_total = np.zeros((len(cl), len(PLANFORM_NAMES)))
        for index, term in enumerate(MOMENT_TERMS):
            planform_total += per_term[term][:, None] * (weights @ solved.moment_gradients[:, index, :])
        gradients = {"CL": per_cl, "mach": sum(per_term[term] * mach_slopes[term] for term in MOMENT_TERMS)}
        for column, name in enumerate(PLANFORM_NAMES):
            if name in _SHAPE_NAMES:
                gradients[name] = planform_total[:, column]
        return gradients

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of CD: lattice adjoint, planform Jacobian and Mach weights."""
        self._cd0(condition)
        weights, d_weights = self._weights(condition)
        solved = self._solved(planform, derivatives=True)
        terms = self._terms(solved, weights)
        cl = condition.CL
        offset = cl - terms["CLminD"]
        # dCD/d(CDmin, k, CLminD) at every flight point
        sensitivity = {"CDmin": np.ones_like(cl), "k": offset**2, "CLminD": -2.0 * terms["k"] * offset}

        mach_slopes = self._terms(solved, d_weights)
        gradients = {
            "CL": 2.0 * terms["k"] * offset,
            "CD0": np.ones_like(cl),
            "e": np.zeros_like(cl),
            "mach": sum(sensitivity[t] * mach_slopes[t] for t in sensitivity),
        }

        # d term / d planform at each Mach sample, interpolated to the flight points
        planform_total = np.zeros((len(cl), len(PLANFORM_NAMES)))
        for index, term in enumerate(DRAG_TERMS):
            planform_total += sensitivity[term][:, None] * (weights @ solved.planform_gradients[:, index, :])
        for column, name in enumerate(PLANFORM_NAMES):
            if name in _SHAPE_NAMES:
                gradients[name] = planform_total[:, column]
        gradients["area"] = np.zeros_like(cl)  # scale invariance, exactly (see _SHAPE_NAMES)
        return gradients
