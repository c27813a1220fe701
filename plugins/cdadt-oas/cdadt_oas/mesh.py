"""The OpenAeroStruct mesh of the case's trapezoidal wing, and its Jacobian in the planform numbers.

The wing is stated once, by :meth:`cdadt.models.TrapezoidalPlanform.geometry` (quarter-chord
sweep, straight taper): this module only places the mesh points on it. The mesh is the port
half wing OpenAeroStruct expects with ``symmetry=True``: shape ``(chordwise + 1, spanwise + 1,
3)``, leading edge first, tip (``y = -b/2``) first and root (``y = 0``) last, flat in ``z = 0``.
Written against an injected array module so that forward mode
(:func:`cdadt.models.forward.jacobian`) differentiates the same statement the solve uses.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cdadt.models import TrapezoidalPlanform
from cdadt.models.forward import FORWARD, jacobian

__all__ = ["SPACINGS", "mesh_jacobian", "moment_reference", "reference_jacobian", "spanwise_stations", "wing_mesh"]

SPACINGS = ("cosine", "uniform")
"""Spanwise spacing of the mesh lines: ``cosine`` clusters them at the root and the tip of the
half wing (the two ends of its loading: the tip vortex and the swept wing's root kink),
``uniform`` is OpenConcept's ``TrapezoidalPlanformMesh`` (what ``VLMDragPolar`` solves on).
Chordwise the lines are always uniform: OpenAeroStruct puts each bound vortex at the quarter
chord of its panel and the collocation point at three quarters, a rule stated for even panels."""


def spanwise_stations(spanwise: int, spacing: str) -> np.ndarray:
    """Return the fraction of the semi-span of each spanwise mesh line, tip (1) to root (0)."""
    if spacing == "cosine":
        return 0.5 * (1.0 + np.cos(np.linspace(0.0, np.pi, spanwise + 1)))
    if spacing == "uniform":
        return np.linspace(1.0, 0.0, spanwise + 1)
    raise ValueError(f"spacing must be one of {SPACINGS}, got {spacing!r}")


def wing_mesh(
    area: Any, aspect_ratio: Any, sweep: Any, taper: Any, chordwise: int, spanwise: int, spacing: str, arrays: Any = np
) -> Any:
    """Return the half-wing mesh, shape ``(chordwise + 1, spanwise + 1, 3)``, in ``arrays``.

    Every mesh line runs streamwise from the leading to the trailing edge at its station, so the
    mesh's projected area is the planform's area exactly and OpenAeroStruct's reference area
    (``S_ref_type = "projected"``, doubled for the symmetric half) is the case's.
    """
    g = TrapezoidalPlanform.geometry(area, aspect_ratio, sweep, taper, arrays=arrays)
    eta = spanwise_stations(spanwise, spacing)  # constants: spacing is not differentiated
    xi = np.linspace(0.0, 1.0, chordwise + 1)
    leading_edge = g["tip_leading_edge"] * eta
    chord = g["root_chord"] + (g["tip_chord"] - g["root_chord"]) * eta
    x = leading_edge[None, :] + xi[:, None] * chord[None, :]
    y = -g["semi_span"] * eta[None, :] + 0.0 * x
    return arrays.stack([x, y, 0.0 * x], axis=-1)


def mesh_jacobian(planform: TrapezoidalPlanform, chordwise: int, spanwise: int, spacing: str) -> np.ndarray:
    """Return d(mesh)/d(area, AR, sweep, taper), shape ``(mesh.size, 4)``, exactly, in forward mode."""

    def mesh_of(numbers: Any) -> Any:
        return wing_mesh(numbers[0], numbers[1], numbers[2], numbers[3], chordwise, spanwise, spacing, arrays=FORWARD)

    return jacobian(mesh_of, np.asarray(planform.key, dtype=np.float64)).reshape(-1, 4)


def moment_reference(
    area: Any, aspect_ratio: Any, sweep: Any, taper: Any, spanwise: int, spacing: str, arrays: Any = np
) -> Any:
    r"""Return the moment reference and OpenAeroStruct's chord over the planform's: ``[x, y, z, ratio]``.

    The point is the quarter chord of the mean aerodynamic chord, in the mesh's frame (the root's
    leading edge at the origin). OpenAeroStruct divides its ``CM`` by its own estimate of the
    mean aerodynamic chord, :math:`\sum_k \bar c_k^2\, w_k / S` over the mesh's strips (mean
    chord :math:`\bar c_k`, width :math:`w_k`); ``ratio`` is that over the planform's, which
    turns its ``CM`` into the planform's Cm. The strips' chords are linear in the stations, so the
    sum is three constant sums of the stations times powers of the chords. Written against
    ``arrays`` so that :func:`cdadt.models.forward.jacobian` differentiates it.
    """
    g = TrapezoidalPlanform.geometry(area, aspect_ratio, sweep, taper, arrays=arrays)
    eta = spanwise_stations(spanwise, spacing)
    widths = np.abs(np.diff(eta))  # of the semi-span
    middles = 0.5 * (eta[1:] + eta[:-1])
    sums = [float(np.sum(middles**power * widths)) for power in (0, 1, 2)]
    change = g["tip_chord"] - g["root_chord"]
    squares = g["root_chord"] ** 2 * sums[0] + 2.0 * g["root_chord"] * change * sums[1] + change**2 * sums[2]
    estimate = 2.0 * g["semi_span"] * squares / area
    zero = 0.0 * g["span"]
    quarter = g["mac_leading_edge"] + 0.25 * g["mean_aerodynamic_chord"]
    return arrays.stack([quarter, zero, zero, estimate / g["mean_aerodynamic_chord"]])


def reference_jacobian(planform: TrapezoidalPlanform, spanwise: int, spacing: str) -> np.ndarray:
    """Return d(:func:`moment_reference`)/d(area, AR, sweep, taper), shape ``(4, 4)``, exactly, in forward mode."""

    def reference_of(numbers: Any) -> Any:
        return moment_reference(numbers[0], numbers[1], numbers[2], numbers[3], spanwise, spacing, arrays=FORWARD)

    return np.asarray(jacobian(reference_of, np.asarray(planform.key, dtype=np.float64)), dtype=float).reshape(4, 4)
