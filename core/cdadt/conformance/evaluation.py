"""Calling a model the way every check does, and refusing to judge what another check owns.

Each check judges one contract. When a model breaks a contract a different check owns (it
returns the wrong number of points, say), the helpers here raise :class:`CheckSkipped` naming
that check, so one mistake is reported once and by the check it belongs to.
"""

from __future__ import annotations

import types
from collections import deque
from collections.abc import Callable, Mapping
from typing import Any, NoReturn

import numpy as np

from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import PANEL_SPAN_EFFICIENCY, PANEL_ZERO_LIFT_DRAG, PanelWing, panel_wings
from cdadt.conformance.subject import run_state
from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, Planform, TrapezoidalPlanform, contract

__all__ = [
    "build",
    "build_wing",
    "coefficients_of",
    "coefficients_on",
    "coefficients_problem",
    "fail",
    "gradient_values_problem",
    "gradients_of",
    "gradients_problem",
    "identity_keyed_store",
    "identity_keys",
    "kept_state",
    "nondeterminism",
    "observe",
    "observe_moments",
    "required_gradient_names",
    "single_precision",
    "unreliable",
]


def build(
    model: type[AerodynamicLoads],
    planform: Planform,
    *,
    span_efficiency: float = PANEL_SPAN_EFFICIENCY,
    zero_lift_drag: object = PANEL_ZERO_LIFT_DRAG,
    workspace: object = None,
) -> AerodynamicLoads:
    """Build ``model`` on ``planform`` with the panel's span efficiency and zero-lift drag."""
    return model.build(
        planform=planform, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag, workspace=workspace
    )


def build_wing(model: type[AerodynamicLoads], wing: PanelWing, workspace: object = None) -> AerodynamicLoads:
    """Build ``model`` on ``wing`` with the wing's own span efficiency and zero-lift drag."""
    return build(
        model,
        wing.planform,
        span_efficiency=wing.span_efficiency,
        zero_lift_drag=wing.zero_lift_drag,
        workspace=workspace,
    )


def _memo_key(wing: PanelWing) -> tuple:
    cd0 = np.asarray(wing.zero_lift_drag, dtype=float)
    condition = tuple(np.asarray(v).tobytes() for v in wing.condition.as_dict().values())
    return (wing.planform.key, float(wing.span_efficiency), cd0.shape, cd0.tobytes(), condition)


def _declares_moments(model: type[AerodynamicLoads]) -> bool:
    return bool(getattr(model, "MOMENT_DEPENDS_ON", ())) and contract.moment_depends_on_problem(model) is None


def _remembered(model: type[AerodynamicLoads], key: tuple, evaluate: Callable[[], Any]) -> Any:
    """Return the run's memo entry ``key`` of a checked model, from ``evaluate()`` the first time.

    A plain model (no run) is evaluated every time.
    """
    state = run_state(model)
    if state is None:
        return evaluate()
    if key not in state.memo:
        state.memo[key] = evaluate()
    return state.memo[key]


def observe(model: type[AerodynamicLoads], wing: PanelWing, workspace: object = None) -> tuple[object, object]:
    """Return what ``coefficients`` and ``drag_gradients`` return on ``wing``, built with its arguments.

    Remembered for the rest of the run (in the checked model's
    :class:`~cdadt.conformance.subject.RunState`) by the exact numbers evaluated, so the checks
    that only read a wing's drag and gradients share one evaluation: for a lattice, one
    derivative solve per panel wing per run. Sound because the model is a function of its
    inputs, which check ``determinism`` establishes first (and the checks that compare numbers
    skip when it does not hold). The checks about *how* a model evaluates (the workspace, the
    order, the points) call it themselves.

    A model that declares moment gradients is asked for them too, before the drag's, and they
    are remembered for :func:`observe_moments`: a model that solves both together (an adjoint
    with the moment among its functions) then answers the drag's from the same solve.
    """
    key = _memo_key(wing)

    def evaluate() -> tuple[object, object]:
        built = build_wing(model, wing, workspace)
        coefficients = built.coefficients(wing.condition, wing.planform)
        if run_state(model) is not None and _declares_moments(model):
            _remembered(model, ("moments", key), lambda: _moment_outcome(built, wing))
        gradients = built.drag_gradients(wing.condition, wing.planform)
        if isinstance(gradients, Mapping):  # a copy: the model may reuse (and change) what it returned
            gradients = {name: np.array(value, copy=True) for name, value in gradients.items()}
        return coefficients, gradients

    return _remembered(model, key, evaluate)


