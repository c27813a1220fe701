"""First contact: OpenConcept's tqdm hint stays off the terminal; the CFM56 deck is the shipped one, trained nowhere."""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys

import numpy as np
import pytest

from cdadt.adapter.mission import engine_surrogate
from cdadt.adapter.mission.engine_surrogate import (
    DECK_PATH,
    cache_directory,
    engine_surrogate_trained,
    export_engine_deck,
    install_engine_deck,
    prepare_engine_surrogate,
    stdout_to_file,
)


@pytest.mark.slow
def test_importing_the_adapter_prints_nothing():
    completed = subprocess.run(
        [sys.executable, "-c", "import cdadt.adapter"], capture_output=True, text=True, check=False
    )
    assert completed.returncode == 0, completed.stderr
    assert (completed.stdout, completed.stderr) == ("", "")


def print_everywhere(text: str) -> None:
    """Write ``text`` the three ways a library writes to standard output: Python, fd 1, C stdio."""
    print(f"python {text}")
    os.write(1, f"fd {text}\n".encode())
    libc = ctypes.CDLL(None)
    libc.printf(f"c {text}\n".encode())  # buffered in C's stdio, flushed later


def test_stdout_to_file_catches_python_fd_and_c_output(capfd):
    with stdout_to_file():
        print_everywhere("inside")
    assert capfd.readouterr().out == ""  # C's buffer included: flushed into the file, not after
    with stdout_to_file() as log:
        print_everywhere("again")
        sys.stdout.flush()
        ctypes.CDLL(None).fflush(None)
        log.seek(0)
        held = log.read()
    assert {"python again", "fd again", "c again"} <= set(held.split("\n"))
    print("after")
    assert capfd.readouterr().out == "after\n"


def test_an_untrained_surrogate_is_trained_with_one_progress_line_and_no_output(monkeypatch, capfd):
    # Forced: the shared cache stays trained, so a fake training stands in for OpenConcept's, and
    # prints its "log" natively as SciPy's optimizer does.
    monkeypatch.setattr(engine_surrogate, "engine_surrogate_trained", lambda directory=None: False)
    monkeypatch.setattr(engine_surrogate, "_train", lambda: print_everywhere("iteration log"))
    lines = []
    assert prepare_engine_surrogate(lines.append) is True
    assert len(lines) == 1 and "training OpenConcept's CFM56 engine surrogate" in lines[0]
    assert capfd.readouterr().out == ""


def test_a_failed_training_says_so_with_its_log(monkeypatch):
    def fails():
        print_everywhere("step 7")
        raise ValueError("Kriging Hyper-parameter optimization failed")

    monkeypatch.setattr(engine_surrogate, "engine_surrogate_trained", lambda directory=None: False)
    monkeypatch.setattr(engine_surrogate, "_train", fails)
    with pytest.raises(RuntimeError, match=r"CFM56 engine surrogate failed: Kriging.*log: .*step 7"):
        prepare_engine_surrogate()


def test_the_cache_is_read_not_written_and_judged_by_its_hash(tmp_path, capfd):
    # In a fresh environment this trains the surrogate (as the first mission would), then does not.
    prepare_engine_surrogate()
    assert engine_surrogate_trained() is True
    assert prepare_engine_surrogate() is False
    assert capfd.readouterr().out == ""
    names = sorted(path.name for path in cache_directory().glob("*_trained.zip"))
    assert len(names) == 3

    # A copy is current; one missing file, or one trained on other data, is not.
    def write(name, digest):
        with open(tmp_path / name, "wb") as file:  # a file object: np.savez would append ".npz" to a name
            np.savez(file, hash=digest)

    for name in names:
        with np.load(cache_directory() / name, allow_pickle=False) as data:
            write(name, data["hash"])
    assert engine_surrogate_trained(tmp_path) is True
    write(names[0], "0" * 32)
    assert engine_surrogate_trained(tmp_path) is False
    (tmp_path / names[0]).write_bytes(b"not a zip file")
    assert engine_surrogate_trained(tmp_path) is False
    (tmp_path / names[0]).unlink()
    assert engine_surrogate_trained(tmp_path) is False


# ------------------------------------------------------------------ the shipped CFM56 deck


