"""The option-variants check: a model with options names the configurations worth checking.

Options are part of what a mission flies (a case sets them, ``--set model.NAME=VALUE`` too), and
an option can break what the defaults keep right: one that scales the drag but not its
gradients passes every check at the defaults. ``cdadt check`` therefore also checks each model
at the representative configurations its author declares in
:attr:`~cdadt.models.AerodynamicLoads.CHECK_OPTIONS`; this check makes sure they are declared
and usable.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

from cdadt.conformance.outcomes import CheckSkipped, ConformanceWarning
from cdadt.models import AerodynamicLoads, CompositeLoads, LoadsError

__all__ = ["check_option_variants", "declared_variants", "variant_label", "variant_problems"]


def declared_variants(model: type[AerodynamicLoads]) -> tuple[dict[str, Any], ...]:
    """Return the model's CHECK_OPTIONS as plain dicts (empty when missing or malformed)."""
    declared = getattr(model, "CHECK_OPTIONS", ())
    if isinstance(declared, Mapping) or not isinstance(declared, tuple | list):
        return ()
    return tuple(dict(variant) for variant in declared if isinstance(variant, Mapping))


def variant_label(options: Mapping[str, Any]) -> str:
    """Return how a configuration is named in reports: ``chordwise_panels=4, spanwise_panels=10``."""
    return ", ".join(f"{name}={_shown(value)}" for name, value in options.items())


def _shown(value: Any) -> str:
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_shown(item) for item in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return repr(value) if isinstance(value, str) else str(value)


def variant_problems(model: type[AerodynamicLoads]) -> list[str]:
    """Return what is wrong with ``CHECK_OPTIONS``: its shape, unknown or default-only entries, refused values."""
    declared = getattr(model, "CHECK_OPTIONS", ())
    name = getattr(model, "__qualname__", repr(model))
    if isinstance(declared, Mapping) or not isinstance(declared, tuple | list):
        return [f"{name}.CHECK_OPTIONS must be a tuple of option mappings, e.g. ({{'panels': 4}},), got {declared!r}"]
    problems = []
    defaults = dict(getattr(model, "OPTIONS", {}))
    for number, variant in enumerate(declared):
        where = f"{name}.CHECK_OPTIONS[{number}]"
        if not isinstance(variant, Mapping) or not variant:
            problems.append(f"{where} must be a non-empty mapping of option names to values, got {variant!r}")
            continue
        unknown = sorted(set(variant) - set(defaults))
        if unknown:
            known = ", ".join(sorted(defaults)) or "none"
            problems.append(f"{where} names {unknown}, which are not among the OPTIONS ({known})")
            continue
        try:
            configured = model.configured(**variant)
        except (LoadsError, ValueError, TypeError) as exc:
            problems.append(f"{where} = {dict(variant)!r} is refused by configured(): {exc}")
            continue
        if dict(configured.options) == defaults:
            problems.append(f"{where} = {dict(variant)!r} only repeats the defaults; a variant must change something")
    return problems


def check_option_variants(model: type[AerodynamicLoads]) -> None:
    """Check CHECK_OPTIONS lists configurations configured() accepts; a model with OPTIONS and none warns.

    Each entry must name known options, be accepted by ``configured()`` and differ from the
    defaults. ``cdadt check`` runs the whole suite on each. A model whose ``OPTIONS`` is not
    empty and which declares no variant is only checked at its defaults: a warning, since an
    option the checks never set is an option nobody has checked.
    """
    if isinstance(model, type) and issubclass(model, CompositeLoads):
        raise CheckSkipped("a drag buildup's variants are its parts': each part is checked at its own CHECK_OPTIONS")
    problems = variant_problems(model)
    if problems:
        raise AssertionError("; ".join(problems))
    if dict(getattr(model, "OPTIONS", {})) and not declared_variants(model):
        warnings.warn(
            ConformanceWarning(
                f"{model.__qualname__} has OPTIONS ({', '.join(sorted(model.OPTIONS))}) but declares no CHECK_OPTIONS, "
                "so it is checked at its defaults only; declare representative non-default configurations, e.g. "
                f"CHECK_OPTIONS = ({{{next(iter(sorted(model.OPTIONS)))!r}: ...}},)"
            ),
            stacklevel=2,
        )
