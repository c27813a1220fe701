"""The worker processes' protocol channel: a private copy of stdout, the rest sent to stderr."""

from __future__ import annotations

import os
import sys
from typing import IO


def protocol_stream() -> IO[str]:
    """Return a private copy of stdout for the protocol, and point fd 1 at stderr for everyone else."""
    sys.stdout.flush()
    stream = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    return stream
