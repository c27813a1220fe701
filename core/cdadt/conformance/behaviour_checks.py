"""Checks of a built model's behaviour: building, the workspace, shapes, points and repeatability."""

from __future__ import annotations

from typing import Any

import numpy as np

from cdadt.conformance.evaluation import (
    build,
    build_wing,
    coefficients_of,
    coefficients_problem,
    fail,
    gradients_problem,
    identity_keys,
    kept_state,
    observe,
)
from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import CD_FLOOR, NAME_SCALES, PanelWing, panel_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, FlightCondition, Planform, TrapezoidalPlanform

__all__ = [
    "POINTWISE_RTOL",
    "check_build",
    "check_coefficients_shape",
    "check_determinism",
    "check_drag_force",
    "check_gradient_keys",
    "check_points_independent",
    "check_workspace",
]

POINTWISE_RTOL = 1e-10
"""How closely answers that must agree in exact arithmetic must agree in floating point.

Used where two evaluations legitimately differ in rounding (a vectorised and a point-by-point
evaluation, a cached and a fresh solve). Bitwise repeatability is check ``determinism``'s.
"""

# A store of one of these types cannot be told apart from a model's own bookkeeping by type.
_BUILTIN_CONTAINERS = (dict, list, set, tuple, frozenset, object)


def _observe(
    built: AerodynamicLoads, model: type[AerodynamicLoads], condition: FlightCondition, planform: Planform
) -> dict[str, np.ndarray]:
    """Return the six coefficients and, when they are well formed, the gradients, by name."""
    coefficients = coefficients_of(built, condition, planform)
    return _observed(coefficients, built.drag_gradients(condition, planform), model, condition)


