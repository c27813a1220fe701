# SPDX-License-Identifier: GPL-3.0-or-later
"""One request to a :class:`~cdadt_openavl.lattice.engine.LatticeEngine`: its lock, the Fortran output and its verdict.

A :class:`Session` holds the engine's busy-lock, captures what Fortran prints (file descriptor 1)
while the solver for the request is prepared and run, and turns a failure message optvl, AVL or
LAPACK printed instead of raising into a :class:`~cdadt_openavl.lattice.errors.LatticeError`.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

from .errors import LatticeError
from .loading import LIBS_LINK, remove_stale_link

if TYPE_CHECKING:
    from .engine import LatticeEngine, _Slot
    from .inputs import HalfWing

__all__ = ["Session"]

# Messages optvl/AVL/LAPACK print instead of raising.
_FAILURE_MARKERS = (
    "Cannot trim",
    "Trim convergence failed",
    "Array overflow",
    "DGETRF",
    "parameter number",
    "NaN",
    "Error",
    "ERROR",
    "***",
)


class Session:
    """Context: busy-lock, Fortran output capture, solver prepared for one request."""

    def __init__(self, engine: LatticeEngine, wing: HalfWing, mach: float, nchord: int, nspan: int) -> None:
        self._engine = engine
        self._args = (wing, mach, nchord, nspan)

    def __enter__(self) -> _Slot:
        engine = self._engine
        if not engine._busy.acquire(blocking=False):
            raise LatticeError("LatticeEngine is already in use (it is not thread-safe)")
        try:
            if self._args[2:] not in engine._slots:  # a solver will be built: outside the capture
                stale = remove_stale_link(LIBS_LINK)
                if stale is not None:
                    warnings.warn(
                        f"removed the stale symbolic link {LIBS_LINK} -> {stale} (its target no longer "
                        "exists), left behind by an optvl process that did not exit normally",
                        RuntimeWarning,
                        stacklevel=4,
                    )
            engine._capture.__enter__()
            try:
                return engine._slot_for(*self._args)
            except BaseException:
                engine._capture.__exit__(None, None, None)
                raise
        except BaseException:
            engine._busy.release()
            raise

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        engine = self._engine
        try:
            engine._capture.__exit__(None, None, None)
            text = engine._capture.text.strip()
        finally:
            engine._busy.release()
        if text and exc is None:
            bad = [m for m in _FAILURE_MARKERS if m in text]
            if bad:
                # The solver's state after such a message is unknown: retire it.
                engine._slots.pop(self._args[2:], None)
                raise LatticeError(f"optvl reported a failure: {text[:500]}")
            # Normal runs print nothing: unknown output is surfaced, not swallowed.
            warnings.warn(f"unexpected optvl output: {text[:500]}", RuntimeWarning, stacklevel=3)
        if text and exc is not None and isinstance(exc, LatticeError):
            exc.args = (f"{exc.args[0] if exc.args else ''} [optvl output: {text[:500]}]",)