def _moment_outcome(built: AerodynamicLoads, wing: PanelWing) -> tuple[object, BaseException | None]:
    """Return what ``moment_gradients`` returns on ``wing`` (copied), or the exception it raised."""
    try:
        result = built.moment_gradients(wing.condition, wing.planform)
    except Exception as exc:  # the moment checks re-raise it; the drag's checks are not its judges
        return None, exc
    if isinstance(result, Mapping):
        result = {name: np.array(value, copy=True) for name, value in result.items()}
    return result, None


def observe_moments(model: type[AerodynamicLoads], wing: PanelWing, workspace: object = None) -> object:
    """Return what ``moment_gradients`` returns on ``wing``, remembered for the run as :func:`observe`'s.

    Raises whatever the model raised, each time it is asked.
    """
    key = ("moments", _memo_key(wing))
    result, raised = _remembered(model, key, lambda: _moment_outcome(build_wing(model, wing, workspace), wing))
    if raised is not None:
        raise raised
    return result


def coefficients_on(model: type[AerodynamicLoads], wing: PanelWing, workspace: object = None) -> AeroCoefficients:
    """Return ``coefficients`` of ``model`` built on ``wing`` (skip when malformed), remembered for the run.

    The finite differences of the drag and of the moment step the same inputs by the same steps:
    remembered by the exact numbers evaluated (as :func:`observe`'s), each perturbed wing is
    evaluated once per run and both checks read their coefficient from it.
    """

    def evaluate() -> AeroCoefficients:
        return coefficients_of(build_wing(model, wing, workspace), wing.condition, wing.planform)

    return _remembered(model, ("coefficients", _memo_key(wing)), evaluate)


def coefficients_problem(result: object, condition: FlightCondition) -> str | None:
    """Say what is wrong with what ``coefficients()`` returned for ``condition``, if anything."""
    if not isinstance(result, AeroCoefficients):
        return f"coefficients() returned {type(result).__name__}, not AeroCoefficients"
    if len(result) != len(condition):
        return f"coefficients() returned {len(result)} points for a condition of {len(condition)}"
    return None


