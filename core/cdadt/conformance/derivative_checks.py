"""Checks of the derivatives: accuracy against finite differences, and the truth of the sparsity.

Both use the panel's fixed and random wings (:func:`~cdadt.conformance.panel.envelope_wings`),
each at all its flight points, and one workspace for the whole check, so a lattice model pays
each geometry once and every point rides in one vectorised condition; the unperturbed
evaluation of each wing is shared with the other checks of the run
(:func:`~cdadt.conformance.evaluation.observe`).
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
    error_beyond_spread,
    finite_difference,
    input_value,
    negligible,
    reference_magnitude,
    relative_error,
)
from cdadt.conformance.evaluation import coefficients_problem, fail, gradients_problem, observe
from cdadt.conformance.outcomes import CheckSkipped, ConformanceWarning, Measurement
from cdadt.conformance.panel import CHECKED_NAMES, PanelWing, envelope_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, FlightCondition

__all__ = [
    "GradientError",
    "base_evaluation",
    "check_gradient_accuracy",
    "check_sparsity",
    "gradient_errors",
    "unit_hint",
]

DEGREES_PER_RADIAN = 180.0 / np.pi


@dataclass(frozen=True)
class GradientError:
    """How far one gradient of a model is from central finite differences over a set of points.

    Attributes
    ----------
    name : str
        The gradient name.
    error : float
        At each point the error at that point's best step beyond the differences' own spread
        there (:func:`~cdadt.conformance.differences.error_beyond_spread`); the worst of those
        over the points.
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


