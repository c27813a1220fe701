"""What a study returns: a :class:`StudyResult`, built in one place from a solved problem.

:meth:`StudyResult.from_problem` reads every number of :data:`cdadt.schema.RESULTS`, the
per-phase profile of :data:`cdadt.schema.PROFILE` and where the mission left the model's
envelope; a study's run and an optimization's optimum both go through it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.solve.diagnosis import Diagnosis
from cdadt.adapter.trim.report import tail_lift_profile, trim_summary
from cdadt.cases import PHASES
from cdadt.models import AerodynamicLoads
from cdadt.models.envelope import outside_envelope
from cdadt.schema import LOADS_INPUTS, PROFILE, RESULT_KEYS, RESULTS

__all__ = ["StageReport", "StudyResult", "envelope_warnings", "mission_profile"]


@dataclass(frozen=True)
class StageReport:
    """How one solve of a study's start went."""

    description: str
    converged: bool
    wall_time_s: float
    message: str | None = None
    diagnosis: Diagnosis | None = None


@dataclass(frozen=True)
class StudyResult:
    """The sizing result of a study.

    Attributes
    ----------
    model : str
        The ``model_name`` flown.
    mtow_kg, oew_kg : float
        Maximum takeoff and operating empty weight. This and the four below are the last
        iterate's when ``converged`` is false: not results.
    block_fuel_kg : float
        Fuel from brake release to the end of the descent.
    total_fuel_kg : float
        Fuel including reserves and loiter (what the MTOW closure carries).
    tofl_m : float
        Balanced field length.
    converged : bool
        Whether the final solve converged.
    wall_time_s : float
        Setup and all solves.
    message : str or None
        Why it did not converge, if it did not (the diagnosis's one-line message).
    stages : tuple of StageReport
        One per solve, of every start strategy tried, in order.
    profile : Mapping[str, Mapping[str, numpy.ndarray]]
        Per flight phase: ``range_nmi``, ``altitude_ft``, ``mach``, ``CL`` and ``drag_N``; in a
        trimmed mission also ``CL_tail``, the tail's lift coefficient on its own area.
    envelope_warnings : tuple of str
        One sentence per quantity for which the flown mission left the model's stated
        :attr:`~cdadt.models.AerodynamicLoads.ENVELOPE` (the wing, or CL, Mach or altitude at
        some node). Empty when it stayed inside, or the model states none.
    diagnosis : Diagnosis or None
        Why the final solve failed and what to change (:func:`~cdadt.adapter.solve.diagnosis.diagnose`).
    start : str or None
        The name of the start strategy whose solves converged
        (:mod:`~cdadt.adapter.solve.continuation`); ``None`` when none did, or the result is not
        a study's run (an optimum).
    trim : Mapping[str, object] or None
        A trimmed mission's stability and trim numbers
        (:func:`~cdadt.adapter.trim.report.trim_summary`); ``None`` when flown untrimmed.
    """

    model: str
    mtow_kg: float
    oew_kg: float
    block_fuel_kg: float
    total_fuel_kg: float
    tofl_m: float
    converged: bool
    wall_time_s: float
    message: str | None = None
    stages: tuple[StageReport, ...] = ()
    profile: Mapping[str, Mapping[str, np.ndarray]] = field(default_factory=dict, repr=False)
    envelope_warnings: tuple[str, ...] = ()
    diagnosis: Diagnosis | None = None
    start: str | None = None
    trim: Mapping[str, Any] | None = None

    RESULT_KEYS = RESULT_KEYS
    """The numbers that are results only when the mission converged."""

    SUMMARY_KEYS = (
        "model",
        *RESULT_KEYS,
        "converged",
        "wall_time_s",
        "message",
        "diagnosis",
    )

    @classmethod
    def from_problem(
        cls,
        problem: om.Problem,
        model: type[AerodynamicLoads],
        *,
        wall_time_s: float,
        stages: Sequence[StageReport] = (),
        start: str | None = None,
    ) -> StudyResult:
        """Return the result ``problem`` holds, flown with ``model``.

        It converged when its last stage did (a result without stages, an optimum the driver
        reached, converged); an unconverged one carries that stage's diagnosis and message.
        """
        final = stages[-1] if stages else None
        converged = final is None or final.converged
        diagnosis = None if final is None else final.diagnosis
        message = None
        if not converged:
            message = f"the mission did not converge: {diagnosis.message if diagnosis else final.message}"
        return cls(
            model=model.model_name,
            **{key: _scalar(problem, entry.variable, entry.units) for key, entry in RESULTS.items()},
            converged=converged,
            wall_time_s=wall_time_s,
            message=message,
            stages=tuple(stages),
            diagnosis=diagnosis,
            profile=_profile(problem),
            envelope_warnings=tuple(envelope_warnings(model, problem)),
            start=start if converged else None,
            trim=trim_summary(problem, converged),
        )

    def as_dict(self) -> dict[str, Any]:
        """Return the summary ``cdadt run --json`` prints: exactly :attr:`SUMMARY_KEYS`, and ``trim`` when trimmed.

        An unconverged mission's numbers are not results: they are ``None`` here, and
        ``message`` and ``diagnosis`` (a :meth:`Diagnosis.as_dict`) say why. The attributes keep
        the last iterate for inspection.
        """
        summary = {key: getattr(self, key) for key in self.SUMMARY_KEYS}
        if not self.converged:
            summary.update(dict.fromkeys(self.RESULT_KEYS))
        summary["diagnosis"] = None if self.diagnosis is None else self.diagnosis.as_dict()
        if self.trim is not None:
            summary["trim"] = dict(self.trim)
        return summary


