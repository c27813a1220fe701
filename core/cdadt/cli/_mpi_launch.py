"""``--jobs N``: run the same command on N MPI ranks under ``mpiexec``, and stay its parent.

This process starts ``mpiexec`` as a child rather than becoming it, so that what the user sees
is cdadt's contract and not the launcher's:

- standard output is rank 0's alone: rank 0 writes it to a private file, copied here when the
  ranks are done; the launcher's own text ("Sending Ctrl-C to processes...", "BAD
  TERMINATION...") and every rank's standard output go to standard error;
- SIGINT or SIGTERM to this process is passed on to ``mpiexec`` (which interrupts every rank)
  and ends it with 130 or 143 once the ranks are down;
- the launcher leaves no ``hydra_hwloc_xmlfile_*`` in the system's temporary directory:
  MPICH's launcher writes its topology there unless ``HWLOC_XMLFILE`` names one, and a run
  that ends in ``MPI_Abort`` never removes it, so it is pointed into a private directory
  removed afterwards.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

from cdadt.cli._output import Output

__all__ = ["RANK0_STDOUT", "available_cores", "launch", "mpi_rank", "under_mpi"]

RANK0_STDOUT = "CDADT_RANK0_STDOUT"
"""The environment variable naming the file rank 0 writes its standard output to."""

_RANK_VARIABLES = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK")
_STOP_WAIT = 3.0  # seconds for the ranks to go down after the signal is passed on, within cdadt's 5 s grace


def under_mpi() -> bool:
    """Whether this process is an MPI rank (the launchers' environment, read before importing mpi4py)."""
    return any(key in os.environ for key in ("PMI_SIZE", "PMI_RANK", "OMPI_COMM_WORLD_SIZE", "PMIX_RANK"))


def mpi_rank() -> int:
    """Return this process's MPI rank from the launcher's environment (0 outside MPI)."""
    for variable in _RANK_VARIABLES:
        value = os.environ.get(variable, "")
        if value.isdigit():
            return int(value)
    return 0


def available_cores() -> int:
    """Return the number of cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def launch(jobs: int, argv: Sequence[str], output: Output, say: Callable[[str], None]) -> int | None:
    """Run ``cdadt *argv`` on ``jobs`` MPI ranks and return its exit status; ``None`` if MPI is not installed.

    A stop signal raised here (KeyboardInterrupt, :class:`~cdadt._interrupts.Terminated`) is
    passed on to the ranks, which are waited for, and then raised again.
    """
    launcher = Path(sys.executable).parent / "mpiexec"
    found = str(launcher) if launcher.exists() else shutil.which("mpiexec")
    if found is None or importlib.util.find_spec("mpi4py") is None:
        say(f"--jobs {jobs}: MPI is not installed (pip install 'cdadt[mpi]'), so the sweep runs serially")
        return None
    command = [found, "-n", str(jobs), sys.executable, "-m", "cdadt", *argv]
    say(f"starting {' '.join(command)}")
    with tempfile.TemporaryDirectory(prefix="cdadt-mpi-") as private:
        stdout_file = Path(private) / "rank-0.stdout"
        environment = dict(os.environ)
        # One core per rank: BLAS threads of N ranks would otherwise compete for the same cores.
        for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            environment.setdefault(variable, "1")
        environment[RANK0_STDOUT] = str(stdout_file)
        environment.setdefault("HWLOC_XMLFILE", str(Path(private) / "topology.xml"))
        sys.stderr.flush()
        process = subprocess.Popen(command, env=environment, stdin=subprocess.DEVNULL, stdout=sys.__stderr__)
        try:
            status = process.wait()
        except BaseException:
            _stop(process)
            _forward(stdout_file, output)
            raise
        _forward(stdout_file, output)
    return status


def _stop(process: subprocess.Popen) -> None:
    """Interrupt the ranks through ``mpiexec``; kill it if they are not down in time."""
    with contextlib.suppress(ProcessLookupError):
        process.send_signal(signal.SIGINT)
    try:
        process.wait(_STOP_WAIT)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def _forward(stdout_file: Path, output: Output) -> None:
    """Copy rank 0's standard output to this process's, once."""
    try:
        text = stdout_file.read_text()
    except OSError:
        return
    if text:
        output.stream.write(text)
        output.stream.flush()
        if output.as_json:
            output.printed = True
