"""Provenance in OpenMDAO records: an option of the root model, which every recorder writes.

OpenMDAO records the options of every system when a recorded problem runs (its ``system_metadata``
table), so a provenance declared as an option of the root model is in the record and can be read
back anywhere, with OpenMDAO alone::

    import openmdao.api as om
    options = om.CaseReader("sweep.db").list_model_options(out_stream=None)["root"]
    options["provenance"]          # the dict of cdadt.provenance.build_provenance
    options["provenance_history"]  # a sweep record's: every run segment's, oldest first
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import openmdao.api as om

from cdadt.cases import Case, CaseError
from cdadt.provenance import build_provenance, provenance_differences

__all__ = ["record_provenance", "recorded_provenance", "resume_provenance"]

OPTION = "provenance"
"""The root model's option holding the provenance of the run that wrote the record."""

HISTORY_OPTION = "provenance_history"
"""The root model's option holding every earlier provenance a record carries (a resumed sweep's)."""


def record_provenance(
    problem: om.Problem, provenance: Mapping[str, Any] | None, history: Sequence[Mapping[str, Any]] = ()
) -> None:
    """Declare ``provenance`` (and a ``history`` of them, if any) as recordable root-model options.

    Call before the problem runs; does nothing for ``provenance=None``.
    """
    if provenance is None:
        return
    options = problem.model.options
    options.declare(OPTION, default=dict(provenance), types=dict, recordable=True, desc="what produced this record")
    if history:
        options.declare(
            HISTORY_OPTION, default=[dict(entry) for entry in history], types=list, recordable=True, desc="run segments"
        )


def recorded_provenance(path: str | Path) -> tuple[bool, dict[str, Any] | None]:
    """Return whether the record at ``path`` holds any driver case, and its provenance (``None`` if none).

    A record that cannot be opened (cut short while it was created) holds no case.
    """
    try:
        reader = om.CaseReader(str(path))
        has_cases = bool(reader.list_cases("driver", recurse=False, out_stream=None))
        options = reader.list_model_options(out_stream=None) if has_cases else {}
    except Exception:
        return False, None
    provenance = options.get("root", {}).get(OPTION)
    return has_cases, dict(provenance) if isinstance(provenance, Mapping) else None


def resume_provenance(
    record: Path,
    case: Case,
    segments: Sequence[Path],
    *,
    command: Sequence[str] | None = None,
    force: bool = False,
    say: Callable[[str], None] | None = None,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Return the provenance of a run resuming ``record``, and the provenance of each earlier segment.

    Parameters
    ----------
    record : Path
        The record being resumed (for messages).
    case : Case
        The case the resumed run flies.
    segments : sequence of Path
        The record's earlier run segments; one cut short before its first point is left out.
    command : sequence of str, optional
        The command line, for the provenance.
    force : bool
        Go on (saying so through ``say``) when a segment's provenance differs.
    say : callable, optional
        Called with the line saying what a forced resume went on despite.

    Raises
    ------
    CaseError
        When a segment was flown with a provenance that differs from this run's in what changes
        numbers (:data:`cdadt.provenance.NUMERIC_KEYS`), naming each difference, unless ``force``.
    """
    provenance = build_provenance(case, command=command)
    history, changes = [], []
    for path in segments:
        has_cases, recorded = recorded_provenance(path)
        if not has_cases:
            continue  # cut short before its first point: nothing of it is in the record
        history.append(recorded or {})
        changes += [f"{change} ({Path(path).name})" for change in provenance_differences(recorded, provenance)]
    if changes and not force:
        raise CaseError(
            f"--resume {record}: its points were flown with a different provenance, so this run's numbers would "
            f"not be comparable with them: {'; '.join(changes)}. Resume with what it was flown with, or add "
            "--force to go on (the record then holds both provenances)"
        )
    if changes and say is not None:
        say(f"--force: resuming although {'; '.join(changes)}")
    return provenance, history
