"""The one list of every conformance check, in the order they run.

A check is a plain function of a model class that returns ``None`` when the model conforms,
raises ``AssertionError`` when it does not, issues a :class:`ConformanceWarning` for something
suspicious and raises :class:`CheckSkipped` when it cannot judge. Its id is its name without
the ``check_`` prefix.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator

from cdadt.conformance.adapter_checks import check_adapter_partials
from cdadt.conformance.bad_input_checks import check_bad_input
from cdadt.conformance.behaviour_checks import (
    check_build,
    check_coefficients_shape,
    check_determinism,
    check_drag_force,
    check_gradient_keys,
    check_points_independent,
    check_workspace,
)
from cdadt.conformance.contract_checks import (
    check_concrete_subclass,
    check_drag_depends_on,
    check_drag_not_overridden,
    check_envelope,
    check_gradient_names,
    check_model_name,
)
from cdadt.conformance.derivative_checks import check_gradient_accuracy, check_sparsity
from cdadt.conformance.moment_checks import (
    check_moment_depends_on,
    check_moment_gradient_accuracy,
    check_moment_gradient_keys,
    check_moment_points_independent,
    check_moment_sparsity,
)
from cdadt.conformance.mutation_checks import check_input_mutation
from cdadt.conformance.physics_checks import check_physical_drag
from cdadt.conformance.precision_checks import check_double_precision
from cdadt.models import AerodynamicLoads

__all__ = ["Check", "all_checks", "check_description", "check_id", "check_ids", "checks_named"]

Check = Callable[[type[AerodynamicLoads]], None]


def all_checks() -> Iterator[Check]:
    """Yield every check: class contract, building, determinism, then behaviour, derivatives, adapter, bad input.

    Determinism and precision run before every check that compares numbers: those skip, naming
    them, when the model's numbers are noise, so that one mistake is reported once.
    """
    yield check_concrete_subclass
    yield check_model_name
    yield check_gradient_names
    yield check_drag_depends_on
    yield check_moment_depends_on
    yield check_envelope
    yield check_drag_not_overridden
    yield check_build
    yield check_determinism
    yield check_double_precision
    yield check_input_mutation
    yield check_workspace
    yield check_coefficients_shape
    yield check_points_independent
    yield check_drag_force
    yield check_gradient_keys
    yield check_gradient_accuracy
    yield check_sparsity
    yield check_moment_gradient_keys
    yield check_moment_gradient_accuracy
    yield check_moment_sparsity
    yield check_moment_points_independent
    yield check_adapter_partials
    yield check_bad_input
    yield check_physical_drag


def check_id(check: Check) -> str:
    """Return the id a check is reported and marked under, e.g. ``"gradient_accuracy"``."""
    name = getattr(check, "__name__", repr(check))
    return name.removeprefix("check_")


def check_ids() -> tuple[str, ...]:
    """Return every check id, in order."""
    return tuple(check_id(check) for check in all_checks())


def check_description(check: Check) -> str:
    """Return the first line of a check's docstring: what ``cdadt check --list`` shows."""
    doc = (getattr(check, "__doc__", None) or "").strip()
    line = doc.splitlines()[0].strip().replace("``", "") if doc else ""
    if not line.startswith("Check "):
        return line
    rest = line[len("Check ") :]
    return rest[:1].upper() + rest[1:]  # str.capitalize would lower-case the rest: "AerodynamicLoads"


def checks_named(ids: Iterable[str]) -> list[Check]:
    """Return the checks with these ids, in suite order.

    Raises
    ------
    ValueError
        Naming every id that is not a check's, and listing the ids.
    """
    wanted = list(ids)
    unknown = [name for name in wanted if name not in check_ids()]
    if unknown:
        raise ValueError(f"no check is named {', '.join(map(repr, unknown))}; the checks are: {', '.join(check_ids())}")
    return [check for check in all_checks() if check_id(check) in wanted]
