r"""Checks of the pitching moment: its declaration, its gradients' keys, accuracy and sparsity, its points.

They judge a model that declares :attr:`~cdadt.models.AerodynamicLoads.MOMENT_DEPENDS_ON` as the
derivative checks judge its drag, on the same panel (the fixed and random wings, the random ones
at Mach numbers between any model's samples) and with the same step study, against the moment's
own floor:

.. math:: \varepsilon = \frac{|g - d|}{\max\left(|g|,\ |d|,\ C_{m,\text{floor}} / x_\text{ref}\right)}

with :data:`CM_FLOOR` in place of a drag count. A model that declares no moment gradients is
valid: every check but ``moment_depends_on`` skips it, saying so.

The derivatives of the moment slope (``moment_slope_gradients``, optional beyond the moment
gradients) are judged against differences of the slope itself taken by central differences of
Cm in CL, with :data:`SLOPE_FLOOR` (an aerodynamic centre's shift) as the floor; a model without
them is skipped, saying so.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from cdadt.conformance.behaviour_checks import POINTWISE_RTOL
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
from cdadt.conformance.evaluation import (
    build,
    build_wing,
    coefficients_of,
    coefficients_problem,
    fail,
    gradient_values_problem,
    observe,
    observe_moments,
)
from cdadt.conformance.outcomes import CheckSkipped, Measurement
from cdadt.conformance.panel import CHECKED_NAMES, NAME_SCALES, PanelWing, envelope_wings, panel_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, FlightCondition, Planform, contract
from cdadt.models.contract import moment_slope_problem

__all__ = [
    "CM_FLOOR",
    "SLOPE_FLOOR",
    "check_moment_depends_on",
    "check_moment_gradient_accuracy",
    "check_moment_gradient_keys",
    "check_moment_points_independent",
    "check_moment_slope_gradients",
    "check_moment_sparsity",
    "moment_difference",
    "moment_gradients_problem",
]

CM_FLOOR = 1e-4
"""The smallest change in Cm the checks treat as meaningful.

On the B738 wing it is the moment a tail lift coefficient of about 2.5e-5 balances: far below
anything trim or a static margin can resolve, and far above a solver's rounding.
"""


SLOPE_FLOOR = 1e-4
"""The smallest change in the moment slope dCm/dCL the slope check treats as meaningful.

It moves the aerodynamic centre by 1e-4 of the mean aerodynamic chord: the accuracy a neutral
point is verified to, and far below a static margin's resolution.
"""

SLOPE_STEPS = (1e-3, 1e-4)
"""Relative steps of the slope check's outer difference (the inner one, in CL, is :data:`LIFT_STEP`).

