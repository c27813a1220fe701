"""The one list of every conformance check, in the order they run.

A check is a plain function of a model class that returns ``None`` when the model conforms,
raises ``AssertionError`` when it does not, issues a :class:`ConformanceWarning` for something
suspicious and raises :class:`CheckSkipped` when it cannot judge. Its id is its name without
the ``check_`` prefix.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from types import MappingProxyType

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
from cdadt.conformance.between_checks import check_between_samples
from cdadt.conformance.coefficient_checks import check_reported_coefficients
from cdadt.conformance.composition_checks import check_composition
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
    check_moment_slope_gradients,
    check_moment_sparsity,
)
from cdadt.conformance.mutation_checks import check_input_mutation
from cdadt.conformance.physics_checks import check_physical_drag
from cdadt.conformance.precision_checks import check_double_precision
from cdadt.conformance.sandbox_checks import check_isolation
from cdadt.conformance.shared_state_checks import check_shared_state
from cdadt.conformance.variant_checks import check_option_variants
from cdadt.models import API_VERSION, AerodynamicLoads

__all__ = [
    "INTRODUCED",
    "Check",
    "all_checks",
    "check_description",
    "check_id",
    "check_ids",
    "checks_named",
    "provisional_note",
    "shards",
]

Check = Callable[[type[AerodynamicLoads]], None]


def all_checks() -> Iterator[Check]:
    """Yield every check: class contract, building, determinism, then behaviour, derivatives, adapter, bad input.

    Determinism and precision run before every check that compares numbers: those skip, naming
    them, when the model's numbers are noise, so that one mistake is reported once. The order
    also lets checks share work: ``gradient_keys`` evaluates the panel wings the derivative
    checks read (:func:`~cdadt.conformance.evaluation.observe`), and ``between_samples`` follows
    it while the run's store still holds those wings' solves. A new check is added here, and to
    :data:`INTRODUCED`.
    """
    yield check_concrete_subclass
    yield check_model_name
    yield check_gradient_names
    yield check_drag_depends_on
    yield check_moment_depends_on
    yield check_envelope
    yield check_drag_not_overridden
    yield check_option_variants
    yield check_build
    yield check_determinism
    yield check_double_precision
    yield check_input_mutation
    yield check_workspace
    yield check_shared_state
    yield check_coefficients_shape
    yield check_points_independent
    yield check_drag_force
    yield check_reported_coefficients
    yield check_gradient_keys
    yield check_between_samples
    yield check_gradient_accuracy
    yield check_sparsity
    yield check_moment_gradient_keys
    yield check_moment_gradient_accuracy
    yield check_moment_slope_gradients
    yield check_moment_sparsity
    yield check_moment_points_independent
    yield check_composition
    yield check_adapter_partials
    yield check_bad_input
    yield check_physical_drag
    yield check_isolation


_OWN_STORES = frozenset(
    {
        "determinism",
        "double_precision",
        "input_mutation",
        "workspace",
        "shared_state",
        "points_independent",
        "adapter_partials",
        "bad_input",
        "isolation",
    }
)
# The checks that judge how a model evaluates (its stores, its inputs, its processes) on stores of
# their own; the others read the evaluations the run shares (evaluation.observe, coefficients_on).


def shards(ids: Iterable[str] | None = None) -> tuple[tuple[str, ...], ...]:
    """Split check ``ids`` (default: all) into groups that share no evaluations, each in suite order.

    The first group holds the checks that read what the run shares (each panel wing's evaluation,
    each perturbed wing's coefficients); the second those that judge how the model evaluates on
    stores of their own. Each group may run in a process of its own, at the cost of the model's
    import there. Empty groups are left out.
    """
    chosen = None if ids is None else set(ids)
    wanted = tuple(name for name in check_ids() if chosen is None or name in chosen)
    groups = (
        tuple(name for name in wanted if name not in _OWN_STORES),
        tuple(name for name in wanted if name in _OWN_STORES),
    )
    return tuple(group for group in groups if group)


INTRODUCED: Mapping[str, tuple[int, int]] = MappingProxyType(
    {
        "option_variants": (1, 1),
        "shared_state": (1, 1),
        "reported_coefficients": (1, 1),
        "between_samples": (1, 1),
        "composition": (1, 1),
        "isolation": (1, 1),
        "moment_depends_on": (1, 1),
        "moment_gradient_keys": (1, 1),
        "moment_gradient_accuracy": (1, 1),
        "moment_slope_gradients": (1, 1),
        "moment_sparsity": (1, 1),
        "moment_points_independent": (1, 1),
    }
)
"""The checks added after API 1.0, with the :data:`~cdadt.models.API_VERSION` that added each.

A check new in the current API version fails no model yet: its failures are reported as
warnings (which ``--strict`` makes failures), for one minor release, as "Stability" in
*Writing a model* promises. From the next minor version on they fail.
"""


def provisional_note(identifier: str) -> str:
    """Return why check ``identifier`` only warns in this API version, or ``""`` when its failures fail."""
    introduced = INTRODUCED.get(identifier)
    if introduced is None or tuple(API_VERSION) > tuple(introduced):
        return ""
    major, minor = introduced
    return (
        f"check {identifier} is new in API {major}.{minor}: reported as a warning until {major}.{minor + 1}, "
        "a failure under --strict now"
    )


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
