"""OpenConcept's CFM56 engine surrogate, the same trained deck on every machine.

The mission's CFM56 deck is an OpenMDAO ``KrigingSurrogate`` whose trained weights OpenConcept
caches in its own package directory. Left to itself, the first mission in an environment trains
it (about 45 s): an optimizer chooses the hyper-parameters, and what it finds depends on the
machine and even on the BLAS thread count (B738 MTOW 78,344.93 kg trained with two threads,
78,345.25 kg with one, 78,345.11 on another machine).

cdadt therefore ships the trained deck (``cfm56_deck.npz`` beside this module: per output the
hyper-parameters, the Kriging weights and the normalized training data, about 100 kB) and writes
it into OpenConcept's cache in OpenMDAO's training-cache format before a mission is set up, so
that every machine flies the same engine. The deck was trained once, with one BLAS thread, on
OpenConcept 1.2.6's CFM56 data (MIT licence, as OpenConcept); :func:`export_engine_deck` wrote it.
The SVD factors OpenMDAO also caches serve only its error estimate, which the mission does not
ask for; they are recomputed from the shipped hyper-parameters.

Should OpenConcept's engine data ever differ from what the deck was trained on, the shipped deck
does not apply: :func:`prepare_engine_surrogate` then lets OpenConcept train its own, after one
progress line that says the published numbers will not be reproduced.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import sys
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO

import numpy as np
import openconcept
import openmdao.api as om
import scipy.linalg
from openconcept.propulsion import CFM56

__all__ = [
    "DECK_PATH",
    "cache_directory",
    "engine_surrogate_trained",
    "export_engine_deck",
    "install_engine_deck",
    "prepare_engine_surrogate",
    "shipped_deck_installed",
    "stdout_to_file",
]

DECK_PATH = Path(__file__).with_name("cfm56_deck.npz")
"""The shipped trained CFM56 deck."""

_INPUTS = ("throttle", "fltcond|h", "fltcond|M")
_CACHES = {"thrust": "cfm56thrust_trained.zip", "fuel_flow": "cfm56fuelburn_trained.zip", "T4": "cfm56T4_trained.zip"}
"""The deck's outputs and the cache file OpenConcept 1.2 trains each into."""

_SHIPPED_FIELDS = ("X", "Y", "X_mean", "Y_mean", "X_std", "Y_std", "thetas", "alpha", "sigma2", "hash")
"""What the shipped deck holds of each output's training cache (the rest follows from these)."""

_NUGGET = 10.0 * np.finfo(np.double).eps
"""``KrigingSurrogate``'s default nugget, which OpenConcept's deck uses."""


def cache_directory() -> Path:
    """Return the directory, inside OpenConcept's package, where the trained CFM56 surrogate is cached."""
    return Path(openconcept.__path__[0]) / "propulsion" / "empirical_data" / "cfm56"


def _training_hashes() -> dict[str, str]:
    # The hash KrigingSurrogate stores with a cache and compares with the data it is handed.
    deck = CFM56(num_nodes=1)
    x = np.column_stack([np.asarray(deck.options[f"train_{name}"], dtype=float) for name in _INPUTS])
    hashes = {}
    for output in _CACHES:
        y = np.asarray(deck.options[f"train_{output}"], dtype=float).reshape(-1, 1)
        digest = hashlib.md5(usedforsecurity=False)  # a content hash, as OpenMDAO's; not security
        digest.update(x.flatten())
        digest.update(y.flatten())
        hashes[output] = digest.hexdigest()
    return hashes


def _read(path: Path, fields: tuple[str, ...]) -> dict[str, np.ndarray] | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            return {field: np.array(data[field]) for field in fields}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile):
        return None


def _shipped_deck() -> dict[str, dict[str, np.ndarray]]:
    with np.load(DECK_PATH, allow_pickle=False) as data:
        return {output: {field: np.array(data[f"{output}.{field}"]) for field in _SHIPPED_FIELDS} for output in _CACHES}


def _deck_applies(deck: dict[str, dict[str, np.ndarray]]) -> bool:
    hashes = _training_hashes()
    return all(str(deck[output]["hash"]) == hashes[output] for output in _CACHES)


def engine_surrogate_trained(directory: Path | None = None) -> bool:
    """Return whether the cache in ``directory`` (default :func:`cache_directory`) needs no training.

    True when every CFM56 cache file exists and was made from the engine deck's current data
    (its stored hash is theirs), which is when OpenMDAO's ``KrigingSurrogate`` loads it instead of
    training: the shipped deck once installed, or a deck OpenConcept trained itself.
    """
    directory = cache_directory() if directory is None else Path(directory)
    hashes = _training_hashes()
    for output, filename in _CACHES.items():
        cached = _read(directory / filename, ("hash",))
        if cached is None or str(cached["hash"]) != hashes[output]:
            return False
    return True


def shipped_deck_installed(directory: Path | None = None) -> bool:
    """Return whether the cache in ``directory`` (default :func:`cache_directory`) holds cdadt's shipped deck."""
    directory = cache_directory() if directory is None else Path(directory)
    return _holds_shipped_deck(directory, _shipped_deck())


def _holds_shipped_deck(directory: Path, deck: dict[str, dict[str, np.ndarray]]) -> bool:
    for output, filename in _CACHES.items():
        cached = _read(directory / filename, ("hash", "thetas", "alpha"))
        if cached is None or any(not np.array_equal(cached[key], deck[output][key]) for key in cached):
            return False
    return True


