"""What ``cdadt check`` checks: the installed models and their declared variants, broken plugins included.

The plugins are loaded in a worker process (:mod:`cdadt.conformance._worker`), as the checks are,
so a plugin whose import crashes its process is reported instead of ending ``cdadt check``.
:func:`ended_how` and :func:`stderr_tail` say how a worker process ended, for these reports and
:mod:`cdadt.conformance.isolation`'s.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import metadata
from typing import Any

__all__ = ["WORKER", "Target", "discover", "ended_how", "stderr_tail"]

WORKER = (sys.executable, "-m", "cdadt.conformance._worker")
"""The command that starts a worker process, before its arguments."""


@dataclass(frozen=True)
class Target:
    """A model to check: where it comes from, and why it cannot be checked if it cannot."""

    model: str
    distribution: str
    entry_point: str | None = None
    load_error: str | None = None
    options: tuple[str, ...] = ()
    case: str | None = None


def _list(entry_point: str | None = None, timeout: float = 300.0) -> tuple[list[dict[str, Any]] | None, str]:
    """Ask a worker for the installed models; return ``(records, "")`` or ``(None, why it failed)``."""
    command = [*WORKER, "--list"] + ([] if entry_point is None else ["--entry-point", entry_point])
    try:
        completed = subprocess.run(
            command, capture_output=True, text=True, timeout=timeout, check=False, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired:
        return None, f"listing the models did not finish in {timeout:g} s"
    for line in completed.stdout.splitlines():
        try:
            message = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(message, dict) and message.get("event") == "models":
            return message["models"], ""
    return None, f"listing the models {ended_how(completed.returncode)}{stderr_tail(completed.stderr)}"


def discover(names: Sequence[str] = (), variants: bool = True) -> list[Target]:
    """Return what to check: ``names``, or every installed model; broken plugins included as failures.

    With ``variants``, each model is followed by one target per configuration of its
    ``CHECK_OPTIONS`` (a worker of its own each, so they can run at once with ``jobs``).

    A name of models joined by ``+`` is a composite, resolved (and its parts' problems
    reported) by the worker. With ``names``, a plugin that failed to load (and so has no model
    name) is included only when some name is not found, since it may be the plugin meant to
    provide it.

    The plugins are loaded in a worker too, so one whose import crashes its process is reported
    rather than ending ``cdadt check``; if that happens, each entry point is listed on its own
    to find which.
    """
    records, why = _list()
    if records is None:
        records = []
        for entry_point in {ep.value: ep for ep in metadata.entry_points(group="cdadt")}.values():
            found, problem = _list(entry_point.value)
            if found is None:
                dist = getattr(entry_point, "dist", None)
                records.append(
                    {
                        "model_name": None,
                        "distribution": dist.metadata["Name"] if dist is not None else "<unknown>",
                        "status": "broken",
                        "error": problem or why,
                        "entry_point": f"{entry_point.name} = {entry_point.value}",
                        "entry_point_value": entry_point.value,
                    }
                )
            else:
                records.extend(found)
    targets = []
    for record in records:
        label = record["model_name"] or f"({record['entry_point']})"
        if names and record["model_name"] not in names:
            continue
        error = None if record["status"] == "ok" else record["error"]
        targets.append(Target(label, record["distribution"], record["entry_point_value"], error))
        for variant in record.get("check_options", []) if variants and error is None else []:
            options = tuple(f"{name}={json.dumps(value)}" for name, value in variant.items())
            targets.append(Target(label, record["distribution"], record["entry_point_value"], None, options))
    installed = sorted({r["model_name"] for r in records if r["model_name"] and r["status"] == "ok"})
    missing = [name for name in names if not any(r["model_name"] == name for r in records)]
    # A composite (a+b) is resolved by the worker, through the same get_model as every caller.
    for name in [name for name in missing if "+" in name]:
        by_name = {r["model_name"]: r["distribution"] for r in records if r["model_name"]}
        distributions = dict.fromkeys(by_name.get(part, "?") for part in name.split("+"))
        targets.append(Target(name, "+".join(distributions)))
    missing = [name for name in missing if "+" not in name]
    unnamed = [r for r in records if r["model_name"] is None]
    for name in missing:
        from cdadt.plugins import unknown_model_message  # words only: discovery itself runs in a worker

        hint = f"; {len(unnamed)} plugin(s) failed to load, reported below" if unnamed else ""
        targets.append(Target(name, "", None, unknown_model_message(name, installed) + hint))
    if missing:
        # A plugin that failed to load may be the one meant to provide a missing name.
        for record in unnamed:
            label = f"({record['entry_point']})"
            targets.append(Target(label, record["distribution"], record["entry_point_value"], record["error"]))
    return targets


def ended_how(returncode: int) -> str:
    """Return how a process with ``returncode`` ended: the signal that killed it, or its exit code."""
    if returncode < 0:
        try:
            name = signal.Signals(-returncode).name
        except ValueError:
            name = f"signal {-returncode}"
        return f"was killed by {name} (signal {-returncode})"
    return f"exited with code {returncode} before finishing"


def stderr_tail(stderr: str, lines: int = 3) -> str:
    """Return where a crashed worker was (faulthandler's innermost frames) or its last output lines."""
    text = stderr.splitlines()
    for index, line in enumerate(text):
        if "most recent call first" in line:
            following = text[index + 1 : index + 1 + lines]
            frames = [frame.strip() for frame in following if frame.strip().startswith("File")]
            if frames:
                return "; innermost frames: " + " <- ".join(frames)
    kept = [line.strip() for line in text if line.strip()][-lines:]
    return ("; last output: " + " | ".join(kept)) if kept else ""
