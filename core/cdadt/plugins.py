"""Model discovery: which loads models are installed, and the class behind a ``model_name``.

A model distribution registers an entry point in the group ``cdadt`` whose object implements the
``cdadt_models`` hook (see :mod:`cdadt.hookspecs`). Discovery loads each entry point on its own,
so a plugin that fails to import, whose hook raises, or that returns something that is not a
valid model becomes one *broken* record with its reason, and never hides the others. A model
written for a models API this cdadt does not provide (its
:attr:`~cdadt.models.AerodynamicLoads.REQUIRES_API`) is an *incompatible* record, with the reason,
and is never built.

Resolving names for a mission also applies the models' :attr:`~cdadt.models.AerodynamicLoads.ROLE`:
a mission flies a *complete* model, alone or as the base of a buildup followed by *increments*;
anything else is refused with the name to use instead. A name that is not installed is answered
with the installed names closest to it.

The installed entry points are read once per process, the first time a model is looked up
(every study and every sweep point looks one up); :func:`refresh_installed_models` forgets
them, for a test that installs a distribution or a long-lived process that outlives an install.
A broken plugin stays reported: it is a record like any other, read once.
"""

from __future__ import annotations

import difflib
import functools
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from importlib import metadata
from typing import Any, Literal

import pluggy

from cdadt import hookspecs
from cdadt.models import API_VERSION
from cdadt.models.buildup import compose
from cdadt.models.composite import SEPARATOR
from cdadt.models.contract import class_problem, contract_problems, requires_api_problem
from cdadt.models.loads import AerodynamicLoads

__all__ = [
    "InstalledModel",
    "PluginError",
    "api_incompatibility",
    "compose_installed",
    "distribution_license",
    "get_model",
    "installed_models",
    "refresh_installed_models",
    "unknown_model_message",
]

Status = Literal["ok", "broken", "incompatible"]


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
    license: str = ""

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

    @property
    def role(self) -> str | None:
        """The class's ``ROLE`` (``"complete"`` or ``"increment"``), or ``None`` without a class."""
        return None if self.model_class is None else getattr(self.model_class, "ROLE", None)

    @property
    def requires_api(self) -> tuple[int, int] | None:
        """The class's ``REQUIRES_API``, or ``None`` without a class."""
        return None if self.model_class is None else getattr(self.model_class, "REQUIRES_API", None)

    def as_dict(self) -> dict[str, Any]:
        """Return the JSON record ``cdadt models --json`` prints."""
        api = self.requires_api
        return {
            "model_name": self.model_name,
            "role": self.role,
            "distribution": self.distribution,
            "version": self.version,
            "license": self.license,
            "requires_api": list(api) if isinstance(api, tuple) else None,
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
    :func:`compose_installed` for options). One name may be an increment: it is a valid loads
    model, which the conformance suite and ``cdadt polar`` evaluate alone.

    Raises
    ------
    PluginError
        If no installed model has that name (the message suggests the closest installed names
        and lists them all), or the model's plugin is broken or incompatible or its name is
        registered twice (the message says which); for a composite, naming the part, and also
        when a part is empty or appears twice, or is not of the role its place needs.
    """
    return compose_installed([(part, {}) for part in model_name.split(SEPARATOR)], entry_points, complete=False)


def compose_installed(
    parts: Sequence[tuple[str, Mapping[str, Any]]],
    entry_points: Iterable[metadata.EntryPoint] | None = None,
    *,
    complete: bool = True,
) -> type[AerodynamicLoads]:
    """Return the installed models ``parts`` name, each configured with its options, composed.

    Parameters
    ----------
    parts : sequence of (model_name, options)
        The base first, then the increments. One part returns that model, configured.
    entry_points : iterable of importlib.metadata.EntryPoint, optional
        Where to look (default: the installed entry points).
    complete : bool
        Whether the result must be a model a mission can fly (default): the base a complete
        model (``ROLE``) and every other part an increment. ``False`` lets a single part be an
        increment; a buildup's parts are held to their roles either way.

    Raises
    ------
    PluginError
        Naming the part that is not installed, is broken or incompatible, is empty, appears
        twice or has the wrong role, with the name to use instead.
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
    found = [_installed(records, name, where) for name, _ in parts]
    if complete or len(found) > 1:
        _check_roles(records, found)
    return compose(*(cls.configured(**options) for cls, (_, options) in zip(found, parts, strict=True)))


