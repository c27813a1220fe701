r"""Richardson extrapolation of OpenAeroStruct's drag to the converged mesh.

OpenAeroStruct takes the induced drag from the near-field forces, which on a discrete lattice
of a swept wing fall short of it by an error that shrinks only as the inverse of the panel
count: on the B738 wing its span efficiency is 7 % above the converged value at 4 x 12 panels
and still 2 % above at 16 x 48. Refining the mesh until the error is small is unaffordable
(OpenAeroStruct's partials are dense in Python), so the drag is extrapolated instead. With
:math:`h = 1/n` for meshes of one family (the same ratio of spanwise to chordwise panels), the
error is :math:`a h + b h^2 + O(h^3)`, and the three meshes of the family with half, three
quarters and all of the panels each way cancel its first two terms:

.. math:: C_D = 2\, C_D(n/2) - 9\, C_D(3n/4) + 8\, C_D(n)

(the Lagrange extrapolation to :math:`h = 0` through :math:`h = 2/n, 4/(3n), 1/n`). Measured at
CL 0.5 on the B738 wing, with the converged value extrapolated from 12 x 36 and 16 x 48: e is
+7.1 % (Mach 0) and +8.6 % (Mach 0.78) off it at 4 x 12, and +0.15 % and +0.05 % off it
extrapolated from 2 x 6, 3 x 9 and 4 x 12; within 0.35 % on four other wings (aspect ratio 7
to 12, sweep 0 to 35 deg, taper 0.15 to 1).

The drag at each flight point is this linear combination of the three meshes' polars at that
point's CL and Mach, so its derivatives are the same combination of the three meshes' exact
derivatives. Each mesh is solved and stored as it would be on its own (one nested problem per
mesh size, the workspace's store keyed by the mesh), so a model configured to one of the coarser
meshes finds it solved.
"""

from __future__ import annotations

__all__ = ["LEVELS", "MULTIPLE", "mesh_levels", "refusal"]

LEVELS: tuple[tuple[float, float], ...] = ((0.5, 2.0), (0.75, -9.0), (1.0, 8.0))
"""``(fraction of the panels each way, weight)`` of each mesh the extrapolated drag combines."""

MULTIPLE = 4
"""Panel counts must be multiples of this for every level's mesh to have whole panels."""


def mesh_levels(chordwise: int, spanwise: int, extrapolate: bool) -> tuple[tuple[float, int, int], ...]:
    """Return ``(weight, chordwise, spanwise)`` of each mesh the drag combines.

    One mesh of weight 1 when not extrapolating; else the three of :data:`LEVELS`. The caller
    has checked (:func:`refusal`) that the counts divide.
    """
    if not extrapolate:
        return ((1.0, chordwise, spanwise),)
    return tuple((weight, round(fraction * chordwise), round(fraction * spanwise)) for fraction, weight in LEVELS)


def refusal(chordwise: int, spanwise: int) -> str | None:
    """Return why ``chordwise x spanwise`` cannot be extrapolated, or None if it can."""
    if chordwise % MULTIPLE or spanwise % MULTIPLE:
        return (
            f"mesh_extrapolation needs chordwise_panels and spanwise_panels that are multiples of {MULTIPLE} "
            f"(it also solves the meshes with half and three quarters of the panels), got {chordwise} x "
            f"{spanwise}; choose such a mesh, or set mesh_extrapolation = false to fly this mesh alone"
        )
    return None
