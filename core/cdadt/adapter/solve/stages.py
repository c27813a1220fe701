"""The staged start: the mission profiles a case is flown through, and setting them on a problem.

The Newton solver does not converge the full B738 mission from a cold start; OpenConcept's
B738_sizing example first solves a short, low mission, then the intended one with a gentle
descent, then the intended descent. :func:`convergence_stages` are those three solves for a
case's profile, :func:`set_stage` sets one on a problem and :func:`set_takeoff_guesses` the
cold start's takeoff speeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import openmdao.api as om

from cdadt.cases import PHASES, MissionProfile

__all__ = ["Stage", "convergence_stages", "set_stage", "set_takeoff_guesses"]


@dataclass(frozen=True)
class Stage:
    """One solve of the staged start: the mission values that differ from stage to stage."""

    description: str
    cruise_altitude_ft: float
    reserve_altitude_ft: float
    range_nmi: float
    reserve_range_nmi: float
    descent_vertical_speed_ft_min: tuple[float, float]


# The gentle mission B738_sizing converges first; a case never flies it longer or higher than its own.
_WARM_UP = Stage("warm-up", 5000.0, 1000.0, 500.0, 100.0, (-800.0, -800.0))


def convergence_stages(mission: MissionProfile) -> tuple[Stage, ...]:
    """Return the three solves that reach ``mission``: warm-up, gentle descent, the profile itself.

    The Newton solver does not converge the full B738 mission from a cold start; OpenConcept's
    example first solves a short, low mission, then the intended one with a gentle descent, then
    the intended descent. These are the same three solves, with the warm-up capped at the case's
    own altitudes and ranges.
    """
    descent = mission.phases["descent"].vertical_speed_ft_min
    warm_up = Stage(
        description=_WARM_UP.description,
        cruise_altitude_ft=min(_WARM_UP.cruise_altitude_ft, mission.cruise_altitude_ft),
        reserve_altitude_ft=min(_WARM_UP.reserve_altitude_ft, mission.reserve_altitude_ft),
        range_nmi=min(_WARM_UP.range_nmi, mission.range_nmi),
        reserve_range_nmi=min(_WARM_UP.reserve_range_nmi, mission.reserve_range_nmi),
        descent_vertical_speed_ft_min=_WARM_UP.descent_vertical_speed_ft_min,
    )
    target = {
        "cruise_altitude_ft": mission.cruise_altitude_ft,
        "reserve_altitude_ft": mission.reserve_altitude_ft,
        "range_nmi": mission.range_nmi,
        "reserve_range_nmi": mission.reserve_range_nmi,
    }
    return (
        warm_up,
        Stage("full mission, gentle descent", **target, descent_vertical_speed_ft_min=(-800.0, -800.0)),
        Stage("full mission", **target, descent_vertical_speed_ft_min=descent),
    )


def set_stage(problem: om.Problem, mission: MissionProfile, stage: Stage) -> None:
    """Set every mission input of ``problem`` for one stage of flying ``mission``."""
    nn = mission.num_nodes
    for phase in PHASES:
        profile = mission.phases[phase]
        vertical_speed = stage.descent_vertical_speed_ft_min if phase == "descent" else profile.vertical_speed_ft_min
        problem.set_val(f"mission.{phase}.fltcond|vs", np.linspace(*vertical_speed, nn), units="ft/min")
        problem.set_val(f"mission.{phase}.fltcond|Ueas", np.linspace(*profile.eas_kn, nn), units="kn")
    problem.set_val("mission.cruise|h0", stage.cruise_altitude_ft, units="ft")
    problem.set_val("mission.reserve|h0", stage.reserve_altitude_ft, units="ft")
    problem.set_val("mission.mission_range", stage.range_nmi, units="nmi")
    problem.set_val("mission.reserve_range", stage.reserve_range_nmi, units="nmi")
    problem.set_val("mission.loiter|h0", mission.loiter_altitude_ft, units="ft")
    problem.set_val("mission.loiter_duration", mission.loiter_duration_min, units="min")


def set_takeoff_guesses(problem: om.Problem, mission: MissionProfile) -> None:
    """Set the starting speeds of the takeoff ground rolls, which the solver then moves."""
    guess = np.full(mission.num_nodes, mission.takeoff_speed_guess_kn)
    for phase in ("v0v1", "v1vr", "v1v0"):
        problem.set_val(f"mission.{phase}.fltcond|Utrue", guess, units="kn")
