"""The one way a command turns a case file, ``--model`` and ``--set`` into the case it flies.

``cdadt run``, ``optimize`` and ``sweep`` all call :func:`load`, so that the same command line
flies the same model whichever command it is given to; ``cdadt check`` reads its model names
through :func:`model_choice`, the same validation a case's ``[model]`` gets. In order:

1. the file is read (:func:`~cdadt.cases.files.read_case_table`: a regular TOML file, bounded);
2. ``--model NAME`` replaces the case's model *whole*: its name, its ``[[model.add]]``
   increments and, unless ``NAME``'s base is the case's base, its options;
3. each ``--set KEY=VALUE`` is applied; one naming a model that contradicts ``--model`` is
   refused rather than silently winning;
4. the table is validated (:func:`~cdadt.cases.case.parse_case`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cdadt.cases.case import Case, ModelChoice, parse_case, parse_model
from cdadt.cases.errors import CaseError
from cdadt.cases.files import check_nesting, default_case_path, read_case_table
from cdadt.cases.settings import apply_settings, parse_setting

__all__ = ["LoadedCase", "load", "load_case", "model_choice"]


@dataclass(frozen=True)
class LoadedCase:
    """A case as a command flies it.

    Attributes
    ----------
    source : str
        The file it was read from, for messages.
    table : Mapping[str, Any]
        The raw table after ``--model`` and ``--set``: what a sweep's plan records, so that a
        resumed sweep flies exactly this case.
    case : Case
        The validated case.
    """

    source: str
    table: Mapping[str, Any]
    case: Case


def load(
    path: str | Path | None = None,
    *,
    model: str | None = None,
    settings: Iterable[str] = (),
    default: str | Path | None = None,
) -> LoadedCase:
    """Read a case file, apply ``--model`` and ``--set``, validate; return all three forms.

    Parameters
    ----------
    path : str or Path, optional
        The TOML file. Default: ``default``.
    model : str, optional
        A ``model_name`` (or names joined by ``+``) replacing the case's model whole.
    settings : iterable of str
        ``KEY=VALUE`` changes (see :func:`~cdadt.cases.settings.apply_setting`), applied after ``model``.
    default : str or Path, optional
        The case read when ``path`` is ``None`` (default: the shipped ``b738.toml``).

    Raises
    ------
    CaseError
        Naming the file and the first bad key.
    """
    where = path if path is not None else (default if default is not None else default_case_path())
    source = str(where)
    table = read_case_table(where)
    settings = list(settings)
    try:
        if model is not None:
            _replace_model(table, model)
        apply_settings(table, settings)
        if model is not None:
            _keep_model_name(table, model, settings)
        check_nesting(table, "the case with its --set values")
    except CaseError as exc:
        raise CaseError(f"{source}: {exc}") from None
    return LoadedCase(source, table, parse_case(table, source))


def load_case(path: str | Path | None = None, *, model: str | None = None, settings: Iterable[str] = ()) -> Case:
    """Read, adjust and validate a case file: :func:`load`'s case.

    Parameters
    ----------
    path : str or Path, optional
        The TOML file. Default: the shipped ``b738.toml``.
    model : str, optional
        A ``model_name`` (or names joined by ``+``) replacing the case's model: its name, its
        ``[[model.add]]`` increments and, unless the new base is the case's, its options.
    settings : iterable of str
        ``KEY=VALUE`` changes (see :func:`~cdadt.cases.settings.apply_setting`), applied after ``model``.

    Raises
    ------
    CaseError
        Naming the file and the first bad key.
    """
    return load(path, model=model, settings=settings).case


def model_choice(name: str) -> ModelChoice:
    """Return the :class:`ModelChoice` a ``--model NAME`` (or a ``cdadt check`` argument) names.

    Validated as a case's ``[model]`` table is: an empty part or a repeated one is refused.

    Raises
    ------
    CaseError
        Naming what is wrong with ``name``.
    """
    return parse_model({"name": name})


def _replace_model(table: dict[str, Any], model: str) -> None:
    """Make ``--model`` the whole model: the case's increments go, and its options unless the base stays."""
    current = table.setdefault("model", {})
    if not isinstance(current, dict):
        raise CaseError(f"model must be a table, got {current!r}")
    same_base = str(current.get("name", ModelChoice.name)).split("+")[0] == model.split("+")[0]
    options = {key: value for key, value in current.items() if key not in ("name", "add")} if same_base else {}
    table["model"] = {"name": model, **options}


def _keep_model_name(table: dict[str, Any], model: str, settings: list[str]) -> None:
    """Make ``--model`` survive a ``--set`` that replaced the whole ``[model]`` table.

    ``--set 'model={spanwise_panels=30}'`` sets the options of the ``--model`` given; a
    ``--set`` naming a different model contradicts it and is refused rather than silently won.
    """
    for setting in settings:
        path, value = parse_setting(setting)
        named = value.get("name") if path == ["model"] and isinstance(value, dict) else None
        named = value if path == ["model", "name"] else named
        if named is not None and named != model:
            raise CaseError(f"--model {model} contradicts --set {setting}; give the model once")
    if isinstance(table.get("model"), dict):
        table["model"].setdefault("name", model)
