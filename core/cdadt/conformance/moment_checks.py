r"""Checks of the pitching moment: its declaration, its gradients' keys, accuracy and sparsity, its points.

They judge a model that declares :attr:`~cdadt.models.AerodynamicLoads.MOMENT_DEPENDS_ON` as the
derivative checks judge its drag, on the same panel (the fixed and random wings, the random ones
at Mach numbers between any model's samples) and with the same step study, against the moment's
own floor:

.. math:: \varepsilon = \frac{|g - d|}{\max\left(|g|,\ |d|,\ C_{m,\text{floor}} / x_\text{ref}\right)}

with :data:`CM_FLOOR` in place of a drag count. A model that declares no moment gradients is
valid: every check but ``moment_depends_on`` skips it, saying so.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cdadt.conformance.behaviour_checks import POINTWISE_RTOL
from cdadt.conformance.differences import (
    EFFECT_STEP,
    GRADIENT_RTOL,
    RELATIVE_STEPS,
    finite_difference,
    input_value,
    reference_magnitude,
)
from cdadt.conformance.evaluation import build, build_wing, coefficients_of, fail, gradient_values_problem
from cdadt.conformance.outcomes import CheckSkipped, Measurement
from cdadt.conformance.panel import CHECKED_NAMES, NAME_SCALES, PanelWing, envelope_wings, panel_wings
from cdadt.models import AerodynamicLoads, FlightCondition, Planform, contract

__all__ = [
    "CM_FLOOR",
    "check_moment_depends_on",
    "check_moment_gradient_accuracy",
    "check_moment_gradient_keys",
    "check_moment_points_independent",
    "check_moment_sparsity",
    "moment_difference",
    "moment_gradients_problem",
]

CM_FLOOR = 1e-4
"""The smallest change in Cm the checks treat as meaningful.

On the B738 wing it is the moment a tail lift coefficient of about 2.5e-5 balances: far below
anything trim or a static margin can resolve, and far above a solver's rounding.
"""


def _declared(model: type[AerodynamicLoads]) -> tuple[str, ...]:
    """Return the model's moment names, or skip: none declared, or declared wrongly (another check's)."""
    problem = contract.moment_depends_on_problem(model)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check moment_depends_on)")
    declared = tuple(getattr(model, "MOMENT_DEPENDS_ON", ()))
    if not declared:
        raise CheckSkipped(
            "the model offers no pitching-moment gradients (MOMENT_DEPENDS_ON is empty): a valid model, "
            "which a case that asks for trim refuses"
        )
    return declared


def moment_gradients_problem(result: object, model: type[AerodynamicLoads], condition: FlightCondition) -> str | None:
    """Say what is wrong with what ``moment_gradients()`` returned, if anything."""
    if not isinstance(result, Mapping):
        return f"moment_gradients() returned {type(result).__name__}, not a dict"
    declared = tuple(model.MOMENT_DEPENDS_ON)
    missing = [name for name in declared if name not in result]
    if missing:
        return f"moment_gradients() has no {', '.join(map(repr, missing))}, which MOMENT_DEPENDS_ON declares"
    extra = sorted(str(name) for name in result if name not in declared)
    if extra:
        return f"moment_gradients() returns {extra}, which MOMENT_DEPENDS_ON does not declare"
    return gradient_values_problem("moment_gradients", result, condition)


def _moment_gradients_of(
    built: AerodynamicLoads, model: type[AerodynamicLoads], condition: FlightCondition, planform: Planform
) -> dict[str, np.ndarray]:
    """Return ``built.moment_gradients(...)`` as float arrays; skip when keys, shapes or values are wrong."""
    result = built.moment_gradients(condition, planform)
    problem = moment_gradients_problem(result, model, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check moment_gradient_keys)")
    return {name: np.asarray(value, dtype=float) for name, value in result.items()}


def moment_difference(
    model: type[AerodynamicLoads],
    wing: PanelWing,
    name: str,
    relative_step: float,
    base_cm: np.ndarray,
    workspace: object = None,
) -> np.ndarray:
    """Return dCm/d``name`` at every point of ``wing`` by a second-order finite difference.

    The scheme of :func:`~cdadt.conformance.differences.finite_difference`, applied to Cm.
    """
    return finite_difference(model, wing, name, relative_step, base_cm, workspace, coefficient="Cm")


def _error(analytic: np.ndarray, estimate: np.ndarray, reference: np.ndarray) -> np.ndarray:
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(estimate)), CM_FLOOR / reference)
    return np.abs(analytic - estimate) / scale


def _beyond_uncertainty(
    analytic: np.ndarray, estimates: np.ndarray, best_step: np.ndarray, reference: np.ndarray
) -> np.ndarray:
    """Per point, the error at the best step less the differences' spread there, relative as :func:`_error`."""
    columns = np.arange(estimates.shape[1])
    best = estimates[best_step, columns]
    spread = np.full(best.shape, np.inf)
    for neighbour in (best_step - 1, best_step + 1):
        inside = (neighbour >= 0) & (neighbour < estimates.shape[0])
        moved = np.abs(estimates[np.clip(neighbour, 0, estimates.shape[0] - 1), columns] - best)
        spread = np.where(inside, np.minimum(spread, moved), spread)
    spread = np.where(np.isfinite(spread), spread, 0.0)
    scale = np.maximum(np.maximum(np.abs(analytic), np.abs(best)), CM_FLOOR / reference)
    return np.maximum(np.abs(analytic - best) - spread, 0.0) / scale


