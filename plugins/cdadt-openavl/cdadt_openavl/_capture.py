# SPDX-License-Identifier: GPL-3.0-or-later
"""File-descriptor level capture of output written by compiled code.

Fortran (and LAPACK's ``xerbla``) write straight to file descriptors 1 and 2, so
``contextlib.redirect_stdout`` sees none of it. :class:`FdCapture` points both
descriptors at one temporary file for the duration of a ``with`` block.

gfortran buffers unit 6 when stdout is not a terminal, and the
``GFORTRAN_UNBUFFERED_PRECONNECTED`` switch only works if set before libgfortran is
loaded, which numpy's wheel already does at ``import numpy``. So the capture also
flushes every loaded libgfortran (``_gfortran_flush_i4(NULL)`` flushes all units) on
entry, so older output goes to the real stdout, and before restoring, so Fortran's
output lands in the capture.

The redirect is process-wide: it is not thread-safe, and anything else the process
prints inside the block (from any thread) is captured too.
"""

from __future__ import annotations

import ctypes
import os
import sys
import tempfile
from collections.abc import Callable
from types import TracebackType

__all__ = ["FdCapture", "gfortran_flushers"]

_FDS = (1, 2)


def gfortran_flushers() -> list[Callable[[], None]]:
    """Flush functions for every libgfortran copy mapped into this process (Linux).

    Returns an empty list where ``/proc/self/maps`` is unavailable; capture then
    relies on ``GFORTRAN_UNBUFFERED_PRECONNECTED`` alone.
    """
    try:
        with open("/proc/self/maps") as maps:
            paths = sorted({line.split()[-1] for line in maps if "libgfortran" in line and "/" in line})
    except OSError:
        return []
    flushers: list[Callable[[], None]] = []
    noload = getattr(os, "RTLD_NOLOAD", 4)
    for path in paths:
        try:
            # Already loaded: NOLOAD returns the existing handle and never maps a new copy.
            lib = ctypes.CDLL(path, mode=noload)
            flush = lib._gfortran_flush_i4
        except (OSError, AttributeError):
            continue
        flush.argtypes = [ctypes.c_void_p]
        flush.restype = None
        flushers.append(lambda f=flush: f(None))
    return flushers


def _flush_python_streams() -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, OSError, ValueError):
            pass


class FdCapture:
    """Reusable context manager that captures descriptors 1 and 2 into a temp file.

    One instance owns one anonymous temporary file, truncated on every entry, so a
    capture costs a few system calls and no file creation.

    Parameters
    ----------
    flushers : list of callables, optional
        Called (no arguments) before redirecting and before restoring, to push out
        output buffered inside compiled libraries. May be replaced later through the
        ``flushers`` attribute.

    Attributes
    ----------
    text : str
        Everything written to fd 1 or fd 2 during the most recent ``with`` block.

    Examples
    --------
    >>> cap = FdCapture()
    >>> with cap:
    ...     os.write(1, b"hidden")
    6
    >>> cap.text
    'hidden'
    """

    def __init__(self, flushers: list[Callable[[], None]] | None = None) -> None:
        self.flushers = list(flushers or [])
        # Anonymous (already unlinked) file: nothing to clean up if the process dies.
        self._file = tempfile.TemporaryFile(mode="w+b")
        self._saved: list[tuple[int, int | None]] = []
        self.text = ""

    def __enter__(self) -> FdCapture:
        if self._saved:
            raise RuntimeError("FdCapture is not re-entrant")
        # Earlier output, Python's and Fortran's, goes to the real streams first.
        _flush_python_streams()
        for flush in self.flushers:
            flush()
        self._file.seek(0)
        self._file.truncate()
        target = self._file.fileno()
        for fd in _FDS:
            try:
                saved: int | None = os.dup(fd)
            except OSError:
                saved = None  # fd was closed (daemonised process): restore by closing
            os.dup2(target, fd)
            self._saved.append((fd, saved))
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Python-level writes made inside the block belong to the capture as well.
        _flush_python_streams()
        for flush in self.flushers:
            flush()
        for fd, saved in reversed(self._saved):
            if saved is None:
                os.close(fd)
            else:
                os.dup2(saved, fd)
                os.close(saved)
        self._saved.clear()
        self._file.seek(0)
        self.text = self._file.read().decode("utf-8", errors="replace")

    def close(self) -> None:
        """Close the temporary file (it has no name on disk, so nothing remains)."""
        self._file.close()
