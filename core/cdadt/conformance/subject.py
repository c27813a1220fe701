"""The class every check is handed: the model itself, subclassed only to count and to carry a panel.

A run (:func:`~cdadt.conformance.run_checks`, a ``cdadt check`` worker, a
:func:`~cdadt.conformance.parametrize_with_checks` parameter) wraps the model once with
:func:`checked_model`. The subclass changes nothing the model computes: ``build``,
``coefficients`` and ``drag_gradients`` record what they were asked in the run's
:class:`Ledger` and call the model's own. That gives each check's count of evaluations and the
coverage of the report (every input's lowest and highest value actually evaluated) for any
check, present or future, without the check doing anything.

The same object carries what the run shares between checks: a panel of its own (a case's flown
wings, :data:`~cdadt.conformance.panel.PANEL_ATTRIBUTE`) and the :class:`RunState`'s memo of
plain evaluations, so that a lattice solves each panel wing's derivatives once per run rather
than once per check (:func:`~cdadt.conformance.evaluation.observe`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from cdadt.conformance.outcomes import COVERAGE_NAMES
from cdadt.conformance.panel import PANEL_ATTRIBUTE, PanelWing
from cdadt.models import AerodynamicLoads, FlightCondition

__all__ = ["STATE_ATTRIBUTE", "Ledger", "RunState", "checked_model", "run_state", "run_workspace", "unchecked"]

STATE_ATTRIBUTE = "_conformance_state"
"""The class attribute of a checked model holding its :class:`RunState`."""

_WING_FIELDS = {"area": "area", "AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}


class Ledger:
    """What a model was asked during one check: calls, points and the range of every input.

    Attributes
    ----------
    evaluations : int
        Calls of ``coefficients`` and ``drag_gradients``.
    points : int
        Flight points those calls were asked for, summed over the calls.
    """

    __slots__ = ("_high", "_low", "evaluations", "points")

    def __init__(self) -> None:
        self.evaluations = 0
        self.points = 0
        self._low: dict[str, float] = {}
        self._high: dict[str, float] = {}

    def _extend(self, name: str, values: Any) -> None:
        try:
            array = np.asarray(values, dtype=float).ravel()
        except (TypeError, ValueError):
            return  # a malformed argument is for the check that owns it to report
        array = array[np.isfinite(array)]
        if array.size:
            low, high = float(array.min()), float(array.max())
            self._low[name] = min(self._low.get(name, low), low)
            self._high[name] = max(self._high.get(name, high), high)

    def record_build(self, arguments: Mapping[str, Any]) -> None:
        """Record the span efficiency and zero-lift drag a build was given."""
        if "span_efficiency" in arguments:
            self._extend("e", arguments["span_efficiency"])
        if "zero_lift_drag" in arguments:
            self._extend("CD0", arguments["zero_lift_drag"])

    def record_call(self, condition: object, planform: object) -> None:
        """Record one evaluation at ``condition`` on ``planform``."""
        self.evaluations += 1
        if isinstance(condition, FlightCondition):
            self.points += len(condition)
            for name, values in condition.as_dict().items():
                self._extend(name, values)
        for name, field in _WING_FIELDS.items():
            value = getattr(planform, field, None)
            if value is not None:
                self._extend(name, value)

    def coverage(self) -> dict[str, list[float]]:
        """Return ``{input: [lowest, highest]}`` over what was evaluated, in :data:`COVERAGE_NAMES` order."""
        return {name: [self._low[name], self._high[name]] for name in COVERAGE_NAMES if name in self._low}


class RunState:
    """What one run of the suite on one model shares between its checks.

    Attributes
    ----------
    ledger : Ledger
        The current check's; the runner starts a new one before every check.
    memo : dict
        Plain evaluations by the exact numbers evaluated (see
        :func:`~cdadt.conformance.evaluation.observe`), shared by the checks that only read them.
    """

    __slots__ = ("_store", "ledger", "memo")

    def __init__(self) -> None:
        self.ledger = Ledger()
        self.memo: dict[tuple, Any] = {}
        self._store: list[object] = []

    def workspace(self, model: type[AerodynamicLoads]) -> object:
        """Return the run's one store, from ``model.new_workspace()`` on first use.

        For the checks that only need answers (not the store's behaviour, which checks
        ``workspace``, ``determinism`` and ``shared_state`` judge on stores of their own): one
        store for them all, as one study has, so that a lattice's cached solves serve them all.
        """
        if not self._store:
            self._store.append(model.new_workspace())
        return self._store[0]


def checked_model(model: type[AerodynamicLoads], panel: Iterable[PanelWing] | None = None) -> type[AerodynamicLoads]:
    """Return ``model`` subclassed to record its evaluations (and to carry ``panel``), or ``model`` itself.

    The subclass has the model's name, module and qualified name, overrides only the methods the
    model implements (an abstract one stays abstract, for check ``concrete_subclass``) and never
    ``drag``. Something that is not a model class, or a class that refuses to be subclassed, is
    returned unchanged: the contract checks report it.
    """
    if not (isinstance(model, type) and issubclass(model, AerodynamicLoads)):
        return model
    if STATE_ATTRIBUTE in vars(model):
        return model if panel is None else checked_model(unchecked(model), panel)
    abstract = set(getattr(model, "__abstractmethods__", ()))
    namespace: dict[str, Any] = {
        STATE_ATTRIBUTE: RunState(),
        "__module__": model.__module__,
        "__qualname__": model.__qualname__,
        "__doc__": model.__doc__,
    }
    if panel is not None:
        namespace[PANEL_ATTRIBUTE] = panel  # iterated when a check asks (a case's is flown then)
    holder: list[type] = []  # the new class, for super() inside the methods below

    if "build" not in abstract:

        def build(cls: type, *args: Any, **kwargs: Any) -> Any:
            state = vars(holder[0])[STATE_ATTRIBUTE]
            state.ledger.record_build(kwargs)
            return super(holder[0], cls).build(*args, **kwargs)

        namespace["build"] = classmethod(build)

    for method in ("coefficients", "drag_gradients"):
        if method not in abstract:
            namespace[method] = _recording(method, holder)
    try:
        checked = type(model.__name__, (model,), namespace)
    except Exception:  # a class that refuses subclasses is checked as it is, uncounted
        return model
    holder.append(checked)
    return checked


def _recording(method: str, holder: list[type]) -> Any:
    def evaluate(self: Any, condition: Any, planform: Any, *args: Any, **kwargs: Any) -> Any:
        vars(holder[0])[STATE_ATTRIBUTE].ledger.record_call(condition, planform)
        return getattr(super(holder[0], self), method)(condition, planform, *args, **kwargs)

    evaluate.__name__ = method
    return evaluate


def run_state(model: object) -> RunState | None:
    """Return the :class:`RunState` a checked model carries, or ``None`` for a plain model."""
    for klass in getattr(model, "__mro__", ()):
        state = vars(klass).get(STATE_ATTRIBUTE)
        if state is not None:
            return state
    return None


def run_workspace(model: type[AerodynamicLoads]) -> object:
    """Return the run's shared store of a checked model, or a new one for a plain model."""
    state = run_state(model)
    return model.new_workspace() if state is None else state.workspace(model)


def unchecked(model: type[AerodynamicLoads]) -> type[AerodynamicLoads]:
    """Return the model a checked model wraps (itself when it is not one)."""
    if isinstance(model, type) and STATE_ATTRIBUTE in vars(model):
        return model.__mro__[1]
    return model