def test_the_shipped_deck_is_installed_once_and_loaded_without_training(tmp_path):
    import openmdao.api as om
    from openconcept.propulsion import CFM56

    assert install_engine_deck(tmp_path) is True
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted(engine_surrogate._CACHES.values())
    assert engine_surrogate_trained(tmp_path) is True
    assert install_engine_deck(tmp_path) is False  # already there: nothing written
    assert engine_surrogate._holds_shipped_deck(tmp_path, engine_surrogate._shipped_deck())

    # OpenMDAO's KrigingSurrogate loads the installed file instead of training (which would take
    # ~45 s and print its optimizer's log), and predicts with the shipped hyper-parameters.
    deck = CFM56(num_nodes=1)
    x = np.column_stack([np.asarray(deck.options[f"train_{name}"], dtype=float) for name in engine_surrogate._INPUTS])
    y = np.asarray(deck.options["train_thrust"], dtype=float).reshape(-1, 1)
    surrogate = om.KrigingSurrogate(training_cache=str(tmp_path / "cfm56thrust_trained.zip"))
    surrogate.train(x, y)
    shipped = engine_surrogate._shipped_deck()["thrust"]
    assert np.array_equal(surrogate.thetas, shipped["thetas"]) and np.array_equal(surrogate.alpha, shipped["alpha"])
    # It nearly interpolates its training data (3e-5 apart here: the Tikhonov regularization).
    assert np.allclose(surrogate.predict(x[:5]).ravel(), y[:5].ravel(), rtol=1e-4)


@pytest.mark.slow
def test_a_cache_trained_elsewhere_is_replaced_by_the_shipped_deck(tmp_path):
    install_engine_deck(tmp_path)
    path = tmp_path / "cfm56thrust_trained.zip"
    with np.load(path) as data:
        fields = {key: np.array(data[key]) for key in data.files}
    fields["thetas"] = fields["thetas"] * 1.01  # what another machine's optimizer might have found
    with open(path, "wb") as file:
        np.savez(file, **fields)
    assert engine_surrogate_trained(tmp_path) is True  # OpenMDAO would load it: same data hash
    assert install_engine_deck(tmp_path) is True
    assert engine_surrogate._holds_shipped_deck(tmp_path, engine_surrogate._shipped_deck())


@pytest.mark.slow
def test_the_deck_is_stored_uncompressed_and_a_deflated_copy_is_rewritten(tmp_path):
    # Every engine of every mission reads the cache; inflating it cost about 0.35 s a mission.
    import zipfile

    install_engine_deck(tmp_path)
    path = tmp_path / "cfm56T4_trained.zip"
    with zipfile.ZipFile(path) as archive:
        assert {member.compress_type for member in archive.infolist()} == {zipfile.ZIP_STORED}
    with np.load(path) as data:
        fields = {key: np.array(data[key]) for key in data.files}
    with open(path, "wb") as file:
        np.savez_compressed(file, **fields)  # the same deck, as an earlier cdadt wrote it
    assert engine_surrogate._holds_shipped_deck(tmp_path, engine_surrogate._shipped_deck())
    assert install_engine_deck(tmp_path) is True
    with zipfile.ZipFile(path) as archive, np.load(path) as data:
        assert {member.compress_type for member in archive.infolist()} == {zipfile.ZIP_STORED}
        assert all(np.array_equal(data[key], value) for key, value in fields.items())
    assert install_engine_deck(tmp_path) is False


def test_the_deck_is_not_installed_for_other_engine_data(tmp_path, monkeypatch):
    monkeypatch.setattr(engine_surrogate, "_training_hashes", lambda: dict.fromkeys(engine_surrogate._CACHES, "0" * 32))
    assert install_engine_deck(tmp_path) is False
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_export_writes_what_install_reads(tmp_path):
    installed = tmp_path / "cache"
    installed.mkdir()
    install_engine_deck(installed)
    exported = tmp_path / "deck.npz"
    export_engine_deck(installed, exported)
    with np.load(exported) as mine, np.load(DECK_PATH) as shipped:
        assert sorted(mine.files) == sorted(shipped.files)
        assert all(np.array_equal(mine[key], shipped[key]) for key in shipped.files)


@pytest.mark.slow
def test_the_published_b738_does_not_depend_on_the_blas_thread_count(tmp_path, published_b738):
    # OpenConcept's own training gave 78,344.93 kg with two BLAS threads and 78,345.25 with one;
    # with the shipped deck both give the published numbers.
    import json

    published, rtol = published_b738
    for threads in ("1", "2"):
        environment = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        completed = subprocess.run(
            [sys.executable, "-m", "cdadt", "run", "--json", "--set", "mission.num_nodes=11"],
            capture_output=True,
            text=True,
            env=environment,
            cwd=tmp_path,
            check=False,
        )
        assert completed.returncode == 0, completed.stderr
        result = json.loads(completed.stdout)
        for key, value in published.items():
            assert result[key] == pytest.approx(value, rel=rtol, abs=0.0), (threads, key)
