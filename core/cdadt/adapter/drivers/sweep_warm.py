"""Warm starts of a sweep: a point started from the converged state of its nearest finished neighbour.

Every rank keeps the converged state (:func:`~cdadt.adapter.solve.continuation.capture_state`)
of each point it has flown in this run. The next point starts from the nearest of them
(:class:`~cdadt.adapter.solve.continuation.FromSolution`: the point's mission solved once from
that state, on the problem of the last point converged, which saves a setup and the engine
surrogate's training) and falls back to the cold start's strategies, on fresh problems, when that
solve does not converge or raises. "Nearest" is in the band-normalized metric: each swept input
divided by its band's width (``upper - lower``, or the span of its ``values``), Euclidean; a tie
(to 1e-12) goes to the point first in the plan. A point's start is therefore a function of the
plan and of which points its rank has flown before it in this run, never of timing.

Warm and cold results agree to the Newton tolerance, not bit for bit: a resume, or another
split over MPI ranks, may start a point from another neighbour (or cold), and its numbers then
differ in the last digits the solver's tolerance leaves free (well below 1e-8 relative).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import openmdao.api as om

from cdadt.adapter.solve.continuation import MissionState
from cdadt.cases.sweep import SweepBand

__all__ = ["COLD", "Neighbour", "WarmStarts", "band_widths", "fallback_label", "start_label"]

COLD = "cold"
"""The start a point records when the cold start's strategies flew it."""

_TIE = 1e-12
"""Distances closer than this (in band widths) are a tie, which the plan's order breaks."""


def start_label(point: int) -> str:
    """Return what a point records when it started from ``point``'s converged state."""
    return f"from point {point}"


def fallback_label(point: int, why: str) -> str:
    """Return what a point records when the start from ``point`` failed and the cold path flew it."""
    return f"{COLD} ({start_label(point)} {why})"


def band_widths(bands: Sequence[SweepBand]) -> tuple[float, ...]:
    """Return each band's width in its units: ``upper - lower`` or the span of its ``values`` (1 if none)."""
    widths = []
    for band in bands:
        if band.values is not None:
            width = max(band.values) - min(band.values)
        else:
            width = float(band.upper) - float(band.lower)  # type: ignore[arg-type]
        widths.append(width if width > 0.0 and math.isfinite(width) else 1.0)
    return tuple(widths)


@dataclass(frozen=True)
class Neighbour:
    """A finished point a new one starts from: its index in the design and its converged state."""

    point: int
    state: MissionState


class WarmStarts:
    """The converged states one rank has flown in this run, and the nearest one to a new point.

    Parameters
    ----------
    bands : sequence of SweepBand
        The sweep's bands: the design vector's components and their widths.

    Notes
    -----
    Each state is every output of the point's problem (about 1 600 numbers at 3 nodes per
    phase, 5 100 at 11): some 40 kB a point at 11 nodes, kept for the rank's whole share.
    """

    def __init__(self, bands: Sequence[SweepBand]) -> None:
        self._names = tuple(band.name for band in bands)
        self._widths = np.array(band_widths(bands))
        self._flown: dict[int, tuple[np.ndarray, MissionState]] = {}
        self.problem: tuple[om.Problem, object] | None = None
        """The problem (and its workspace) of the last point converged, which the next warm start re-solves."""

    def __len__(self) -> int:
        return len(self._flown)

    def _scaled(self, inputs: Mapping[str, float]) -> np.ndarray:
        return np.array([float(inputs[name]) for name in self._names]) / self._widths

    def nearest(self, inputs: Mapping[str, float]) -> Neighbour | None:
        """Return the flown point nearest ``inputs`` (ties to the first in the plan), or ``None`` if none."""
        if not self._flown:
            return None
        here = self._scaled(inputs)

        def distance(point: int) -> tuple[float, int]:
            gap = float(np.linalg.norm(self._flown[point][0] - here))
            return round(gap / _TIE) * _TIE, point

        point = min(self._flown, key=distance)
        return Neighbour(point, self._flown[point][1])

    def add(
        self,
        point: int,
        inputs: Mapping[str, float],
        state: MissionState,
        problem: tuple[om.Problem, object] | None = None,
    ) -> None:
        """Keep the converged ``state`` of ``point`` (flown at ``inputs``), and its problem, for the points after it."""
        self._flown[point] = (self._scaled(inputs), state)
        self.problem = problem
