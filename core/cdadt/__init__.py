"""cdadt: aerodynamic loads models with exact derivatives, for OpenConcept sizing missions.

``import cdadt`` is cheap and loads no plugin: the models API lives in :mod:`cdadt.models`,
discovery in :mod:`cdadt.plugins`, the OpenMDAO adapter in :mod:`cdadt.adapter` and the
conformance suite in :mod:`cdadt.conformance`.
"""

from __future__ import annotations

from importlib import metadata
from typing import Any

try:
    __version__ = metadata.version("cdadt")
except metadata.PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = ["__version__", "hookimpl"]


def __getattr__(name: str) -> Any:
    # The marker lives with the hook specification; importing it here on demand keeps
    # `import cdadt` free of pluggy for callers that only want the version.
    if name == "hookimpl":
        from cdadt.hookspecs import hookimpl

        return hookimpl
    raise AttributeError(f"module 'cdadt' has no attribute {name!r}")
