"""Provenance: what a result was computed with, recorded beside the result.

Every ``--json`` document of ``cdadt run``, ``optimize``, ``sweep`` and ``check`` carries a
``provenance`` object, and the OpenMDAO records they write hold the same object as metadata (an
option of the root model, read with ``om.CaseReader(path).list_model_options()``; see
:mod:`cdadt.adapter.drivers.provenance_record`). Its keys:

``cdadt``
    This distribution's version.
``models_api``
    :data:`cdadt.models.API_VERSION` as ``"major.minor"``.
``packages``
    The versions of Python, numpy, SciPy, OpenMDAO, OpenConcept and JAX (``None`` when not
    installed).
``plugins``
    One entry per model distribution used: ``distribution``, ``version``, ``license``, the
    ``models`` it provided to this result, and the installed versions of its own requirements
    (``dependencies``: a plugin's engine, such as optvl, changes its numbers too).
``model``
    The model flown: ``name`` (``vortex_lattice+korn_wave`` for a buildup), the base's ``options``
    and every part with its options (``parts``); ``None`` for ``check``, which names its models
    in ``plugins``.
``case_hash``
    ``sha256:`` and the SHA-256 of the resolved case (the aircraft data with the overrides applied,
    the mission, the solver, the model and the ``[optimize]`` and ``[sweep]`` sections; not the
    file's path or title), so that two runs of the same case from different files agree.
``command``
    The command line, as typed (``cdadt run --model vortex_lattice``).
``utc_time``
    When the result was started, ISO 8601 in UTC.

:data:`NUMERIC_KEYS` are the keys that can change a result's numbers: a resumed sweep whose
provenance differs in any of them from its record's is refused
(:func:`provenance_differences` names what changed).

Standard library only: versions are read from the installed distributions' metadata, so nothing
is imported to learn its version.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import platform
import re
import shlex
import sys
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from importlib import metadata
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cdadt.cases import Case

__all__ = [
    "NUMERIC_KEYS",
    "PACKAGES",
    "build_provenance",
    "case_hash",
    "conformance_statement",
    "provenance_differences",
]

PACKAGES: tuple[str, ...] = ("python", "numpy", "scipy", "openmdao", "openconcept", "jax")
"""The packages whose versions every provenance records (a plugin's own are in its entry)."""

NUMERIC_KEYS: tuple[str, ...] = ("cdadt", "models_api", "packages", "plugins", "model", "case_hash")
"""The provenance keys that can change a result's numbers; ``command`` and ``utc_time`` cannot."""


def build_provenance(
    case: Case | None = None,
    *,
    models: Iterable[tuple[str, str]] = (),
    command: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Return the provenance of a result computed now, from ``case`` or of the ``models`` checked.

    Parameters
    ----------
    case : Case, optional
        The case flown (``run``, ``optimize``, ``sweep``): gives ``model``, ``case_hash`` and
        the plugins, found through discovery by the model's part names.
    models : iterable of (model_name, distribution)
        Models used without a case (``check``); a buildup's name and distributions are joined by
        ``+``. Read from the distributions' metadata only: no plugin is imported.
    command : sequence of str, optional
        The arguments after ``cdadt`` (default: this process's ``sys.argv[1:]``).

    Returns
    -------
    dict
        The keys listed in the module docstring; JSON-serializable.
    """
    from cdadt import __version__
    from cdadt.models import API_VERSION

    used: dict[str, list[str]] = {}
    if case is not None:
        for name, distribution in _case_distributions(case):
            used.setdefault(distribution, []).append(name)
    for name, distributions in models:
        # Without discovery a buildup's parts cannot be told apart: each distribution lists it whole.
        for distribution in dict.fromkeys(filter(None, distributions.split("+"))):
            if name not in used.setdefault(distribution, []):
                used[distribution].append(name)
    arguments = list(sys.argv[1:] if command is None else command)
    return {
        "cdadt": __version__,
        "models_api": ".".join(map(str, API_VERSION)),
        "packages": {name: _version(name) for name in PACKAGES},
        "plugins": [_plugin(distribution, names) for distribution, names in sorted(used.items())],
        "model": None if case is None else _model(case),
        "case_hash": None if case is None else case_hash(case),
        "command": shlex.join(["cdadt", *arguments]),
        "utc_time": datetime.now(UTC).isoformat(timespec="seconds"),
    }


def case_hash(case: Case) -> str:
    """Return ``sha256:`` and the SHA-256 of the resolved case: what it flies, not where it was read.

    Examples
    --------
    >>> from cdadt.cases import load_case
    >>> from cdadt.provenance import case_hash
    >>> case_hash(load_case()) == case_hash(load_case(settings=["title='another name'"]))
    True
    >>> case_hash(load_case()) == case_hash(load_case(settings=["mission.range_nmi=2000"]))
    False
    """
    resolved = {
        "model": _plain(case.model),
        "mission": _plain(case.mission),
        "solver": _plain(case.solver),
        "aircraft": _plain(case.aircraft_inputs()),
        "optimize": _plain(case.optimize),
        "sweep": _plain(case.sweep),
    }
    text = json.dumps(resolved, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def provenance_differences(recorded: Mapping[str, Any] | None, current: Mapping[str, Any]) -> list[str]:
    """Return what differs between two provenances in :data:`NUMERIC_KEYS`, one phrase each.

    Examples
    --------
    >>> from cdadt.provenance import provenance_differences
    >>> old = {"cdadt": "0.1.0", "packages": {"numpy": "1.26.4"}, "case_hash": "sha256:aa"}
    >>> provenance_differences(old, {**old, "cdadt": "0.2.0", "packages": {"numpy": "2.0.0"}})
    ['cdadt: was 0.1.0, now 0.2.0', 'numpy: was 1.26.4, now 2.0.0']
    """
    if not recorded:
        return ["the record holds no provenance (it was written by a cdadt that did not record one)"]
    found: list[str] = []
    for key in NUMERIC_KEYS:
        old, new = recorded.get(key), current.get(key)
        if old == new:
            continue
        if key == "packages":
            found += _changed_versions(old or {}, new or {})
        elif key == "plugins":
            found += _changed_plugins(old or [], new or [])
        elif key == "model":
            found.append(f"the model: was {_describe_model(old)}, now {_describe_model(new)}")
        elif key == "case_hash":
            found.append(f"the resolved case: was {_short(old)}, now {_short(new)} (its hash)")
        else:
            found.append(f"{key.replace('_', ' ')}: was {old}, now {new}")
    return found


def conformance_statement(provenance: Mapping[str, Any]) -> str:
    """Return the line a plugin's README may state after ``cdadt check`` passed.

    Examples
    --------
    >>> from cdadt.provenance import conformance_statement
    >>> conformance_statement({"cdadt": "0.1.0", "models_api": "1.1"})
    'passes cdadt check (cdadt 0.1.0, models API 1.1)'
    """
    return f"passes cdadt check (cdadt {provenance['cdadt']}, models API {provenance['models_api']})"


# ------------------------------------------------------------------ pieces


def _version(name: str) -> str | None:
    if name == "python":
        return platform.python_version()
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _case_distributions(case: Case) -> list[tuple[str, str]]:
    """Return (part name, distribution) for every part of the case's model, through discovery."""
    from cdadt.plugins import installed_models

    owners = {r.model_name: r.distribution for r in installed_models() if r.model_name}
    return [(name, owners.get(name, "<not installed>")) for name, _ in case.model.parts]


def _plugin(distribution: str, names: list[str]) -> dict[str, Any]:
    from cdadt.plugins import distribution_license

    try:
        dist = metadata.distribution(distribution)
    except (metadata.PackageNotFoundError, ValueError):
        return {"distribution": distribution, "version": None, "license": None, "models": names, "dependencies": {}}
    return {
        "distribution": distribution,
        "version": dist.version,
        "license": distribution_license(dist),
        "models": names,
        "dependencies": _dependencies(dist),
    }


def _dependencies(dist: metadata.Distribution) -> dict[str, str | None]:
    """Return the installed version of each unconditional requirement of ``dist`` (cdadt's aside)."""
    found: dict[str, str | None] = {}
    for requirement in dist.requires or []:
        if re.search(r"\bextra\s*==", requirement):
            continue  # an optional extra's requirement: not what the plugin runs on
        match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", requirement)
        if match and match[1].lower() != "cdadt":
            found[match[1].lower()] = _version(match[1])
    return dict(sorted(found.items()))


def _model(case: Case) -> dict[str, Any]:
    parts = case.model.parts
    return {
        "name": "+".join(name for name, _ in parts),
        "options": _plain(case.model.options),
        "parts": [{"name": name, "options": _plain(options)} for name, options in parts],
    }


def _plain(value: Any) -> Any:
    """Return ``value`` as JSON's types: dataclasses and mappings as dicts, sequences as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Mapping):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return repr(value)


def _changed_versions(old: Mapping[str, Any], new: Mapping[str, Any], owner: str = "") -> list[str]:
    suffix = f" (for {owner})" if owner else ""
    return [
        f"{name}{suffix}: was {old.get(name)}, now {new.get(name)}"
        for name in sorted(set(old) | set(new))
        if old.get(name) != new.get(name)
    ]


def _changed_plugins(old: Sequence[Mapping[str, Any]], new: Sequence[Mapping[str, Any]]) -> list[str]:
    before = {entry.get("distribution"): entry for entry in old}
    after = {entry.get("distribution"): entry for entry in new}
    found: list[str] = []
    for name in sorted(set(before) | set(after), key=str):
        if name not in after:
            found.append(f"{name} {before[name].get('version')}: was used, now is not")
        elif name not in before:
            found.append(f"{name} {after[name].get('version')}: was not used, now is")
        else:
            was, now = before[name], after[name]
            if was.get("version") != now.get("version"):
                found.append(f"{name}: was {was.get('version')}, now {now.get('version')}")
            found += _changed_versions(was.get("dependencies") or {}, now.get("dependencies") or {}, name)
    return found


def _describe_model(model: Mapping[str, Any] | None) -> str:
    if not model:
        return "none"
    parts = [
        part["name"] + (f" {json.dumps(part['options'], sort_keys=True)}" if part.get("options") else "")
        for part in model.get("parts", [])
    ]
    return " + ".join(parts) or str(model.get("name"))


def _short(digest: Any) -> str:
    return str(digest)[:19] if digest else "none"
