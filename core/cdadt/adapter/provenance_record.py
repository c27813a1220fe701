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

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import openmdao.api as om

__all__ = ["record_provenance", "recorded_provenance"]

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
