"""What a trimmed mission reports: the ``trim`` block of ``cdadt run`` and its tail-lift profile.

Read from the :class:`~cdadt.adapter.trim.TrimmedLoadsComp` of every flight phase
(:data:`cdadt.cases.PHASES`; the takeoff roll, on the ground, is not a trimmed flight point):

``static_margin``
    The smallest static margin at any node, in mean aerodynamic chords, at the aft CG.
``neutral_point_mac``
    The neutral point at that node, in mean aerodynamic chords aft of the chord's leading edge.
``cg_mac``
    The CG the mission is flown at (the forward one of a range), the same measure.
``cg_range_mac``
    ``[forward, aft]``: the CG the mission is flown at, and the one the static margin is taken at
    (the same CG twice without a range).
``tail_CL``
    ``[min, max]`` of the tail's lift coefficient (on its own area) over the flight phases.
``trim_drag_counts``
    The trim drag at the middle node of the cruise, in counts (1 count = 1e-4 of CD on the
    wing's reference area): the trimmed drag coefficient less the model's at the flight CL.
``static_margin_by_phase``
    Each flight phase's smallest static margin, by phase.
``trimmed``
    ``True``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.trim import INPUT_NAMES, TRIM_INPUTS, untrimmed_drag_coefficient
from cdadt.cases import PHASES
from cdadt.schema import DYNAMIC_PRESSURE, WING_AREA

__all__ = ["TRIM_KEYS", "is_trimmed", "tail_lift_profile", "trim_summary"]

TRIM_KEYS = (
    "static_margin",
    "neutral_point_mac",
    "cg_mac",
    "cg_range_mac",
    "tail_CL",
    "trim_drag_counts",
    "static_margin_by_phase",
    "trimmed",
)
"""The keys of the ``trim`` block, in the order they are reported."""

COUNT = 1e-4
"""One drag count, in drag coefficient."""

_LOADS = "mission.{phase}.acmodel.aero_loads.{name}"


def is_trimmed(problem: om.Problem) -> bool:
    """Return whether ``problem``'s mission is flown trimmed (its analysis was given a ``[trim]`` section)."""
    options = problem.model.options
    return "trim" in options and options["trim"] is not None


def _per_phase(problem: om.Problem, name: str) -> dict[str, np.ndarray]:
    return {phase: np.array(problem.get_val(_LOADS.format(phase=phase, name=name))) for phase in PHASES}


def tail_lift_profile(problem: om.Problem) -> dict[str, np.ndarray] | None:
    """Return the tail's lift coefficient at every node of each flight phase, or ``None`` untrimmed."""
    if not is_trimmed(problem):
        return None
    return _per_phase(problem, "CL_tail")


def trim_summary(problem: om.Problem, converged: bool = True) -> Mapping[str, Any] | None:
    """Return the ``trim`` block of ``problem``'s result (:data:`TRIM_KEYS`), or ``None`` untrimmed.

    An unconverged mission's numbers are not results: they are ``None``, ``trimmed`` still true.
    """
    if not is_trimmed(problem):
        return None
    if not converged:
        return {**dict.fromkeys(TRIM_KEYS), "trimmed": True}
    by_phase = _per_phase(problem, "static_margin")
    margin = np.concatenate(list(by_phase.values()))
    point = np.concatenate(list(_per_phase(problem, "neutral_point").values()))
    tail = np.concatenate(list(_per_phase(problem, "CL_tail").values()))
    cruise = _cruise_trim_drag(problem)
    weakest = int(np.argmin(margin))
    forward = float(np.asarray(problem.get_val(TRIM_INPUTS["cg"][0])).item())
    return {
        "static_margin": float(margin[weakest]),
        "neutral_point_mac": float(point[weakest]),
        "cg_mac": forward,
        "cg_range_mac": [forward, forward + float(np.asarray(problem.get_val(TRIM_INPUTS["cg_travel"][0])).item())],
        "tail_CL": [float(tail.min()), float(tail.max())],
        "trim_drag_counts": float(cruise / COUNT),
        "static_margin_by_phase": {phase: float(np.min(values)) for phase, values in by_phase.items()},
        "trimmed": True,
    }


def _cruise_trim_drag(problem: om.Problem) -> float:
    """Return the trim drag coefficient at the cruise's middle node: trimmed less untrimmed, on S_ref."""
    values = {name: np.array(problem.get_val(_LOADS.format(phase="cruise", name=name))) for name in INPUT_NAMES}
    trimmed = np.array(problem.get_val(_LOADS.format(phase="cruise", name="drag"), units="N")) / (
        values[DYNAMIC_PRESSURE] * values[WING_AREA].item()
    )
    untrimmed = untrimmed_drag_coefficient(values, problem.model.options["loads_model"], problem.model.workspace)
    middle = len(trimmed) // 2
    return float(trimmed[middle] - untrimmed[middle])