def _stored_uncompressed(directory: Path) -> bool:
    # A cache written deflated (by an earlier cdadt) holds the same numbers but loads slower.
    try:
        for filename in _CACHES.values():
            with zipfile.ZipFile(directory / filename) as archive:
                if any(member.compress_type != zipfile.ZIP_STORED for member in archive.infolist()):
                    return False
    except (OSError, zipfile.BadZipFile):
        return False
    return True


def _svd_factors(fields: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    # The factors of the correlation matrix that OpenMDAO caches for its RMSE estimate, formed
    # as its training forms them (Gaussian correlation, nugget on the diagonal, gesvd, Tikhonov).
    X, thetas = fields["X"], fields["thetas"]
    squared = np.square(X[:, None, :] - X[None, :, :])
    R = np.exp(-squared @ thetas)
    R[np.diag_indices_from(R)] = 1.0 + _NUGGET
    U, S, Vh = scipy.linalg.svd(R, lapack_driver="gesvd")
    h = 1e-8 * S[0]
    return {"U": U, "S_inv": S / (S**2 + h**2), "Vh": Vh}


def _write_atomically(path: Path, arrays: dict[str, np.ndarray]) -> None:
    # Another process (an MPI rank, a parallel test) may be reading the cache: replace, never truncate.
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "wb") as file:
            # Stored, not deflated: every engine of every mission loads the cache (about 6 MB per
            # output, 36 loads a mission), and inflating it cost about 0.35 s a mission.
            np.savez(file, **arrays)
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def install_engine_deck(directory: Path | None = None) -> bool:
    """Write the shipped deck into OpenConcept's cache unless it holds it already; return whether it wrote.

    Parameters
    ----------
    directory : Path, optional
        The cache directory; default :func:`cache_directory`.

    Returns
    -------
    bool
        False when the cache already holds the shipped deck as cdadt writes it (uncompressed),
        or when OpenConcept's engine data are not those the deck was trained on (nothing is
        written then).
    """
    directory = cache_directory() if directory is None else Path(directory)
    deck = _shipped_deck()
    if (_holds_shipped_deck(directory, deck) and _stored_uncompressed(directory)) or not _deck_applies(deck):
        return False
    for output, filename in _CACHES.items():
        fields = deck[output]
        arrays = {
            "n_samples": np.int64(fields["X"].shape[0]),
            "n_dims": np.int64(fields["X"].shape[1]),
            **fields,
            **_svd_factors(fields),
        }
        _write_atomically(directory / filename, arrays)
    return True


def export_engine_deck(directory: Path, path: Path = DECK_PATH) -> None:
    """Write the deck trained into ``directory``'s cache files to ``path``, as cdadt ships it.

    For maintainers: retrain in a fresh environment with one BLAS thread
    (``OPENBLAS_NUM_THREADS=1``, so that the result is the one a single-threaded machine gets),
    then export. Every published number follows the shipped deck, so changing it changes them.
    """
    arrays = {}
    for output, filename in _CACHES.items():
        fields = _read(Path(directory) / filename, _SHIPPED_FIELDS)
        if fields is None:
            raise FileNotFoundError(f"{Path(directory) / filename}: no trained CFM56 cache to export")
        arrays.update({f"{output}.{field}": value for field, value in fields.items()})
    with open(path, "wb") as file:  # a file object: np.savez would append ".npz" to a name
        np.savez_compressed(file, **arrays)


def _flush_c_stdio() -> None:
    # C's stdout buffer would otherwise reach the terminal after file descriptor 1 is restored.
    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def stdout_to_file() -> Iterator[IO[str]]:
    """Send standard output, Python's and file descriptor 1 (C, Fortran), to a temporary file.

    Yields
    ------
    file
        The temporary file, open for reading back while the block runs.
    """
    sys.stdout.flush()
    _flush_c_stdio()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+") as log:
        os.dup2(log.fileno(), 1)
        try:
            with contextlib.redirect_stdout(log):
                yield log
        finally:
            log.flush()
            _flush_c_stdio()
            os.dup2(saved, 1)
            os.close(saved)


def _train() -> None:
    # A one-node problem with the deck alone: its first compute trains and writes the caches.
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("engine", CFM56(num_nodes=1))
    problem.setup()
    problem.run_model()


def prepare_engine_surrogate(progress: Callable[[str], None] | None = None) -> bool:
    """Make OpenConcept's CFM56 cache ready for a mission; return whether OpenConcept had to train it.

    Installs the shipped deck (:func:`install_engine_deck`). Only when OpenConcept's engine data
    are not those it was trained on, and the cache holds no deck for them, does OpenConcept train
    its own, quietly, after one progress line.

    Parameters
    ----------
    progress : callable, optional
        Called with the one line saying what is happening, before training starts.

    Raises
    ------
    RuntimeError
        If training fails; the message ends with the last lines of the training log.
    """
    install_engine_deck()
    if engine_surrogate_trained():
        return False
    if progress is not None:
        progress(
            "training OpenConcept's CFM56 engine surrogate (its engine data are not those cdadt's deck was "
            "trained on, so results will differ from the published ones; about a minute) ..."
        )
    with stdout_to_file() as log:
        try:
            _train()
        except Exception as exc:
            log.flush()
            log.seek(0)
            tail = " | ".join(line.strip() for line in log.read().splitlines()[-5:] if line.strip())
            raise RuntimeError(f"training OpenConcept's CFM56 engine surrogate failed: {exc}; log: {tail}") from exc
    return True
