# SPDX-License-Identifier: GPL-3.0-or-later
"""Entry point of cdadt-openavl: contributes :class:`~cdadt_openavl.loads.OpenAVLLoads`."""

from cdadt import hookimpl
from cdadt_openavl.loads import OpenAVLLoads


@hookimpl
def cdadt_models() -> list[type[OpenAVLLoads]]:
    """Return the models this distribution provides."""
    return [OpenAVLLoads]