def _check_roles(records: list[InstalledModel], found: list[type[AerodynamicLoads]]) -> None:
    """Refuse an increment as the base and a complete model after it, naming the model to fly instead."""

    def role(cls: type[AerodynamicLoads]) -> str:
        return getattr(cls, "ROLE", "complete")

    def installed(kind: str) -> list[str]:
        return sorted({r.model_name for r in records if r.status == "ok" and r.model_name and r.role == kind})

    base, *added = found
    if role(base) != "complete":
        given = [cls.model_name for cls in found if role(cls) == "complete"]
        # A complete part named later, else the default case's model: the buildup most likely meant.
        from cdadt.cases.case import ModelChoice

        bases = installed("complete")
        example = given[0] if given else ModelChoice.name if ModelChoice.name in bases else (bases or ["BASE"])[0]
        fix = SEPARATOR.join([example, *(cls.model_name for cls in found if role(cls) != "complete")])
        raise PluginError(
            f"{base.model_name} is an increment (drag added to a complete model's), not a model a mission can "
            f"fly alone or build on; use it as `{fix}` (complete models: {', '.join(bases) or 'none installed'})"
        )
    for cls in added:
        if role(cls) != "increment":
            raise PluginError(
                f"{cls.model_name} is a complete model, so it cannot be added to {base.model_name}: its drag "
                f"already holds what {base.model_name}'s does, which would count twice; fly one complete model "
                f"as the base and add increments after it (increments: {', '.join(installed('increment')) or 'none'})"
            )


def _installed(records: list[InstalledModel], model_name: str, where: str) -> type[AerodynamicLoads]:
    matches = [r for r in records if r.model_name == model_name]
    if not matches:
        names = sorted({r.model_name for r in records if r.model_name and r.status == "ok"})
        raise PluginError(unknown_model_message(model_name, names, where))
    broken = [r for r in matches if r.status != "ok"]
    if broken:
        raise PluginError(f"loads model {model_name!r}{where} cannot be used: {broken[0].error}")
    return matches[0].model_class  # type: ignore[return-value]


def unknown_model_message(model_name: str, installed: Sequence[str], where: str = "") -> str:
    """Return the sentence for a model name nobody installed: the closest names first, then all.

    Examples
    --------
    >>> from cdadt.plugins import unknown_model_message
    >>> print(unknown_model_message("vortex_latice", ["korn_wave", "vortex_lattice"]))
    no installed loads model is named 'vortex_latice'; did you mean vortex_lattice? installed: korn_wave, vortex_lattice
    """
    close = difflib.get_close_matches(model_name, installed, n=3, cutoff=0.6)
    hint = f"; did you mean {' or '.join(close)}?" if close else ";"
    listed = ", ".join(installed) if installed else "none"
    return f"no installed loads model is named {model_name!r}{where}{hint} installed: {listed}"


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


def distribution_license(dist: metadata.Distribution | None) -> str:
    """Return a distribution's license as one short name: its SPDX expression, or ``"unknown"``.

    Read from the metadata's ``License-Expression``, else a one-line ``License``, else the last
    part of a ``License ::`` classifier.
    """
    if dist is None:
        return "unknown"
    fields = dist.metadata
    stated = (fields.get("License-Expression") or "").strip()
    text = (fields.get("License") or "").strip()
    if not stated and text and "\n" not in text and len(text) <= 40:
        stated = text
    if not stated:
        classifiers = [c for c in fields.get_all("Classifier") or [] if c.startswith("License ::")]
        stated = classifiers[0].rsplit("::", 1)[-1].strip() if classifiers else ""
    return stated or "unknown"


def api_incompatibility(required: tuple[int, int], provided: tuple[int, int] = API_VERSION) -> str | None:
    """Say why a model written for models API ``required`` cannot run on ``provided``, if it cannot.

    A newer major version, or a newer minor version of the same major one, is incompatible; a
    minor release only adds, so an older minor version is not.

    Examples
    --------
    >>> from cdadt.plugins import api_incompatibility
    >>> api_incompatibility((2, 0), (1, 1))
    'written for models API 2.0; this cdadt provides 1.1'
    >>> api_incompatibility((1, 0), (1, 1)) is None
    True
    """
    major, minor = required
    if major > provided[0] or (major == provided[0] and minor > provided[1]):
        return f"written for models API {major}.{minor}; this cdadt provides {provided[0]}.{provided[1]}"
    return None


def _load(manager: pluggy.PluginManager, entry_point: metadata.EntryPoint) -> list[InstalledModel]:
    """Load one entry point and validate what its hook returns; never raises."""
    distribution, version = _distribution(entry_point)
    license_ = distribution_license(getattr(entry_point, "dist", None))
    label = f"{entry_point.name} = {entry_point.value}"
    plugin_id = f"{distribution}:{entry_point.name}"

    def broken(error: str, obj: object = None, status: Status = "broken") -> InstalledModel:
        name = getattr(obj, "model_name", None)
        cls = obj if isinstance(obj, type) and issubclass(obj, AerodynamicLoads) else None
        return InstalledModel(
            model_name=name if isinstance(name, str) and name else None,
            model_class=cls,
            distribution=distribution,
            version=version,
            entry_point=label,
            status=status,
            error=error,
            license=license_,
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
        # The API a model was written for decides first: a newer API's contract is not ours to judge.
        declared = class_problem(obj) or requires_api_problem(obj)
        incompatible = None if declared else api_incompatibility(obj.REQUIRES_API)
        if incompatible:
            records.append(broken(incompatible, obj, status="incompatible"))
            continue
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
                license=license_,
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