def base_evaluation(
    model: type[AerodynamicLoads], wing: PanelWing, workspace: object = None
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Return CD and the gradients on ``wing`` (remembered for the run); skip when they are malformed."""
    coefficients, gradients = observe(model, wing, workspace)
    problem = coefficients_problem(coefficients, wing.condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
    problem = gradients_problem(gradients, model, wing.condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check gradient_keys)")
    cd = np.array(coefficients.CD, dtype=float)  # type: ignore[union-attr]
    return cd, {name: np.asarray(value, dtype=float) for name, value in gradients.items()}  # type: ignore[union-attr]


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
        The model; one workspace serves every evaluation (the run's, for a checked model).
    wings : iterable of PanelWing, optional
        Where to evaluate. Default: the panel's fixed and random wings inside the model's envelope.
    condition : FlightCondition, optional
        The flight points for every wing (whose zero-lift drag must then be one value). Default:
        each wing's own.
    steps : sequence of float
        Relative steps (see :func:`~cdadt.conformance.differences.finite_difference`).

    Returns
    -------
    dict of str to GradientError
        One entry per name of ``DRAG_DEPENDS_ON`` the checks differentiate, in their order.
    """
    declared = [name for name in CHECKED_NAMES if name in model.DRAG_DEPENDS_ON]
    workspace = run_workspace(model)
    worst: dict[str, GradientError] = {}
    worst_by_step: dict[str, np.ndarray] = {}
    for wing in envelope_wings(model) if wings is None else wings:
        if condition is not None:
            if np.ndim(wing.zero_lift_drag) != 0:
                raise ValueError(f"wing {wing.label} has a zero-lift drag per point: give no other condition")
            wing = replace(wing, condition=condition)
        cd, gradients = base_evaluation(model, wing, workspace)
        points = wing.condition
        for name in declared:
            reference = reference_magnitude(name, input_value(name, wing), len(points))
            estimates = np.array([finite_difference(model, wing, name, step, cd, workspace) for step in steps])
            errors = np.array([relative_error(gradients[name], estimate, reference) for estimate in estimates])
            worst_by_step[name] = np.maximum(worst_by_step.get(name, 0.0), errors.max(axis=1))
            best_step = np.argmin(errors, axis=0)
            best = error_beyond_spread(gradients[name], estimates, best_step, reference)
            index = int(np.argmax(best))
            if name not in worst or best[index] > worst[name].error:
                worst[name] = GradientError(
                    name=name,
                    error=float(best[index]),
                    where=_where(wing, points, index),
                    analytic=float(gradients[name][index]),
                    estimate=float(estimates[best_step[index], index]),
                    step=float(steps[best_step[index]]),
                    by_step=(),
                )
    return {name: replace(found, by_step=tuple(map(float, worst_by_step[name]))) for name, found in worst.items()}


def unit_hint(analytic: float, estimate: float) -> str:
    """Return a hint when ``analytic`` is off from ``estimate`` by a factor of 57.3 or 1/57.3, else ``""``."""
    if analytic == 0.0 or estimate == 0.0:
        return ""
    ratio = abs(analytic / estimate)
    for factor, shown in ((DEGREES_PER_RADIAN, "57.3"), (1.0 / DEGREES_PER_RADIAN, "1/57.3")):
        if abs(ratio / factor - 1.0) < 0.02:
            return f" — a factor of {shown}: per radian instead of per degree?"
    return ""


def check_gradient_accuracy(model: type[AerodynamicLoads]) -> Measurement:
    """Every declared gradient agrees with central finite differences at its best step (see GRADIENT_RTOL).

    Agreement is judged beyond the differences' own spread at that step
    (:func:`~cdadt.conformance.differences.error_beyond_spread`): rounding the model amplifies
    limits what a difference resolves, while a wrong derivative disagrees whatever the step.
    """
    errors = gradient_errors(model)
    if not errors:
        if any(name in model.DRAG_DEPENDS_ON for name in CHECKED_NAMES):
            raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
        return Measurement(0.0, GRADIENT_RTOL, "no declared gradient to compare")
    wrong = [
        f"d CD/d {name} is off by {found.error:.2g} at {found.where}: analytic {found.analytic:.6g}, "
        f"finite difference {found.estimate:.6g} (best relative step {found.step:g})"
        f"{unit_hint(found.analytic, found.estimate)}"
        for name, found in errors.items()
        if found.error > GRADIENT_RTOL
    ]
    if wrong:
        fail(model, f"{'; '.join(wrong)} (tolerance {GRADIENT_RTOL:g})")
    worst = max(errors.values(), key=lambda found: found.error)
    each = ", ".join(f"{name} {found.error:.1e}" for name, found in errors.items())
    return Measurement(worst.error, GRADIENT_RTOL, f"d CD/d {worst.name} at {worst.where}; by name: {each}")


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
    workspace = run_workspace(model)
    for wing in envelope_wings(model):
        condition = wing.condition
        cd, gradients = base_evaluation(model, wing, workspace)

        def effect(name: str, cd=cd, wing=wing) -> np.ndarray:
            return finite_difference(model, wing, name, EFFECT_STEP, cd, workspace)

        for name in undeclared:
            if name in problems:
                continue
            reference = reference_magnitude(name, input_value(name, wing), len(condition))
            if name in gradients and np.any(gradients[name] != 0.0):
                index = int(np.flatnonzero(gradients[name] != 0.0)[0])
                problems[name] = (
                    f"drag_gradients()[{name!r}] is {gradients[name][index]:.6g} at {_where(wing, condition, index)}, "
                    "but DRAG_DEPENDS_ON does not declare it (an undeclared name must be exactly zero)"
                )
                continue
            moved = ~negligible(effect(name), reference, cd)
            if moved.any():
                index = int(np.flatnonzero(moved)[0])
                problems[name] = (
                    f"CD moves with {name} at {_where(wing, condition, index)}, but DRAG_DEPENDS_ON does not "
                    f"declare it{' and drag_gradients() returns no derivative for it' if name not in gradients else ''}"
                )
        for name in sorted(maybe_unused):
            reference = reference_magnitude(name, input_value(name, wing), len(condition))
            unused = negligible(gradients[name], reference, cd)
            if not np.all(unused) or not np.all(negligible(effect(name), reference, cd)):
                maybe_unused.discard(name)
    if problems:
        fail(model, "under-declared: " + "; ".join(problems[name] for name in CHECKED_NAMES if name in problems))
    if maybe_unused:
        unused = [name for name in CHECKED_NAMES if name in maybe_unused]
        warnings.warn(
            ConformanceWarning(
                f"over-declared: DRAG_DEPENDS_ON names {unused}, but neither the gradient nor a finite difference "
                "shows any effect at any panel point; the adapter declares partials that are always zero"
            ),
            stacklevel=2,
        )
