"""The one hook a model distribution implements.

A distribution declares an entry point in the group ``cdadt`` pointing at a module (or object)
with a ``cdadt_models`` hook implementation::

    # pyproject.toml
    [project.entry-points.cdadt]
    my_models = "my_package.plugin"

    # my_package/plugin.py
    from cdadt import hookimpl

    @hookimpl
    def cdadt_models():
        return [MyLoads]
"""

from __future__ import annotations

from collections.abc import Sequence

import pluggy

from cdadt.models.loads import AerodynamicLoads

PROJECT = "cdadt"
"""The pluggy project name, which is also the entry-point group."""

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def cdadt_models() -> Sequence[type[AerodynamicLoads]]:
    """Return the :class:`~cdadt.models.AerodynamicLoads` subclasses this plugin contributes."""
    raise NotImplementedError  # a specification: pluggy never calls this body