def _negligible(derivative: np.ndarray, reference: np.ndarray, moment: np.ndarray) -> np.ndarray:
    # Changing the input by its own magnitude moves Cm by less than 1e-5 of Cm itself (or of the
    # floor): a lattice's moment at CL 2.2 carries rounding of that relative size.
    return np.abs(derivative) * reference <= GRADIENT_RTOL * np.maximum(CM_FLOOR, np.abs(moment))


def _where(wing: PanelWing, condition: FlightCondition, index: int) -> str:
    return (
        f"wing {wing.label}, point {index} (CL {condition.CL[index]:g}, Mach {condition.mach[index]:g}, "
        f"altitude {condition.altitude[index]:g} m)"
    )


def _base(model: type[AerodynamicLoads], wing: PanelWing, workspace: object) -> tuple[np.ndarray, dict]:
    built = build_wing(model, wing, workspace)
    cm = np.array(coefficients_of(built, wing.condition, wing.planform).Cm, dtype=float)
    return cm, _moment_gradients_of(built, model, wing.condition, wing.planform)


def _fail(model: type[AerodynamicLoads], wings: list[PanelWing], workspace: object, message: str) -> None:
    """Fail with ``message``, unless Cm is noise on a wing (check reported_coefficients owns that)."""
    for wing in wings:
        first, second = (
            np.array(coefficients_of(build_wing(model, wing, workspace), wing.condition, wing.planform).Cm).tobytes()
            for _ in range(2)
        )
        if first != second:
            raise CheckSkipped(
                f"not judged: Cm on wing {wing.label} is other bits for the same inputs, which check "
                f"reported_coefficients reports; this check would have said: {message}"
            )
    fail(model, message)


def _panel(model: type[AerodynamicLoads], wings: list[PanelWing]) -> list[PanelWing]:
    if not wings:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
    return wings


def check_moment_depends_on(model: type[AerodynamicLoads]) -> None:
    """``MOMENT_DEPENDS_ON`` is a tuple of distinct names of the drag's, and naming any needs ``moment_gradients``."""
    problem = contract.moment_depends_on_problem(model)
    if problem:
        raise AssertionError(problem)


def check_moment_gradient_keys(model: type[AerodynamicLoads]) -> None:
    """``moment_gradients`` returns exactly the declared names, each finite and of CL's shape, on two panel wings."""
    _declared(model)
    workspace = model.new_workspace()
    for wing in _panel(model, list(panel_wings(model))[:2]):
        built = build_wing(model, wing, workspace)
        coefficients_of(built, wing.condition, wing.planform)
        problem = moment_gradients_problem(built.moment_gradients(wing.condition, wing.planform), model, wing.condition)
        if problem:
            raise AssertionError(f"on wing {wing.label}: {problem}")