def _scalar(problem: om.Problem, name: str, units: str | None) -> float:
    return float(problem.get_val(name, units=units).item())


def _profile(problem: om.Problem) -> Mapping[str, Mapping[str, np.ndarray]]:
    """Return :func:`mission_profile`, with each phase's ``CL_tail`` when the mission is trimmed."""
    profile = mission_profile(problem)
    tail = tail_lift_profile(problem)
    if tail is None:
        return profile
    return MappingProxyType(
        {phase: MappingProxyType({**values, "CL_tail": tail[phase]}) for phase, values in profile.items()}
    )


def mission_profile(problem: om.Problem) -> Mapping[str, Mapping[str, np.ndarray]]:
    """Return the per-phase profile of ``problem``'s mission: each of :data:`cdadt.schema.PROFILE`."""
    return MappingProxyType(
        {
            phase: MappingProxyType(
                {
                    key: np.array(problem.get_val(f"mission.{phase}.{entry.variable}", units=entry.units))
                    for key, entry in PROFILE.items()
                }
            )
            for phase in PHASES
        }
    )


def envelope_warnings(model: type[AerodynamicLoads], problem: om.Problem) -> list[str]:
    """Return where the mission in ``problem`` left ``model``'s ENVELOPE, one sentence per quantity.

    An envelope bounds loads inputs by their models-API names, in the units of
    :data:`cdadt.schema.LOADS_INPUTS`: the wing's once, the flight condition's at every node.
    """
    envelope = dict(getattr(model, "ENVELOPE", {}) or {})
    if not envelope:
        return []
    values: dict[str, np.ndarray] = {}
    # The wing's quantities first, then the flight condition's: the order the warnings are said in.
    ordered = sorted(LOADS_INPUTS.values(), key=lambda entry: entry.per_node)
    for entry in (entry for entry in ordered if entry.name in envelope):
        name = entry.name
        if entry.per_node:
            values[name] = np.concatenate(
                [
                    np.atleast_1d(problem.get_val(f"mission.{phase}.{entry.variable}", units=entry.units))
                    for phase in PHASES
                ]
            )
        else:
            values[name] = np.atleast_1d(problem.get_val(entry.variable, units=entry.units))
    return outside_envelope(envelope, values)
