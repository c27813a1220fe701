"""How to make the same model class in another process: an importable class, its options, its parts.

A check that runs a model in a process of its own (:mod:`cdadt.conformance.sandbox_checks`)
cannot pickle a class made by ``configured()`` or ``compose()``: neither has an importable
name. A recipe names what can be imported and says how the rest was made.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from typing import Any

from cdadt.conformance.subject import unchecked
from cdadt.models import AerodynamicLoads, CompositeLoads, compose

__all__ = ["RecipeError", "model_from_recipe", "model_recipe"]


class RecipeError(ValueError):
    """Raised when a model class cannot be named for another process (e.g. defined inside a function)."""


def _importable(klass: type) -> bool:
    try:
        found: Any = importlib.import_module(klass.__module__)
    except ImportError:
        return False
    for part in klass.__qualname__.split("."):
        found = getattr(found, part, None)
    return found is klass


def _configured_from(klass: type, parent: type) -> bool:
    """Whether ``klass`` is what ``parent.configured()`` made: the same name, its own options, no code."""
    own = {name for name in vars(klass) if not name.startswith("__")}
    derived = {"options", "DRAG_DEPENDS_ON", "ENVELOPE", "_abc_impl"}  # what class creation may set
    return klass.__qualname__ == parent.__qualname__ and "options" in own and own <= derived


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def model_recipe(model: type[AerodynamicLoads]) -> dict[str, Any]:
    """Return a JSON-able recipe: ``{"class": "module:QualName", "options": {...}}`` or ``{"compose": [...]}``.

    Raises
    ------
    RecipeError
        If no class in the model's ancestry is importable under its own name.
    """
    model = unchecked(model)
    if issubclass(model, CompositeLoads):
        return {"compose": [model_recipe(part) for part in model.parts()]}
    for klass, parent in zip(model.__mro__, model.__mro__[1:], strict=False):
        if _importable(klass):
            options = {name: _plain(value) for name, value in dict(model.options).items()}
            changed = {name: value for name, value in options.items() if _plain(klass.options.get(name)) != value}
            return {"class": f"{klass.__module__}:{klass.__qualname__}", "options": changed}
        if not _configured_from(klass, parent):
            break  # a class of its own, with its own code: nothing importable stands for it
    raise RecipeError(
        f"{model.__qualname__} (module {model.__module__}) cannot be imported by name in another process; "
        "define the model class at module level"
    )


def model_from_recipe(recipe: Mapping[str, Any]) -> type[AerodynamicLoads]:
    """Return the model class ``recipe`` describes (see :func:`model_recipe`)."""
    if "compose" in recipe:
        return compose(*(model_from_recipe(part) for part in recipe["compose"]))
    module, _, qualname = str(recipe["class"]).partition(":")
    found: Any = importlib.import_module(module)
    for part in qualname.split("."):
        found = getattr(found, part)
    options = dict(recipe.get("options", {}))
    return found.configured(**options) if options else found