def _observed(
    coefficients: object, gradients: object, model: type[AerodynamicLoads], condition: FlightCondition
) -> dict[str, np.ndarray]:
    """Return what :func:`_observe` returns, from the results of the two calls."""
    problem = coefficients_problem(coefficients, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
    observed = {f"coefficient {name}": value for name, value in coefficients.as_dict().items()}  # type: ignore[attr-defined]
    if gradients_problem(gradients, model, condition) is None:
        observed.update({f"gradient {name}": np.asarray(value, dtype=float) for name, value in gradients.items()})  # type: ignore[attr-defined]
    return observed


def _absolute_tolerance(name: str, rtol: float) -> float:
    """Return the absolute slack for ``name``: ``rtol`` drag counts per unit of its smallest scale.

    Without it, a gradient that is zero up to rounding (1e-17) would have to agree in relative
    terms with another rounding of zero.
    """
    kind, _, quantity = name.partition(" ")
    return rtol * CD_FLOOR / (NAME_SCALES.get(quantity, 1.0) if kind == "gradient" else 1.0)


def _differences(expected: dict[str, np.ndarray], actual: dict[str, np.ndarray], rtol: float) -> list[str]:
    """Return a sentence for every quantity where ``actual`` is not ``expected`` (bitwise when ``rtol`` is 0)."""
    found = []
    for name in expected.keys() & actual.keys():
        a, b = expected[name], actual[name]
        if a.shape != b.shape:
            found.append(f"{name} has shape {b.shape} instead of {a.shape}")
        elif rtol == 0.0 and (a.dtype != b.dtype or a.tobytes() != b.tobytes()):
            found.append(f"{name} differs by up to {np.max(np.abs(a - b)):.3g}")
        elif rtol > 0.0 and not np.allclose(b, a, rtol=rtol, atol=_absolute_tolerance(name, rtol)):
            found.append(f"{name} differs by up to {np.max(np.abs(a - b)):.3g}")
    return sorted(found)


def _wings(model: type[AerodynamicLoads], count: int | None = None) -> list[PanelWing]:
    """Return the first ``count`` fixed panel wings inside the model's envelope; skip if none are."""
    wings = list(panel_wings(model))[:count]
    if not wings:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
    return wings


def check_build(model: type[AerodynamicLoads]) -> None:
    """``build`` works with ``workspace=None`` and with ``new_workspace()``, on every panel wing."""
    for wing in _wings(model):
        for label, workspace in (("workspace=None", None), ("new_workspace()", model.new_workspace())):
            built = build(model, wing.planform, workspace=workspace)
            if not isinstance(built, model):
                raise AssertionError(
                    f"build(..., {label}) on wing {wing.label} returned {type(built).__name__}, not an instance "
                    f"of {model.__qualname__} (the options in force live on the class)"
                )


def _held_stores(built: AerodynamicLoads, given: object) -> list[str]:
    """Return the attributes of ``built`` that hold a store which is not the one it was given.

    A store is recognised by name (an attribute whose name contains ``workspace``) or, when the
    workspace is an instance of the model's own class rather than a builtin container, by type.
    """
    attributes: dict[str, Any] = dict(getattr(built, "__dict__", {}))
    for klass in type(built).__mro__:
        for slot in getattr(klass, "__slots__", ()):
            if isinstance(slot, str) and not slot.startswith("__") and hasattr(built, slot):
                attributes.setdefault(slot, getattr(built, slot))
    by_type = type(given) not in _BUILTIN_CONTAINERS
    held = []
    for name, value in attributes.items():
        if value is None or value is given:
            continue
        if "workspace" in name.lower() or (by_type and type(value) is type(given)):
            held.append(f"{name} = {type(value).__name__} object at {id(value):#x}")
    return held


def check_workspace(model: type[AerodynamicLoads]) -> None:
    """Check the caller's workspace is fresh per study, handed back unchanged and safely reused.

    Observable meaning of "unchanged": ``new_workspace()`` returns a new object on every call
    (one shared between studies is module-level state under another name); the object keeps its
    type through every build and evaluation; a built model that keeps a store keeps the very
    object it was given (no ``workspace or {}`` substitute); the store keys nothing by an
    object's identity (``id(planform)``: an address is reused by the next wing once the first is
    freed); and answers from a store reused across builds of different wings, each a new object,
    equal the answers with ``workspace=None`` (no stale entry).
    """
    first, second = model.new_workspace(), model.new_workspace()
    if first is not None and first is second:
        raise AssertionError(
            "new_workspace() returned the same object twice: a store shared between studies is module-level state"
        )
    store_type = type(first)
    wings = _wings(model, 2)
    reference = {
        wing.label: _observe(build(model, wing.planform, workspace=None), model, wing.condition, wing.planform)
        for wing in wings
    }
    handed: list[object] = []  # kept alive, so that no two of them share an identity during the check
    for wing in (wings[0], wings[-1], wings[0]):
        # A new (equal) object each time, as a mission makes a new planform at every evaluation.
        planform = TrapezoidalPlanform(*wing.planform.key)
        condition = wing.condition.replace()
        handed.extend((planform, condition))
        built = build(model, planform, workspace=first)
        observed = _observe(built, model, condition, planform)
        if type(first) is not store_type:
            raise AssertionError(
                f"the workspace changed type from {store_type.__name__} to {type(first).__name__} during build"
            )
        if first is not None:
            held = _held_stores(built, first)
            if held:
                raise AssertionError(
                    "the model built with workspace W keeps a different store instead of W: "
                    + "; ".join(held)
                    + " (a falsy empty store replaced by `workspace or ...` is the usual cause)"
                )
        identities = {
            id(obj): "a planform" if isinstance(obj, TrapezoidalPlanform) else "a flight condition" for obj in handed
        }
        for root, place in kept_state(model, built, first):
            keyed = identity_keys(place, identities, root)
            if keyed:
                raise AssertionError(
                    f"the model keys entries by object identity: {'; '.join(keyed)} (on wing {wing.label}). "
                    "An address is reused by a new object once the old one is freed, so a different wing "
                    "can get a stale entry; key by the numbers instead (TrapezoidalPlanform.key)"
                )
        differences = _differences(reference[wing.label], observed, POINTWISE_RTOL)
        if differences:
            cause = (
                "a stale or wrongly keyed store entry"
                if first is not None
                else "the model has no workspace, so something else it keeps between builds"
            )
            fail(
                model,
                f"with a workspace reused across builds, wing {wing.label} gives other answers than with "
                f"workspace=None: {'; '.join(differences)} ({cause})",
            )


def check_coefficients_shape(model: type[AerodynamicLoads]) -> None:
    """``coefficients`` returns AeroCoefficients with as many points as the condition, for one and for many."""
    store = run_workspace(model)  # the run's one store, as a study has one: a lattice pays each wing once
    wing = _wings(model, 1)[0]
    built = build(model, wing.planform, workspace=store)
    condition = wing.condition
    for label, points in (("one point", condition[0]), ("many points", condition)):
        problem = coefficients_problem(built.coefficients(points, wing.planform), points)
        if problem:
            raise AssertionError(f"for {label}: {problem}")


def check_points_independent(model: type[AerodynamicLoads]) -> None:
    """Check a many-point evaluation equals the point-by-point ones (coefficients and gradients)."""
    store = model.new_workspace()  # one per check, as a study would: a lattice pays each wing once
    for wing in _wings(model, 2):
        condition = wing.condition
        built = build(model, wing.planform, workspace=store)
        together = _observe(built, model, condition, wing.planform)
        for index in range(len(condition)):
            alone = _observe(built, model, condition[index], wing.planform)
            picked = {name: values[index : index + 1] for name, values in together.items()}
            differences = _differences(alone, picked, POINTWISE_RTOL)
            if differences:
                fail(
                    model,
                    f"on wing {wing.label}, point {index} evaluated within the whole condition differs from "
                    f"the point alone: {'; '.join(differences)}",
                )


def check_drag_force(model: type[AerodynamicLoads]) -> None:
    """``drag`` equals CD * dynamic pressure * reference area at every point."""
    store = run_workspace(model)  # the run's one store, as a study has one: a lattice pays each wing once
    for wing in _wings(model):
        condition = wing.condition
        built = build(model, wing.planform, workspace=store)
        cd = coefficients_of(built, condition, wing.planform).CD
        expected = cd * condition.dynamic_pressure * wing.planform.area
        drag = np.asarray(built.drag(condition, wing.planform), dtype=float)
        if drag.shape != expected.shape or not np.allclose(drag, expected, rtol=1e-12, atol=0.0):
            fail(model, f"on wing {wing.label}, drag() returned {drag!r}; CD*q*S is {expected!r}")


def check_gradient_keys(model: type[AerodynamicLoads]) -> None:
    """``drag_gradients`` returns every required name, each finite with CL's shape, for one and many points."""
    store = run_workspace(model)  # the run's one store, as a study has one: a lattice pays each wing once
    for wing in _wings(model):
        condition = wing.condition
        built = build(model, wing.planform, workspace=store)
        problem = gradients_problem(built.drag_gradients(condition[0], wing.planform), model, condition[0])
        if problem:
            raise AssertionError(f"on wing {wing.label} at 1 point(s): {problem}")
        _, gradients = observe(model, wing, store)  # the whole condition: shared with the derivative checks
        problem = gradients_problem(gradients, model, condition)
        if problem:
            raise AssertionError(f"on wing {wing.label} at {len(condition)} point(s): {problem}")


def check_determinism(model: type[AerodynamicLoads]) -> None:
    """Check the same inputs give the same bits: again, and rebuilt with the same, a fresh and no store.

    Runs first among the behaviour checks: a model that is not a function of its inputs makes
    every check that compares numbers fail, so those skip, naming this check, when it fails.
    """
    store = run_workspace(model)  # still empty: the first evaluation of each wing is from a cold store
    for wing in _wings(model, 2):
        condition = wing.condition
        # The run's evaluation (observe), which the other checks read once this one has passed.
        expected = _observed(*observe(model, wing, store), model, condition)
        built = build_wing(model, wing, store)
        rebuilds = (
            ("a rebuild with the same workspace", built),
            ("the same model evaluated again", built),
            ("a rebuild with a fresh workspace", build_wing(model, wing, model.new_workspace())),
            ("a rebuild with workspace=None", build_wing(model, wing, None)),
        )
        for label, again in rebuilds:
            differences = _differences(expected, _observe(again, model, condition, wing.planform), 0.0)
            if differences:
                raise AssertionError(f"on wing {wing.label}, {label} changed the bits: {'; '.join(differences)}")