def check_moment_gradient_accuracy(model: type[AerodynamicLoads]) -> Measurement:
    """Every declared moment gradient agrees with central finite differences of Cm at its best step.

    Agreement is judged beyond the differences' own uncertainty: how far the estimate at the
    best step moves to the nearer of its neighbouring steps. A moment assembled from several
    solves (an extrapolation over meshes, say) carries their rounding, amplified by the
    combination's weights, into differences of a small derivative; a wrong derivative leaves
    converged differences that disagree with it whatever the step.
    """
    declared = [name for name in CHECKED_NAMES if name in _declared(model)]
    workspace = model.new_workspace()
    worst: dict[str, tuple[float, str, float, float, float]] = {}
    for wing in _panel(model, list(envelope_wings(model))):
        cm, gradients = _base(model, wing, workspace)
        points = wing.condition
        for name in declared:
            reference = reference_magnitude(name, input_value(name, wing), len(points))
            estimates = np.array([moment_difference(model, wing, name, step, cm, workspace) for step in RELATIVE_STEPS])
            errors = np.array([_error(gradients[name], estimate, reference) for estimate in estimates])
            best_step = np.argmin(errors, axis=0)
            best = _beyond_uncertainty(gradients[name], estimates, best_step, reference)
            index = int(np.argmax(best))
            if name not in worst or best[index] > worst[name][0]:
                worst[name] = (
                    float(best[index]),
                    _where(wing, points, index),
                    float(gradients[name][index]),
                    float(estimates[best_step[index], index]),
                    float(RELATIVE_STEPS[best_step[index]]),
                )
    wrong = [
        f"d Cm/d {name} is off by {error:.2g} at {where}: analytic {analytic:.6g}, finite difference "
        f"{estimate:.6g} (best relative step {step:g})"
        for name, (error, where, analytic, estimate, step) in worst.items()
        if error > GRADIENT_RTOL
    ]
    if wrong:
        _fail(model, list(envelope_wings(model)), workspace, f"{'; '.join(wrong)} (tolerance {GRADIENT_RTOL:g})")
    name, (error, where, *_) = max(worst.items(), key=lambda item: item[1][0])
    each = ", ".join(f"{other} {found[0]:.1e}" for other, found in worst.items())
    return Measurement(error, GRADIENT_RTOL, f"d Cm/d {name} at {where}; by name: {each}")


def check_moment_sparsity(model: type[AerodynamicLoads]) -> None:
    """Cm does not move with any name ``MOMENT_DEPENDS_ON`` leaves out (Mach and altitude included).

    Under-declaring fails: the adapter would declare no partial of the moment and a trimmed
    mission's gradient would miss the dependence. Over-declaring is not reported: a moment's
    dependence often vanishes at particular option values (an aerodynamic centre at the quarter
    chord makes dCm/dCL zero) without leaving the equation.
    """
    declared = _declared(model)
    undeclared = [name for name in CHECKED_NAMES if name not in declared]
    problems: dict[str, str] = {}
    workspace = model.new_workspace()
    for wing in _panel(model, list(envelope_wings(model))):
        condition = wing.condition
        built = build_wing(model, wing, workspace)
        cm = np.array(coefficients_of(built, condition, wing.planform).Cm, dtype=float)
        for name in undeclared:
            if name in problems:
                continue
            reference = reference_magnitude(name, input_value(name, wing), len(condition))
            effect = moment_difference(model, wing, name, EFFECT_STEP, cm, workspace)
            moved = ~_negligible(effect, reference, cm)
            if moved.any():
                index = int(np.flatnonzero(moved)[0])
                problems[name] = (
                    f"Cm moves with {name} at {_where(wing, condition, index)} (by {effect[index]:.3g} per unit), "
                    "but MOMENT_DEPENDS_ON does not declare it"
                )
    if problems:
        found = "; ".join(problems[name] for name in CHECKED_NAMES if name in problems)
        _fail(model, list(envelope_wings(model)), workspace, f"under-declared: {found}")


def check_moment_points_independent(model: type[AerodynamicLoads]) -> None:
    """Cm and its gradients at a point do not depend on the other points evaluated with it."""
    _declared(model)
    workspace = model.new_workspace()
    for wing in _panel(model, list(panel_wings(model))[:2]):
        built = build(model, wing.planform, workspace=workspace)  # one CD0 for every point, as alone
        together = np.array(coefficients_of(built, wing.condition, wing.planform).Cm, dtype=float)
        gradients = _moment_gradients_of(built, model, wing.condition, wing.planform)
        for index in range(len(wing.condition)):
            alone = wing.condition[index]
            cm = np.array(coefficients_of(built, alone, wing.planform).Cm, dtype=float)
            single = _moment_gradients_of(built, model, alone, wing.planform)
            found = {"Cm": (together[index], cm[0], CM_FLOOR)}
            found.update(
                {
                    f"d Cm/d {name}": (gradients[name][index], single[name][0], CM_FLOOR / NAME_SCALES[name])
                    for name in gradients
                }
            )
            for what, (within, by_itself, floor) in found.items():
                if not np.isclose(by_itself, within, rtol=POINTWISE_RTOL, atol=POINTWISE_RTOL * floor):
                    fail(
                        model,
                        f"{what} at point {index} evaluated within the whole condition is {within:.17g}, "
                        f"but {by_itself:.17g} evaluated alone (wing {wing.label})",
                    )
