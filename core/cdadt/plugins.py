"""Model discovery: which loads models are installed, and the class behind a ``model_name``.

A model distribution registers an entry point in the group ``cdadt`` whose object implements the
``cdadt_models`` hook (see :mod:`cdadt.hookspecs`). Discovery loads each entry point on its own,
so a plugin that fails to import, whose hook raises, or that returns something that is not a
valid model becomes one *broken* record with its reason, and never hides the others.

The installed entry points are read once per process, the first time a model is looked up
(every study and every sweep point looks one up); :func:`refresh_installed_models` forgets
them, for a test that installs a distribution or a long-lived process that outlives an install.
A broken plugin stays reported: it is a record like any other, read once.
"""

from __future__ import annotations

import functools
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import metadata
from typing import Any, Literal

import pluggy

from cdadt import hookspecs
from cdadt.models.buildup import compose
from cdadt.models.composite import SEPARATOR
from cdadt.models.contract import contract_problems
from cdadt.models.loads import AerodynamicLoads

__all__ = [
    "InstalledModel",
    "PluginError",
    "compose_installed",
    "get_model",
    "installed_models",
    "refresh_installed_models",
]

Status = Literal["ok", "broken"]


class PluginError(LookupError):
    """Raised when a model cannot be found by name, or its name is claimed twice."""


@dataclass(frozen=True)
class InstalledModel:
    """One model contributed by an installed distribution, or one plugin that failed to."""

    model_name: str | None
    model_class: type[AerodynamicLoads] | None
    distribution: str
    version: str
    entry_point: str
    status: Status
    error: str | None = None

    @property
    def class_path(self) -> str | None:
        """``module.QualName`` of the model class, if there is one."""
        cls = self.model_class
        return None if cls is None else f"{cls.__module__}.{cls.__qualname__}"

    @property
    def drag_depends_on(self) -> tuple[str, ...]:
        """The class's ``DRAG_DEPENDS_ON``, or an empty tuple for a broken plugin."""
        if self.model_class is None:
            return ()
        return tuple(getattr(self.model_class, "DRAG_DEPENDS_ON", ()))

    def as_dict(self) -> dict[str, Any]:
        """Return the JSON record ``cdadt models --json`` prints."""
        return {
            "model_name": self.model_name,
            "distribution": self.distribution,
            "version": self.version,
            "class": self.class_path,
            "drag_depends_on": list(self.drag_depends_on) if self.status == "ok" else [],
            "status": self.status,
            "error": self.error,
        }


def installed_models(entry_points: Iterable[metadata.EntryPoint] | None = None) -> list[InstalledModel]:
    """Return every model the installed distributions contribute, broken ones included.

    Parameters
    ----------
    entry_points : iterable of importlib.metadata.EntryPoint, optional
        Where to look. Default: the installed entry points of the group ``cdadt``, as read
        once per process (see :func:`refresh_installed_models`).

    Returns
    -------
    list of InstalledModel
        Sorted by model name; a plugin that failed to load has ``model_name=None``.
    """
    if entry_points is None:
        return list(_installed_in_this_process())
    return _discover(entry_points)


def refresh_installed_models() -> None:
    """Forget the installed models read so far; the next lookup reads the entry points again.

    Needed only where the installed distributions change while a process runs: a test that
    puts a distribution on ``sys.path``, a notebook or service that outlives a ``pip install``.
    """
    _installed_in_this_process.cache_clear()


@functools.cache
def _installed_in_this_process() -> tuple[InstalledModel, ...]:
    return tuple(_discover(_group_entry_points()))


def _discover(entry_points: Iterable[metadata.EntryPoint]) -> list[InstalledModel]:
    manager = pluggy.PluginManager(hookspecs.PROJECT)
    manager.add_hookspecs(hookspecs)
    records: list[InstalledModel] = []
    for entry_point in _unique(entry_points):
        records.extend(_load(manager, entry_point))
    records = _flag_duplicate_names(records)
    return sorted(records, key=lambda r: (r.model_name or "", r.distribution, r.entry_point))


def get_model(model_name: str, entry_points: Iterable[metadata.EntryPoint] | None = None) -> type[AerodynamicLoads]:
    """Return the installed model class called ``model_name``, or the composite a ``+`` name names.

    ``vortex_lattice+korn_wave`` is :func:`cdadt.models.compose` of the installed
    ``vortex_lattice`` and ``korn_wave``, each with its default options (see
    :func:`compose_installed` for options).

    Raises
    ------
    PluginError
        If no installed model has that name (the message lists the installed ones), or the
        model's plugin is broken or its name is registered twice (the message says which); for
        a composite, naming the part, and also when a part is empty or appears twice.
    """
    return compose_installed([(part, {}) for part in model_name.split(SEPARATOR)], entry_points)