def coefficients_of(built: AerodynamicLoads, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
    """Return ``built.coefficients(condition, planform)``; skip when its type or length is wrong."""
    result = built.coefficients(condition, planform)
    problem = coefficients_problem(result, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
    return result


def required_gradient_names(model: type[AerodynamicLoads]) -> tuple[str, ...]:
    """Return the keys ``drag_gradients`` must return: the seven, plus each optional name declared."""
    declared = tuple(getattr(model, "DRAG_DEPENDS_ON", ()))
    optional = tuple(n for n in AerodynamicLoads.OPTIONAL_GRADIENT_NAMES if n in declared)
    return AerodynamicLoads.GRADIENT_NAMES + optional


def gradients_problem(result: object, model: type[AerodynamicLoads], condition: FlightCondition) -> str | None:
    """Say what is wrong with what ``drag_gradients()`` returned, if anything."""
    if not isinstance(result, Mapping):
        return f"drag_gradients() returned {type(result).__name__}, not a dict"
    allowed = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES
    missing = [name for name in required_gradient_names(model) if name not in result]
    if missing:
        return f"drag_gradients() has no {', '.join(map(repr, missing))}"
    unknown = sorted(str(name) for name in result if name not in allowed)
    if unknown:
        return f"drag_gradients() returns unknown names {unknown}; allowed are {allowed}"
    return gradient_values_problem("drag_gradients", result, condition)


def gradient_values_problem(method: str, result: Mapping[str, Any], condition: FlightCondition) -> str | None:
    """Say what is wrong with the values ``method`` returned: not numbers, not one per point, not finite."""
    for name, value in result.items():
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            return f"{method}()[{name!r}] is not numeric: {value!r}"
        if array.shape != condition.CL.shape:
            return f"{method}()[{name!r}] has shape {array.shape}; CL has {condition.CL.shape}"
        if not np.all(np.isfinite(array)):
            return f"{method}()[{name!r}] is not finite: {array!r}"
    return None


def gradients_of(
    built: AerodynamicLoads, model: type[AerodynamicLoads], condition: FlightCondition, planform: Planform
) -> dict[str, np.ndarray]:
    """Return ``built.drag_gradients(...)`` as float arrays; skip when keys, shapes or values are wrong."""
    result = built.drag_gradients(condition, planform)
    problem = gradients_problem(result, model, condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check gradient_keys)")
    return {name: np.asarray(value, dtype=float) for name, value in result.items()}


def _bits(built: AerodynamicLoads, model: type[AerodynamicLoads], wing: PanelWing) -> dict[str, bytes]:
    """Return the coefficients and gradients of ``built`` on ``wing`` as bytes, by name."""
    found = {
        f"coefficient {name}": np.asarray(value).tobytes()
        for name, value in coefficients_of(built, wing.condition, wing.planform).as_dict().items()
    }
    gradients = built.drag_gradients(wing.condition, wing.planform)
    if gradients_problem(gradients, model, wing.condition) is None:
        found.update(
            {f"gradient {name}": np.asarray(value, dtype=float).tobytes() for name, value in gradients.items()}
        )
    return found


def nondeterminism(model: type[AerodynamicLoads]) -> str | None:
    """Say whether the model gives other bits for the same inputs on one panel wing (a cheap probe).

    Only repetitions that must agree whatever the model caches: the same built model evaluated
    twice, and two builds without a workspace. What differs between a warm and a fresh store is
    check ``workspace``'s to judge, so it is not probed here.
    """
    wing = next(panel_wings(model), None)
    if wing is None:
        return None
    try:
        first = build(model, wing.planform, workspace=None)
        reference = _bits(first, model, wing)
        again = (_bits(first, model, wing), _bits(build(model, wing.planform, workspace=None), model, wing))
    except Exception:  # a probe: whatever fails here is reported by the check that owns it
        return None
    for observed in again:
        changed = sorted(name for name in reference if observed.get(name) != reference[name])
        if changed:
            return f"the same inputs give other bits ({', '.join(changed[:3])} on wing {wing.label})"
    return None


def single_precision(model: type[AerodynamicLoads]) -> str | None:
    """Say whether the model computes in single precision: float32 gradients, or a float32-rounded CD.

    A CD computed in float64 is a float32 number by chance about once in 2**29; every nonzero
    value of a panel being one is a float32 computation. Checked with the panel's CD0 and with
    CD0 = 0, so that an induced part rounded to float32 and then added to CD0 is found too.
    """
    values: list[np.ndarray] = []
    try:
        store = model.new_workspace()
    except Exception:  # a probe, as above
        return None
    # Two wings: the same CD0 on each is a different product; a lattice pays two geometries.
    for number, wing in enumerate(list(panel_wings(model))[:2]):
        for cd0 in (PANEL_ZERO_LIFT_DRAG, 0.0):
            try:
                built = build(model, wing.planform, zero_lift_drag=cd0, workspace=store)
                if cd0 == PANEL_ZERO_LIFT_DRAG and number == 0:
                    gradients = built.drag_gradients(wing.condition, wing.planform)
                    if isinstance(gradients, Mapping):
                        narrow = sorted(
                            str(name)
                            for name, value in gradients.items()
                            if isinstance(value, np.ndarray | np.floating)
                            and np.issubdtype(value.dtype, np.floating)
                            and value.dtype.itemsize < 8
                        )
                        if narrow:
                            kind = np.asarray(gradients[narrow[0]]).dtype
                            return f"drag_gradients() returns {kind} arrays ({', '.join(narrow)}), not float64"
                cd = np.asarray(built.coefficients(wing.condition, wing.planform).CD, dtype=float)
            except Exception:  # a probe, as above
                continue
            values.append(cd[cd != 0.0])
    nonzero = np.concatenate(values) if values else np.empty(0)
    if len(np.unique(nonzero)) >= 3 and np.all(nonzero.astype(np.float32).astype(float) == nonzero):
        return f"every nonzero CD of the panel ({len(nonzero)} values) is a float32 number: CD is computed in float32"
    return None


# Objects a store legitimately holds whose insides say nothing about how it keys its entries.
_OPAQUE = (str, bytes, bytearray, float, complex, np.ndarray, type, types.ModuleType, types.FunctionType)
_SCAN_BUDGET = 20000  # objects visited at most: a lattice's store holds solvers with large insides


def identity_keys(store: object, identities: Mapping[int, str], root: str = "workspace") -> list[str]:
    """Return where in ``store`` an integer equal to ``id()`` of something handed to the model sits.

    An object's identity is reused by another object once the first is freed, so a store keyed
    by ``id(planform)`` answers for a different wing that happens to get the same address.
    ``root`` names ``store`` in the paths returned.
    """
    found: list[str] = []
    seen: set[int] = set()
    pending: deque[tuple[object, str]] = deque([(store, root)])
    budget = _SCAN_BUDGET
    while pending and budget > 0 and len(found) < 3:
        value, path = pending.popleft()
        budget -= 1
        if isinstance(value, bool):
            continue
        if isinstance(value, int | np.integer):
            if int(value) in identities:
                found.append(f"{path} is id({identities[int(value)]})")
            continue
        if isinstance(value, np.ndarray) and value.dtype.kind in "iu" and value.size <= 10000:
            hits = [what for number, what in identities.items() if np.any(value == number)]
            if hits:
                found.append(f"{path} (an integer array) holds id({hits[0]})")
            continue
        if isinstance(value, str) and len(value) <= 200:  # an identity turned into text: str(id(x)), hex(id(x))
            named = [what for number, what in identities.items() if str(number) in value or hex(number) in value]
            if named:
                found.append(f"{path} ({_short(value)}) spells id({named[0]})")
            continue
        if isinstance(value, _OPAQUE) or isinstance(value, TrapezoidalPlanform | FlightCondition) or id(value) in seen:
            continue
        seen.add(id(value))
        if isinstance(value, Mapping):
            for key, item in list(value.items())[:2000]:
                pending.append((key, f"a key of {path}"))
                pending.append((item, f"{path}[{_short(key)}]"))
        elif isinstance(value, list | tuple | set | frozenset | deque):
            for index, item in enumerate(list(value)[:2000]):
                pending.append((item, f"{path}[{index}]"))
        else:
            attributes = dict(getattr(value, "__dict__", {}) or {})
            for klass in type(value).__mro__:
                for slot in getattr(klass, "__slots__", ()):
                    if isinstance(slot, str) and not slot.startswith("__") and hasattr(value, slot):
                        attributes.setdefault(slot, getattr(value, slot))
            for name, item in attributes.items():
                pending.append((item, f"{path}.{name}"))
    return found


def _short(key: object) -> str:
    text = repr(key)
    return text if len(text) <= 40 else text[:37] + "..."


def kept_state(model: type[AerodynamicLoads], built: object, store: object) -> list[tuple[str, object]]:
    """Return, with names, where a model can keep results: the store, the built model, class containers."""
    places: list[tuple[str, object]] = [] if store is None else [("workspace", store)]
    places.append((f"the built {type(built).__name__}", built))
    for klass in model.__mro__:
        if klass in (AerodynamicLoads, object):
            continue
        for name, value in vars(klass).items():
            if isinstance(value, dict | list | set):  # a mutable class attribute is a store shared by every study
                places.append((f"{klass.__qualname__}.{name}", value))
    return places


def identity_keyed_store(model: type[AerodynamicLoads]) -> str | None:
    """Say whether the model keeps anything keyed by the identity of a planform or condition."""
    wing = next(panel_wings(model), None)
    if wing is None:
        return None
    try:
        store = model.new_workspace()
        built = build(model, wing.planform, workspace=store)
        built.coefficients(wing.condition, wing.planform)
    except Exception:  # a probe, as above
        return None
    identities = {id(wing.planform): "a planform", id(wing.condition): "a flight condition"}
    for root, place in kept_state(model, built, store):
        keyed = identity_keys(place, identities, root)
        if keyed:
            return f"the model keys entries by object identity ({keyed[0]})"
    return None


def unreliable(model: type[AerodynamicLoads]) -> str | None:
    """Say why the model's numbers cannot be compared finely, naming the check that owns it."""
    problem = nondeterminism(model)
    if problem:
        return f"{problem}, which check determinism reports"
    problem = single_precision(model)
    if problem:
        return f"{problem}, which check double_precision reports"
    problem = identity_keyed_store(model)
    if problem:
        return f"{problem}, which check workspace reports"
    return None


def fail(model: type[AerodynamicLoads], message: str) -> NoReturn:
    """Fail with ``message``, or skip naming the owner when the model's numbers are unreliable.

    For the checks that compare numbers finely (a cache against a fresh solve, a derivative
    against a finite difference): noise or single precision makes them all fail at once,
    blaming stores and derivatives for what is one mistake.
    """
    reason = unreliable(model)
    if reason:
        raise CheckSkipped(f"not judged: {reason}; this check would have said: {message}")
    raise AssertionError(message)
