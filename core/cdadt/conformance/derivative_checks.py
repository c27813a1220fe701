"""Checks of the derivatives: accuracy against finite differences, and the truth of the sparsity.

Both use the panel's five wings at four flight points and one workspace for the whole check,
so a lattice model pays each geometry once and every point rides in one vectorised condition.
The error measure and the tolerance are :mod:`cdadt.conformance.differences`'.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from cdadt.conformance.differences import (
    EFFECT_STEP,
    GRADIENT_RTOL,
    RELATIVE_STEPS,
    finite_difference,
    input_value,
    negligible,
    reference_magnitude,
    relative_error,
)
from cdadt.conformance.evaluation import build, coefficients_of, gradients_of
from cdadt.conformance.outcomes import ConformanceWarning
from cdadt.conformance.panel import CHECKED_NAMES, PanelWing, panel_condition, panel_wings
from cdadt.models import AerodynamicLoads, FlightCondition

__all__ = ["GradientError", "check_gradient_accuracy", "check_sparsity", "gradient_errors"]


@dataclass(frozen=True)
class GradientError:
    """How far one gradient of a model is from central finite differences over a set of points.

    Attributes
    ----------
    name : str
        The gradient name.
    error : float
        At each point the error at that point's best step; the worst of those over the points.
    where : str
        The point with that worst error, as messages name it.
    analytic, estimate, step : float
        At that point: the analytic derivative, the finite difference and its relative step.
    by_step : tuple of float
        For each step of the study, the worst error over the points at that step.
    """

    name: str
    error: float
    where: str
    analytic: float
    estimate: float
    step: float
    by_step: tuple[float, ...]


def _where(wing: PanelWing, condition: FlightCondition, index: int) -> str:
    return (
        f"wing {wing.label}, point {index} (CL {condition.CL[index]:g}, Mach {condition.mach[index]:g}, "
        f"altitude {condition.altitude[index]:g} m)"
    )


def _base(model: type[AerodynamicLoads], wing: PanelWing, condition: FlightCondition, workspace: object):
    built = build(model, wing.planform, workspace=workspace)
    cd = np.array(coefficients_of(built, condition, wing.planform).CD, dtype=float)
    return cd, gradients_of(built, model, condition, wing.planform)


def gradient_errors(
    model: type[AerodynamicLoads],
    wings: Iterable[PanelWing] | None = None,
    condition: FlightCondition | None = None,
    steps: Sequence[float] = RELATIVE_STEPS,
) -> dict[str, GradientError]:
    """Return the error of every declared gradient against finite differences, over a step study.

    Parameters
    ----------
    model : type[AerodynamicLoads]
        The model; one workspace from its ``new_workspace()`` serves every evaluation.
    wings, condition : optional
        Where to evaluate. Default: the panel's wings and flight points.
    steps : sequence of float
        Relative steps (see :func:`~cdadt.conformance.differences.finite_difference`).

    Returns
    -------
    dict of str to GradientError
        One entry per name of ``DRAG_DEPENDS_ON`` the checks differentiate, in their order.
    """
    declared = [name for name in CHECKED_NAMES if name in model.DRAG_DEPENDS_ON]
    workspace = model.new_workspace()
    condition = panel_condition() if condition is None else condition
    worst: dict[str, GradientError] = {}
    worst_by_step: dict[str, np.ndarray] = {}
    for wing in panel_wings() if wings is None else wings:
        cd, gradients = _base(model, wing, condition, workspace)
        for name in declared:
            reference = reference_magnitude(name, input_value(name, wing.planform, condition), len(condition))
            estimates = np.array(
                [finite_difference(model, wing.planform, condition, name, step, cd, workspace) for step in steps]
            )
            errors = np.array([relative_error(gradients[name], estimate, reference) for estimate in estimates])
            worst_by_step[name] = np.maximum(worst_by_step.get(name, 0.0), errors.max(axis=1))
            best_step = np.argmin(errors, axis=0)
            best = errors[best_step, np.arange(len(condition))]
            index = int(np.argmax(best))
            if name not in worst or best[index] > worst[name].error:
                worst[name] = GradientError(
                    name=name,
                    error=float(best[index]),
                    where=_where(wing, condition, index),
                    analytic=float(gradients[name][index]),
                    estimate=float(estimates[best_step[index], index]),
                    step=float(steps[best_step[index]]),
                    by_step=(),
                )
    return {name: replace(found, by_step=tuple(map(float, worst_by_step[name]))) for name, found in worst.items()}


def check_gradient_accuracy(model: type[AerodynamicLoads]) -> None:
    """Every declared gradient agrees with central finite differences at its best step (see GRADIENT_RTOL)."""
    wrong = [
        f"d CD/d {name} is off by {found.error:.2g} at {found.where}: analytic {found.analytic:.6g}, "
        f"finite difference {found.estimate:.6g} (best relative step {found.step:g})"
        for name, found in gradient_errors(model).items()
        if found.error > GRADIENT_RTOL
    ]
    if wrong:
        raise AssertionError(f"{'; '.join(wrong)} (tolerance {GRADIENT_RTOL:g})")


def check_sparsity(model: type[AerodynamicLoads]) -> None:
    """Undeclared names have exactly-zero gradients and no effect; a declared name that never acts warns.

    Under-declaring (a drag that moves with an input ``DRAG_DEPENDS_ON`` omits, Mach and altitude
    included) fails: the adapter would declare no partial and the optimizer would never see the
    dependence. Over-declaring (a declared input whose gradient and finite-difference effect are
    zero at every panel point) is only a warning: it costs partials, not correctness.
    """
    declared = tuple(model.DRAG_DEPENDS_ON)
    undeclared = [name for name in CHECKED_NAMES if name not in declared]
    maybe_unused = {name for name in CHECKED_NAMES if name in declared}
    problems: dict[str, str] = {}
    workspace = model.new_workspace()
    condition = panel_condition()
    for wing in panel_wings():
        cd, gradients = _base(model, wing, condition, workspace)

        def effect(name: str, cd=cd, wing=wing) -> np.ndarray:
            return finite_difference(model, wing.planform, condition, name, EFFECT_STEP, cd, workspace)

        for name in undeclared:
            if name in problems:
                continue
            reference = reference_magnitude(name, input_value(name, wing.planform, condition), len(condition))
            if name in gradients and np.any(gradients[name] != 0.0):
                index = int(np.flatnonzero(gradients[name] != 0.0)[0])
                problems[name] = (
                    f"drag_gradients()[{name!r}] is {gradients[name][index]:.6g} at {_where(wing, condition, index)}, "
                    "but DRAG_DEPENDS_ON does not declare it (an undeclared name must be exactly zero)"
                )
                continue
            moved = ~negligible(effect(name), reference)
            if moved.any():
                index = int(np.flatnonzero(moved)[0])
                problems[name] = (
                    f"CD moves with {name} at {_where(wing, condition, index)}, but DRAG_DEPENDS_ON does not "
                    f"declare it{' and drag_gradients() returns no derivative for it' if name not in gradients else ''}"
                )
        for name in sorted(maybe_unused):
            reference = reference_magnitude(name, input_value(name, wing.planform, condition), len(condition))
            if not np.all(negligible(gradients[name], reference)) or not np.all(negligible(effect(name), reference)):
                maybe_unused.discard(name)
    if problems:
        raise AssertionError(
            "under-declared: " + "; ".join(problems[name] for name in CHECKED_NAMES if name in problems)
        )
    if maybe_unused:
        unused = [name for name in CHECKED_NAMES if name in maybe_unused]
        warnings.warn(
            ConformanceWarning(
                f"over-declared: DRAG_DEPENDS_ON names {unused}, but neither the gradient nor a finite difference "
                "shows any effect at any panel point; the adapter declares partials that are always zero"
            ),
            stacklevel=2,
        )
