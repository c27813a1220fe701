"""Checks of the class itself: what discovery and the adapter read before anything is built.

The rules are :mod:`cdadt.models.contract`'s, stated once there; these checks only turn each
rule's sentence into a failure.
"""

from __future__ import annotations

from cdadt.conformance.subject import unchecked
from cdadt.models import AerodynamicLoads, contract

__all__ = [
    "check_concrete_subclass",
    "check_drag_depends_on",
    "check_drag_not_overridden",
    "check_envelope",
    "check_gradient_names",
    "check_model_name",
]


def _fail_on(problem: str | None) -> None:
    if problem:
        raise AssertionError(problem)


def check_concrete_subclass(model: type[AerodynamicLoads]) -> None:
    """Check the model is an AerodynamicLoads subclass implementing every abstract method."""
    _fail_on(contract.class_problem(model))
    _fail_on(contract.abstract_problem(model))


def check_model_name(model: type[AerodynamicLoads]) -> None:
    """``model_name`` is a Python identifier and no other installed model claims it."""
    model = unchecked(model)  # the class itself, not the run's counting subclass of it
    _fail_on(contract.model_name_problem(model))
    from cdadt.plugins import installed_models  # discovery loads every plugin: only when asked

    for record in installed_models():
        if record.model_name != model.model_name or _same_model(record.model_class, model):
            continue
        where = f"{record.distribution} {record.version}".strip()
        raise AssertionError(
            f"model_name {model.model_name!r} is already used by {record.class_path or record.entry_point} "
            f"(distribution {where}); choose another name"
        )


def _same_model(installed: type[AerodynamicLoads] | None, model: type[AerodynamicLoads]) -> bool:
    """Whether ``installed`` is ``model`` itself, possibly imported twice or reconfigured."""
    if installed is None:
        return False
    if installed is model or f"{installed.__module__}.{installed.__qualname__}" == (
        f"{model.__module__}.{model.__qualname__}"
    ):
        return True
    # configured() derives a subclass that inherits the name: still the installed model.
    return installed in model.__mro__ and "model_name" not in vars(model)


def check_gradient_names(model: type[AerodynamicLoads]) -> None:
    """``GRADIENT_NAMES`` is the seven names the adapter relies on, unchanged."""
    _fail_on(contract.gradient_names_problem(model))


def check_drag_depends_on(model: type[AerodynamicLoads]) -> None:
    """``DRAG_DEPENDS_ON`` is a tuple of distinct names among the seven plus ``mach`` and ``altitude``."""
    _fail_on(contract.depends_on_problem(model))


def check_drag_not_overridden(model: type[AerodynamicLoads]) -> None:
    """``drag`` is the base class's CD*q*S (class creation refuses an override; assignment is caught here)."""
    _fail_on(contract.drag_override_problem(model))


def check_envelope(model: type[AerodynamicLoads]) -> None:
    """``ENVELOPE``, if stated, maps names among CL, mach, altitude, area, AR, sweep, taper to (lowest, highest)."""
    _fail_on(contract.envelope_problem(model))
