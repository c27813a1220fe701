"""Output paths (``--csv``, ``--plot``, ``--record``) checked before any work, refused by the option's name.

A sweep of sixteen missions whose CSV cannot be written has lost its table; a path is therefore
judged when the command starts: its directory must exist and be writable, the path must not be
a directory or a device, must not be the case file it reads and must not be another output of
the same command.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

__all__ = ["check_distinct", "output_file", "plot_file"]


def output_file(option: str, path: str | os.PathLike[str]) -> Path:
    """Return ``path`` as the file ``option`` will write, or raise :class:`ValueError` saying why it cannot.

    Refused: an empty name, a directory, an existing path that is not a regular file, a
    directory that does not exist, a file or directory that cannot be written.
    """
    text = os.fspath(path)
    if not text.strip():
        raise ValueError(f"{option} needs a file name, got {text!r}")
    if "\0" in text:
        raise ValueError(f"{option} {text!r} is not a file name (it holds a NUL byte)")
    target = Path(text)
    if target.is_dir() or text.endswith(os.sep) or target.name in ("", ".", ".."):
        raise ValueError(f"{option} {text!r} is a directory; give a file name")
    if target.exists() and not target.is_file():
        raise ValueError(f"{option} {text!r} exists and is not a regular file (a device, FIFO or socket)")
    folder = target.parent
    if not folder.is_dir():
        raise ValueError(f"{option} {text!r}: the directory {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK) or (target.exists() and not os.access(target, os.W_OK)):
        raise ValueError(f"{option} {text!r} cannot be written (permission denied)")
    return target


def plot_file(option: str, path: str | os.PathLike[str]) -> Path:
    """Return the file a figure will be written to (``.png`` added to a name without a suffix), checked.

    A suffix no matplotlib backend writes is refused, naming the formats that are.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    target = output_file(option, path)
    if not target.suffix:
        target = output_file(option, target.with_name(target.name + ".png"))
    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    suffix = target.suffix[1:].lower()
    if suffix not in formats:
        raise ValueError(
            f"{option} {os.fspath(path)!r}: unknown figure format {suffix!r}; use one of {', '.join(sorted(formats))}"
        )
    return target


def check_distinct(named: Sequence[tuple[str, Path | str | None]]) -> None:
    """Refuse two of ``named`` (option, path) that are one file: an output overwriting an input or another output."""
    seen: dict[Path, str] = {}
    for option, path in named:
        if path is None:
            continue
        resolved = Path(path).resolve()
        if resolved in seen:
            raise ValueError(f"{option} {os.fspath(path)!r} is the file {seen[resolved]} names too; give each its own")
        seen[resolved] = option