def compose_installed(
    parts: Sequence[tuple[str, Mapping[str, Any]]],
    entry_points: Iterable[metadata.EntryPoint] | None = None,
) -> type[AerodynamicLoads]:
    """Return the installed models ``parts`` name, each configured with its options, composed.

    Parameters
    ----------
    parts : sequence of (model_name, options)
        The base first, then the increments. One part returns that model, configured.
    entry_points : iterable of importlib.metadata.EntryPoint, optional
        Where to look (default: the installed entry points).

    Raises
    ------
    PluginError
        Naming the part that is not installed, is broken, is empty or appears twice.
    LoadsError
        Naming the part that refuses an option (from its ``configured()``).
    """
    names = [name for name, _ in parts]
    joined = SEPARATOR.join(names)
    where = f" in {joined!r}" if len(names) > 1 else ""
    if not names or any(not name for name in names):
        raise PluginError(f"model name {joined!r} has an empty part; join model names with {SEPARATOR!r}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise PluginError(f"loads model {repeated[0]!r} appears more than once{where}; each model may be added once")
    records = installed_models(entry_points)
    classes = [_installed(records, name, where).configured(**options) for name, options in parts]
    return compose(*classes)


def _installed(records: list[InstalledModel], model_name: str, where: str) -> type[AerodynamicLoads]:
    matches = [r for r in records if r.model_name == model_name]
    if not matches:
        names = sorted({r.model_name for r in records if r.model_name and r.status == "ok"})
        listed = ", ".join(names) if names else "none"
        raise PluginError(f"no installed loads model is named {model_name!r}{where}; installed: {listed}")
    broken = [r for r in matches if r.status != "ok"]
    if broken:
        raise PluginError(f"loads model {model_name!r}{where} cannot be used: {broken[0].error}")
    return matches[0].model_class  # type: ignore[return-value]


def _group_entry_points() -> Iterable[metadata.EntryPoint]:
    return metadata.entry_points(group=hookspecs.PROJECT)


def _unique(entry_points: Iterable[metadata.EntryPoint]) -> list[metadata.EntryPoint]:
    # The same distribution can be visible twice on sys.path (an editable install beside a
    # source checkout); it is still one plugin.
    seen: dict[tuple[str, str, str], metadata.EntryPoint] = {}
    for entry_point in entry_points:
        seen.setdefault((_distribution(entry_point)[0], entry_point.name, entry_point.value), entry_point)
    return list(seen.values())


def _distribution(entry_point: metadata.EntryPoint) -> tuple[str, str]:
    dist = getattr(entry_point, "dist", None)
    if dist is None:
        return ("<unknown>", "")
    return (dist.metadata["Name"] or dist.name, dist.version)


def _load(manager: pluggy.PluginManager, entry_point: metadata.EntryPoint) -> list[InstalledModel]:
    """Load one entry point and validate what its hook returns; never raises."""
    distribution, version = _distribution(entry_point)
    label = f"{entry_point.name} = {entry_point.value}"
    plugin_id = f"{distribution}:{entry_point.name}"

    def broken(error: str, obj: object = None) -> InstalledModel:
        name = getattr(obj, "model_name", None)
        cls = obj if isinstance(obj, type) and issubclass(obj, AerodynamicLoads) else None
        return InstalledModel(
            model_name=name if isinstance(name, str) and name else None,
            model_class=cls,
            distribution=distribution,
            version=version,
            entry_point=label,
            status="broken",
            error=error,
        )

    try:
        plugin = entry_point.load()
        manager.register(plugin, name=plugin_id)
    except Exception as exc:  # a plugin's import can raise anything; report it, don't die
        return [broken(f"entry point {label!r} failed to load: {type(exc).__name__}: {exc}")]

    implementations = [i for i in manager.hook.cdadt_models.get_hookimpls() if i.plugin_name == plugin_id]
    if not implementations:
        return [broken(f"entry point {label!r} has no @hookimpl cdadt_models()")]
    try:
        contributed = implementations[0].function()
    except Exception as exc:
        return [broken(f"cdadt_models() of {label!r} raised {type(exc).__name__}: {exc}")]
    if isinstance(contributed, type) or not isinstance(contributed, Iterable):
        return [broken(f"cdadt_models() of {label!r} must return a list of classes, got {contributed!r}")]

    records = []
    for obj in contributed:
        problems = contract_problems(obj)
        if problems:
            records.append(broken("; ".join(problems), obj))
            continue
        records.append(
            InstalledModel(
                model_name=obj.model_name,
                model_class=obj,
                distribution=distribution,
                version=version,
                entry_point=label,
                status="ok",
            )
        )
    if not records:
        return [broken(f"cdadt_models() of {label!r} returned no models")]
    return records


def _flag_duplicate_names(records: list[InstalledModel]) -> list[InstalledModel]:
    """Mark every record of a ``model_name`` that two different classes claim as broken."""
    by_name: dict[str, list[InstalledModel]] = defaultdict(list)
    for record in records:
        if record.status == "ok" and record.model_name:
            by_name[record.model_name].append(record)
    clashes: dict[str, str] = {}
    for name, claimants in by_name.items():
        if len({id(r.model_class) for r in claimants}) > 1:
            owners = " and ".join(sorted(f"{r.distribution} {r.version}".strip() for r in claimants))
            clashes[name] = f"model_name {name!r} is registered by more than one distribution: {owners}"
    result, seen_same_class = [], set()
    for record in records:
        if record.model_name in clashes and record.status == "ok":
            result.append(replace(record, status="broken", error=clashes[record.model_name]))
        elif record.status == "ok" and (record.model_name, id(record.model_class)) in seen_same_class:
            continue  # one class reachable through two entry points is one model
        else:
            if record.status == "ok":
                seen_same_class.add((record.model_name, id(record.model_class)))
            result.append(record)
    return result
