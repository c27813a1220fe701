# SPDX-License-Identifier: GPL-3.0-or-later
"""How optvl is imported, and what loading its library leaves on disk.

optvl's MExt copies the Fortran library into a fresh temporary directory for every solver and
links the bundled libgfortran at a fixed path; these functions keep the temporary directory off
``sys.path`` while it does, remove what it leaves, and repair the link another process left
dangling.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import tempfile
from collections.abc import Iterator

from .._capture import FdCapture
from .errors import LatticeError

__all__ = ["LIBS_LINK", "cleanup", "load_solver_class", "remove_own_link", "remove_stale_link", "temp_dir_off_sys_path"]

# MExt hard-codes this path (not the temp directory) for the symlink to the bundled libgfortran
# (Linux); the library copies it loads, in the temp directory, look for it there through their
# RPATH only when TMPDIR is /tmp (numpy's wheel has usually loaded a libgfortran of that soname).
LIBS_LINK = "/tmp/optvl.libs"


@contextlib.contextmanager
def temp_dir_off_sys_path() -> Iterator[None]:
    """Hide the temp directory from ``sys.path`` while optvl copies its library there.

    optvl names each library copy after a fresh ``mkdtemp`` directory and refuses it ("tmp
    directory collision") if that name is importable, which it always is when the temp
    directory is on ``sys.path`` (a script or the working directory in /tmp).
    """
    temp = os.path.realpath(tempfile.gettempdir())
    hidden = [(i, entry) for i, entry in enumerate(sys.path) if os.path.realpath(entry or os.getcwd()) == temp]
    for i, _ in reversed(hidden):
        del sys.path[i]
    try:
        yield
    finally:
        for i, entry in hidden:
            sys.path.insert(i, entry)


def load_solver_class() -> type:
    """Import optvl lazily (1-2 s, ~200 MB), asking for unbuffered Fortran units."""
    # Only effective if libgfortran is not loaded yet (numpy's wheel loads one), hence
    # FdCapture also flushes the Fortran units explicitly.
    os.environ["GFORTRAN_UNBUFFERED_PRECONNECTED"] = "y"
    import optvl

    return optvl.OVLSolver


def cleanup(tmp_dirs: list[str], capture: FdCapture) -> None:
    """Remove what optvl's MExt left on disk for our solvers (runs once, at close/exit)."""
    for path in tmp_dirs:
        # MExt normally deletes its package dir right after loading the library; this
        # covers the cases where it did not (e.g. an exception during loading).
        shutil.rmtree(path, ignore_errors=True)
    capture.close()


def remove_own_link(path: str) -> None:
    """Remove the libgfortran link MExt created for this build, now that the library is loaded.

    The link is needed only while the library copy is opened. Left in place until exit, it
    outlives every process that dies without cleaning up (SIGTERM, SIGKILL, the OOM killer) and,
    once its target is gone (a deleted venv), makes MExt fail in every later process. Another
    process that found it existing and has yet to dlopen retries once (see ``_new_solver``).
    """
    with contextlib.suppress(OSError):
        if os.path.islink(path):
            os.unlink(path)


def remove_stale_link(path: str) -> str | None:
    """Remove a dangling libgfortran link left by another process, or say why it cannot be.

    MExt tests the link with ``os.path.exists``, which is false for a dangling link, then fails
    to create it with ``[Errno 17] File exists``. Returns the removed link's target, else None.

    Raises
    ------
    LatticeError
        When the dangling link cannot be removed (e.g. another user's, in a sticky /tmp).
    """
    if not os.path.islink(path) or os.path.exists(path):
        return None
    try:
        target = os.readlink(path)
        os.unlink(path)
    except FileNotFoundError:
        return None  # removed meanwhile by another process
    except OSError as exc:
        raise LatticeError(
            f"{path} is a stale symbolic link (its target no longer exists, e.g. a deleted virtual "
            f"environment) left by another optvl process, and it cannot be removed here "
            f"({exc.strerror}); optvl cannot build a solver until it is gone: remove it (rm {path})"
        ) from exc
    return target
