"""The panel of a case: the model as the case configures it, where the case's converged mission flies it.

``cdadt check [MODEL] --case FILE`` and ``parametrize_with_checks(..., case=FILE)`` fly the
case's mission once (:class:`cdadt.adapter.Study`) and check the model the study resolved (the
case's options, its buildup parts) on the wings it flew: the case's wing at every node of every
phase, takeoff phases included, each phase a panel wing with the mission's own zero-lift drag
and span efficiency, and the case's wing at each corner of its ``[optimize]`` design and
``[sweep]`` bands over every node. These wings replace the default panel
(:data:`~cdadt.conformance.panel.PANEL_ATTRIBUTE`); :func:`flown_gradient_errors` is what
``cdadt run --check`` reports after its mission.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cdadt.conformance.panel import PanelWing

if TYPE_CHECKING:
    from cdadt.cases import Case
    from cdadt.conformance.derivative_checks import GradientError
    from cdadt.models import AerodynamicLoads

__all__ = [
    "CaseNotFlownError",
    "FlownPanel",
    "case_model_name",
    "flown_gradient_errors",
    "flown_wings",
    "fly_case",
    "load_check_case",
]

Progress = Callable[[str], None]


class CaseNotFlownError(RuntimeError):
    """The case's mission did not converge, so it flew no conditions to check at."""


@dataclass(frozen=True)
class FlownPanel:
    """A case flown for the checks: the configured model and the wings it flew.

    Attributes
    ----------
    source : str
        The case file.
    model : type[AerodynamicLoads]
        The model as the case configures it.
    wings : tuple of PanelWing
        One per phase (the case's wing at that phase's nodes), then one per band corner.
    """

    source: str
    model: type[AerodynamicLoads]
    wings: tuple[PanelWing, ...]


def load_check_case(path: str | Path | None, model: str | None = None, options: Sequence[str] = ()) -> Case:
    """Read the case the checks fly: ``path`` with its model replaced by ``model`` and ``options`` set.

    ``options`` are ``NAME=VALUE`` texts (TOML values), set as ``model.NAME`` (the base's
    options, as ``--set model.NAME=VALUE`` does).
    """
    from cdadt.cases import load_case

    return load_case(path, model=model, settings=[f"model.{option}" for option in options])


def case_model_name(case: Case) -> str:
    """Return the ``model_name`` the case flies: its base and increments joined by ``+``."""
    return "+".join(name for name, _ in case.model.parts)


def flown_wings(
    flown: Any, corners: Sequence[tuple[str, Any]] = (), label: str = "the case's"
) -> tuple[PanelWing, ...]:
    """Return the panel of a flown mission (:class:`cdadt.adapter.FlownConditions`) and its band corners."""
    planform = flown.planform
    wing = (
        f"{label} wing (S {planform.area:.4g} m^2, AR {planform.aspect_ratio:.4g}, sweep {planform.sweep:.4g} deg, "
        f"taper {planform.taper:.4g})"
    )
    wings = [
        PanelWing(
            f"{wing} in phase {phase.name}", planform, phase.condition, flown.span_efficiency, phase.zero_lift_drag
        )
        for phase in flown.phases
    ]
    condition, cd0 = flown.every_node()
    wings += [
        PanelWing(f"{corner_label} at every flown node", corner, condition, flown.span_efficiency, cd0)
        for corner_label, corner in corners
    ]
    return tuple(wings)


def fly_case(case: Case, progress: Progress | None = None, model: type[AerodynamicLoads] | None = None) -> FlownPanel:
    """Fly ``case``'s mission and return its :class:`FlownPanel`.

    ``model``, when given, is flown instead of the model the case names (a class that need not be
    installed, as ``parametrize_with_checks`` hands it).

    Raises
    ------
    CaseNotFlownError
        If the mission does not converge (its diagnosis says why).
    """
    from cdadt.adapter import Study, flown_conditions, wing_corners

    say = progress or (lambda line: None)
    study = Study(case, progress=say)
    if model is not None:
        study.model = model
    say(f"flying the case's mission ({case.source}) for the flown conditions")
    result = study.run()
    if not result.converged:
        raise CaseNotFlownError(f"{case.source}: {result.message}; the checks need a converged mission's conditions")
    assert study.problem is not None
    flown = flown_conditions(study.problem)
    corners = wing_corners(case, flown.planform)
    return FlownPanel(case.source, study.model, flown_wings(flown, corners))


def flown_gradient_errors(model: type[AerodynamicLoads], flown: Any) -> dict[str, GradientError]:
    """Return every declared gradient's worst error against finite differences at a flown mission's nodes.

    ``flown`` is the :class:`cdadt.adapter.FlownConditions` of a run study; no band corners.
    """
    from cdadt.conformance.derivative_checks import gradient_errors
    from cdadt.conformance.subject import checked_model

    wings = flown_wings(flown)
    return gradient_errors(checked_model(model, wings), wings=wings)
