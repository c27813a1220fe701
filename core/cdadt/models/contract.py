"""What makes a class a valid loads model, stated once for discovery and the conformance suite.

Each function returns ``None`` when the class is fine and otherwise one sentence saying what is
wrong, so that a caller can report the reason rather than a traceback.
"""

from __future__ import annotations

import inspect

from cdadt.models.composite import SEPARATOR, CompositeLoads
from cdadt.models.envelope import envelope_problem as _envelope_problem
from cdadt.models.loads import AerodynamicLoads, requires_api_problem, role_problem

__all__ = [
    "abstract_problem",
    "class_problem",
    "contract_problems",
    "depends_on_problem",
    "drag_override_problem",
    "envelope_problem",
    "gradient_names_problem",
    "model_name_problem",
    "moment_depends_on_problem",
    "moment_slope_problem",
    "moment_support_problem",
    "requires_api_problem",
    "role_problem",
]


def class_problem(obj: object) -> str | None:
    """Say why ``obj`` is not an :class:`AerodynamicLoads` subclass, if it is not."""
    if not (inspect.isclass(obj) and issubclass(obj, AerodynamicLoads)):
        return f"{obj!r} is not an AerodynamicLoads subclass"
    return None


def model_name_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say why ``cls.model_name`` is unusable: missing, not a string, empty or not an identifier."""
    name = getattr(cls, "model_name", None)
    if not isinstance(name, str) or not name:
        return f"{cls.__qualname__}.model_name must be a non-empty string, got {name!r}"
    # A composite is named by its parts, joined by "+"; every other model by one identifier.
    composite = isinstance(cls, type) and issubclass(cls, CompositeLoads)
    parts = name.split(SEPARATOR) if composite else [name]
    if not all(part.isidentifier() for part in parts):
        kind = "identifiers joined by '+'" if composite else "a Python identifier"
        return f"{cls.__qualname__}.model_name must be {kind}, got {name!r}"
    return None


def gradient_names_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say whether ``GRADIENT_NAMES`` was changed from the seven the adapter relies on."""
    if tuple(cls.GRADIENT_NAMES) != AerodynamicLoads.GRADIENT_NAMES:
        return (
            f"{cls.__qualname__}.GRADIENT_NAMES must be {AerodynamicLoads.GRADIENT_NAMES}, got {cls.GRADIENT_NAMES!r}"
        )
    return None


def depends_on_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say which ``DRAG_DEPENDS_ON`` entries are neither gradient nor optional condition names."""
    declared = cls.DRAG_DEPENDS_ON
    if isinstance(declared, str) or not isinstance(declared, tuple | list):
        return f"{cls.__qualname__}.DRAG_DEPENDS_ON must be a tuple of names, got {declared!r}"
    allowed = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES
    unknown = [name for name in declared if name not in allowed]
    if unknown:
        return f"{cls.__qualname__}.DRAG_DEPENDS_ON names {unknown}, which are not among {allowed}"
    if len(set(declared)) != len(declared):
        return f"{cls.__qualname__}.DRAG_DEPENDS_ON repeats a name: {tuple(declared)}"
    return None


def moment_depends_on_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say why ``MOMENT_DEPENDS_ON`` is unusable: not a tuple of distinct known names, or no method behind it."""
    declared = getattr(cls, "MOMENT_DEPENDS_ON", ())
    if isinstance(declared, str) or not isinstance(declared, tuple | list):
        return f"{cls.__qualname__}.MOMENT_DEPENDS_ON must be a tuple of names, got {declared!r}"
    allowed = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES
    unknown = [name for name in declared if name not in allowed]
    if unknown:
        return f"{cls.__qualname__}.MOMENT_DEPENDS_ON names {unknown}, which are not among {allowed}"
    if len(set(declared)) != len(declared):
        return f"{cls.__qualname__}.MOMENT_DEPENDS_ON repeats a name: {tuple(declared)}"
    if declared and cls.moment_gradients is AerodynamicLoads.moment_gradients:
        return (
            f"{cls.__qualname__}.MOMENT_DEPENDS_ON names {tuple(declared)}, but the class does not implement "
            "moment_gradients"
        )
    return None


def moment_support_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say why ``cls`` cannot be trimmed: it declares no pitching-moment gradients (or declares them wrongly).

    What a case that asks for trim refuses a model with, by name.
    """
    problem = moment_depends_on_problem(cls)
    if problem:
        return problem
    if not getattr(cls, "MOMENT_DEPENDS_ON", ()):
        return (
            f"model {getattr(cls, 'model_name', cls.__qualname__)!r} offers no pitching-moment gradients "
            "(its MOMENT_DEPENDS_ON is empty), which trim needs"
        )
    return None


def moment_slope_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say why ``cls``'s static margin has no gradient: it offers no moment gradients or none of its moment slope.

    What a case that constrains the static margin refuses a model with, by name.
    """
    problem = moment_support_problem(cls)
    if problem:
        return problem
    if cls.moment_slope_gradients is AerodynamicLoads.moment_slope_gradients or "CL" not in cls.MOMENT_DEPENDS_ON:
        return (
            f"model {getattr(cls, 'model_name', cls.__qualname__)!r} offers no derivatives of its moment slope "
            "dCm/dCL (moment_slope_gradients), which the static margin's gradient needs"
        )
    return None


def abstract_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say which abstract methods ``cls`` leaves unimplemented."""
    missing = sorted(getattr(cls, "__abstractmethods__", ()))
    if missing:
        return f"{cls.__qualname__} does not implement {', '.join(missing)}"
    return None


def drag_override_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say whether ``drag`` was replaced (class creation refuses it; assignment afterwards does not)."""
    if cls.drag is not AerodynamicLoads.drag:
        return f"{cls.__qualname__}.drag is replaced; drag must stay CD*q*S from coefficients()"
    return None


def envelope_problem(cls: type[AerodynamicLoads]) -> str | None:
    """Say why ``ENVELOPE`` is unusable: not a mapping of known names to ``(lowest, highest)``."""
    return _envelope_problem(getattr(cls, "ENVELOPE", {}), f"{cls.__qualname__}.ENVELOPE")


def contract_problems(obj: object) -> list[str]:
    """Return every class-level problem of ``obj`` as a loads model; empty when it is valid."""
    problem = class_problem(obj)
    if problem:
        return [problem]
    checks = (
        model_name_problem,
        gradient_names_problem,
        depends_on_problem,
        moment_depends_on_problem,
        envelope_problem,
        role_problem,
        requires_api_problem,
        abstract_problem,
        drag_override_problem,
    )
    return [p for p in (check(obj) for check in checks) if p]