Two, not the drag's three: each outer point rebuilds the wing twice, and a lattice solves it.
"""

LIFT_STEP = 1e-4
"""Relative step of the central difference in CL that gives the slope at one wing."""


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


def moment_gradients_problem(
    result: object, model: type[AerodynamicLoads], condition: FlightCondition, method: str = "moment_gradients"
) -> str | None:
    """Say what is wrong with what ``moment_gradients()`` (or ``method``, with the same names) returned, if anything."""
    if not isinstance(result, Mapping):
        return f"{method}() returned {type(result).__name__}, not a dict"
    declared = tuple(model.MOMENT_DEPENDS_ON)
    missing = [name for name in declared if name not in result]
    if missing:
        return f"{method}() has no {', '.join(map(repr, missing))}, which MOMENT_DEPENDS_ON declares"
    extra = sorted(str(name) for name in result if name not in declared)
    if extra:
        return f"{method}() returns {extra}, which MOMENT_DEPENDS_ON does not declare"
    return gradient_values_problem(method, result, condition)


def _moment_gradients_of(
    built: AerodynamicLoads, model: type[AerodynamicLoads], condition: FlightCondition, planform: Planform
) -> dict[str, np.ndarray]:
    """Return ``built.moment_gradients(...)`` as float arrays; skip when keys, shapes or values are wrong."""
    return _well_formed(built.moment_gradients(condition, planform), model, condition)


def _well_formed(result: object, model: type[AerodynamicLoads], condition: FlightCondition) -> dict[str, np.ndarray]:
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


def _where(wing: PanelWing, condition: FlightCondition, index: int) -> str:
    return (
        f"wing {wing.label}, point {index} (CL {condition.CL[index]:g}, Mach {condition.mach[index]:g}, "
        f"altitude {condition.altitude[index]:g} m)"
    )


def _base(model: type[AerodynamicLoads], wing: PanelWing, workspace: object) -> tuple[np.ndarray, dict]:
    """Return Cm and the moment gradients on ``wing``, as the run remembers them (shared with the drag's checks)."""
    coefficients, _ = observe(model, wing, workspace)
    problem = coefficients_problem(coefficients, wing.condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
    cm = np.array(coefficients.Cm, dtype=float)  # type: ignore[union-attr]
    return cm, _well_formed(observe_moments(model, wing, workspace), model, wing.condition)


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


_Worst = dict[str, tuple[float, str, float, float, float]]
# name -> (error beyond the differences' spread, where, analytic, estimate, best relative step)


def _judge(
    worst: _Worst,
    name: str,
    wing: PanelWing,
    analytic: np.ndarray,
    estimates: np.ndarray,
    steps: tuple[float, ...],
    floor: float,
) -> None:
    """Record in ``worst`` the worst point of ``wing`` for ``name``: the best step's error beyond the spread."""
    reference = reference_magnitude(name, input_value(name, wing), len(wing.condition))
    errors = np.array([relative_error(analytic, estimate, reference, floor) for estimate in estimates])
    best_step = np.argmin(errors, axis=0)
    best = error_beyond_spread(analytic, estimates, best_step, reference, floor)
    index = int(np.argmax(best))
    if name not in worst or best[index] > worst[name][0]:
        worst[name] = (
            float(best[index]),
            _where(wing, wing.condition, index),
            float(analytic[index]),
            float(estimates[best_step[index], index]),
            float(steps[best_step[index]]),
        )


def _verdict(
    model: type[AerodynamicLoads], wings: list[PanelWing], workspace: object, worst: _Worst, what: str
) -> Measurement:
    """Fail naming every name beyond the tolerance, or return the worst error as the measurement."""
    wrong = [
        f"{what} {name} is off by {error:.2g} at {where}: analytic {analytic:.6g}, finite difference "
        f"{estimate:.6g} (best relative step {step:g})"
        for name, (error, where, analytic, estimate, step) in worst.items()
        if error > GRADIENT_RTOL
    ]
    if wrong:
        _fail(model, wings, workspace, f"{'; '.join(wrong)} (tolerance {GRADIENT_RTOL:g})")
    name, (error, where, *_) = max(worst.items(), key=lambda item: item[1][0])
    each = ", ".join(f"{other} {found[0]:.1e}" for other, found in worst.items())
    return Measurement(error, GRADIENT_RTOL, f"{what} {name} at {where}; by name: {each}")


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
    workspace = run_workspace(model)  # the run's one store: each wing's solves serve every check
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
    workspace = run_workspace(model)  # the run's one store: each wing's solves serve every check
    worst: _Worst = {}
    for wing in _panel(model, list(envelope_wings(model))):
        cm, gradients = _base(model, wing, workspace)
        for name in declared:
            estimates = np.array([moment_difference(model, wing, name, step, cm, workspace) for step in RELATIVE_STEPS])
            _judge(worst, name, wing, gradients[name], estimates, RELATIVE_STEPS, CM_FLOOR)
    return _verdict(model, list(envelope_wings(model)), workspace, worst, "d Cm/d")


def _lift_slope_of_moment(built: AerodynamicLoads, wing: PanelWing) -> np.ndarray:
    """Return dCm/dCL at every point of ``wing`` by a central difference of Cm in CL (values only)."""
    condition = wing.condition
    step = LIFT_STEP * np.maximum(np.abs(condition.CL), NAME_SCALES["CL"])
    above, below = condition.CL + step, condition.CL - step
    moments = [
        np.array(coefficients_of(built, condition.replace(CL=lift), wing.planform).Cm, dtype=float)
        for lift in (above, below)
    ]
    return (moments[0] - moments[1]) / (above - below)


def check_moment_slope_gradients(model: type[AerodynamicLoads]) -> Measurement:
    """``moment_slope_gradients``, where offered, returns the declared names and differentiates dCm/dCL.

    Each d(dCm/dCL)/d(name) is compared with a difference of the slope, itself a central
    difference of Cm in CL at each outer point, at the better of :data:`SLOPE_STEPS`, beyond the
    differences' own spread, on the first wings of the panel the envelope admits.
    """
    declared = _declared(model)
    refused = moment_slope_problem(model)
    if refused is not None:
        raise CheckSkipped(f"{refused}: a valid model, which a static-margin constraint refuses")
    checked = [name for name in CHECKED_NAMES if name in declared]
    workspace = run_workspace(model)  # the run's one store: each wing's solves serve every check
    worst: _Worst = {}
    wings = _panel(model, list(envelope_wings(model)))[:2]
    for wing in wings:
        built = build_wing(model, wing, workspace)
        slope = _lift_slope_of_moment(built, wing)
        result = built.moment_slope_gradients(wing.condition, wing.planform)
        problem = moment_gradients_problem(result, model, wing.condition, method="moment_slope_gradients")
        if problem:
            raise AssertionError(f"on wing {wing.label}: {problem}")
        gradients = {name: np.asarray(value, dtype=float) for name, value in result.items()}
        for name in checked:
            estimates = np.array(
                [
                    finite_difference(model, wing, name, step, slope, workspace, quantity=_lift_slope_of_moment)
                    for step in SLOPE_STEPS
                ]
            )
            _judge(worst, name, wing, gradients[name], estimates, SLOPE_STEPS, SLOPE_FLOOR)
    return _verdict(model, wings, workspace, worst, "d(dCm/dCL)/d")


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
    workspace = run_workspace(model)  # the run's one store: each wing's solves serve every check
    for wing in _panel(model, list(envelope_wings(model))):
        condition = wing.condition
        built = build_wing(model, wing, workspace)
        cm = np.array(coefficients_of(built, condition, wing.planform).Cm, dtype=float)
        for name in undeclared:
            if name in problems:
                continue
            reference = reference_magnitude(name, input_value(name, wing), len(condition))
            effect = moment_difference(model, wing, name, EFFECT_STEP, cm, workspace)
            moved = ~negligible(effect, reference, cm, CM_FLOOR)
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
    workspace = run_workspace(model)  # the run's one store: each wing's solves serve every check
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
