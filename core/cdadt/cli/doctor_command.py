"""``cdadt doctor``: what a result depends on in this environment, and whether it is healthy.

The checks, each ``ok``, a ``note`` (worth knowing, nothing to fix) or a ``problem`` (with its fix):

- **versions**: Python, numpy, OpenMDAO, OpenConcept, pluggy and JAX against :data:`TESTED_WITH`,
  the ranges cdadt's test suite runs on;
- **plugins**: every entry point of the group ``cdadt``, with each model's distribution, version,
  license, models API, role, the plugin's import time and its status (a broken or incompatible
  plugin is a problem);
- **MPI**: ``mpiexec`` found, mpi4py importable, and a 2-rank hello answering within
  :data:`MPI_TIMEOUT_S` (MPI not installed at all is a note: sweeps then run serially);
- **engine deck**: whether OpenConcept's CFM56 surrogate is in its cache here, or the first
  mission will put it there (cdadt's shipped deck; OpenConcept trains its own, about 45 s, only
  when its engine data are not those the deck was trained on);
- **temporary directory**: writable, and no dangling ``optvl.libs`` link there (left by a
  ``vortex_lattice`` process that was killed; optvl fails while it exists).

Exit status 0 when nothing is a problem, 1 otherwise. ``--json`` prints one object: ``healthy``,
every check, and the ``provenance`` a result computed here would carry.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from importlib import metadata, util
from pathlib import Path
from typing import Any

TESTED_WITH: Mapping[str, tuple[str, str]] = {
    "python": ("3.11", "3.12"),
    "numpy": ("1.24", "2"),
    "openmdao": ("3.35", "3.42"),
    "openconcept": ("1.2.6", "1.3"),
    "pluggy": ("1.3", "2"),
    "jax": ("0.7", "0.8"),
}
"""Per package, the lowest version cdadt is tested with and the first it is not: ``(lowest, below)``.

The lower bounds are the requirements cdadt declares; the upper ones are the next releases after
those its test suite runs on (Python 3.11, numpy 1.26, OpenMDAO 3.41, OpenConcept 1.2.6, pluggy
1.x, JAX 0.7).
"""

OPTIONAL = ("jax",)
"""Packages only a plugin needs (JAX: ``vortex_lattice``): absent is a note, not a problem."""

MPI_TIMEOUT_S = 10.0
"""How long the 2-rank hello may take before MPI is reported as not working."""

OPTVL_LINK = "optvl.libs"
"""The link optvl's loader creates in ``/tmp`` and the temporary directory while it loads its library."""

_HELLO = "from mpi4py import MPI; c = MPI.COMM_WORLD; print(f'rank {c.rank} of {c.size}', flush=True)"


@dataclass(frozen=True)
class Finding:
    """One check's outcome: what was looked at, what was found, and the fix for a problem."""

    section: str
    name: str
    status: str
    detail: str
    fix: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """Return the record ``cdadt doctor --json`` prints."""
        return asdict(self)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``doctor`` subcommand."""
    parser = subparsers.add_parser(
        "doctor",
        help="check this environment: versions, plugins, MPI, the engine deck, the temporary directory",
        description="Report what a result computed here depends on, and whether each part is healthy. "
        "Exit 0 when healthy, 1 when something needs attention (each problem with its fix).",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.set_defaults(func=run, refusal=refusal)


def refusal(args: argparse.Namespace, error: str) -> dict[str, Any]:
    """Return the JSON document of a doctor that could not finish (a signal): no findings, the error."""
    return {"healthy": None, "checks": None, "provenance": None, "error": error}


def run(args: argparse.Namespace) -> int:
    """Run every check and report; exit 1 when any is a problem."""
    from cdadt import __version__
    from cdadt.models import API_VERSION

    findings = diagnose()
    problems = [finding for finding in findings if finding.status == "problem"]
    if args.json:
        from cdadt.provenance import build_provenance

        document = {
            "healthy": not problems,
            "checks": [finding.as_dict() for finding in findings],
            "provenance": build_provenance(command=getattr(args, "command_line", None)),
            "error": None,
        }
        args.output.document(document, indent=2)
        return 1 if problems else 0
    from cdadt.cli._table import format_table

    print(f"cdadt {__version__}, models API {'.'.join(map(str, API_VERSION))}, Python at {sys.executable}\n")
    rows = [(f"{finding.section}: {finding.name}", finding.status, finding.detail) for finding in findings]
    print(format_table(("check", "status", "found"), rows))
    if not problems:
        print("\nhealthy")
        return 0
    print(f"\n{len(problems)} problem(s):")
    for finding in problems:
        print(f"- {finding.section}: {finding.name}: {finding.detail}\n  fix: {finding.fix}")
    return 1


def diagnose() -> list[Finding]:
    """Return every check's :class:`Finding`, in the order the table shows them."""
    return [
        *check_versions(),
        *check_plugins(),
        check_mpi(),
        check_engine_deck(),
        *check_temporary_directory(),
    ]


# ------------------------------------------------------------------ versions


def _release(version: str) -> tuple[int, ...]:
    """Return the leading release numbers of a version: ``"1.2.6rc1"`` -> ``(1, 2, 6)``."""
    match = re.match(r"\d+(\.\d+)*", version)
    return tuple(int(part) for part in match[0].split(".")) if match else ()


def _within(version: str, lowest: str, below: str) -> bool:
    def padded(numbers: tuple[int, ...]) -> tuple[int, ...]:
        return numbers + (0,) * (4 - len(numbers))

    return padded(_release(lowest)) <= padded(_release(version)) < padded(_release(below))


def check_versions(tested: Mapping[str, tuple[str, str]] = TESTED_WITH) -> list[Finding]:
    """Return one finding per package of ``tested``: its version, inside the tested range or not."""
    findings = []
    for name, (lowest, below) in tested.items():
        if name == "python":
            version: str | None = platform.python_version()
        else:
            try:
                version = metadata.version(name)
            except metadata.PackageNotFoundError:
                version = None
        tested_text = f"tested >={lowest},<{below}"
        if version is None:
            optional = name in OPTIONAL
            findings.append(
                Finding(
                    "versions",
                    name,
                    "note" if optional else "problem",
                    f"not installed ({'only a plugin needs it' if optional else 'cdadt needs it'}; {tested_text})",
                    None if optional else f"pip install '{name}>={lowest},<{below}'",
                )
            )
        elif _within(version, lowest, below):
            findings.append(Finding("versions", name, "ok", f"{version} ({tested_text})"))
        else:
            fix = (
                f"use a Python {lowest} environment (python{lowest} -m venv .venv)"
                if name == "python"
                else f"pip install '{name}>={lowest},<{below}'"
            )
            found = f"{version}, outside what is tested ({tested_text})"
            findings.append(Finding("versions", name, "problem", found, fix))
    return findings


# ------------------------------------------------------------------ plugins


def check_plugins() -> list[Finding]:
    """Return one finding per installed model (or broken plugin), with its plugin's import time."""
    from cdadt.hookspecs import PROJECT
    from cdadt.plugins import installed_models

    imported: dict[str, float] = {}
    for entry_point in metadata.entry_points(group=PROJECT):
        start = time.perf_counter()
        try:
            entry_point.load()
        except Exception:  # discovery reports why, below; here only the time is wanted
            pass
        imported.setdefault(f"{entry_point.name} = {entry_point.value}", time.perf_counter() - start)
    records = installed_models()
    if not records:
        return [
            Finding(
                "plugins",
                "models",
                "problem",
                "no loads model is installed",
                "pip install -e plugins/cdadt-polar (in a checkout), or a model distribution",
            )
        ]
    findings = []
    for record in records:
        api = record.requires_api
        parts = [
            f"{record.distribution} {record.version}".strip(),
            record.license or "license unknown",
            f"models API {api[0]}.{api[1]}" if isinstance(api, tuple) else "",
            record.role or "",
            f"imported in {imported.get(record.entry_point, 0.0):.2f} s",
        ]
        detail = ", ".join(part for part in parts if part)
        name = record.model_name or f"({record.entry_point})"
        if record.status == "ok":
            findings.append(Finding("plugins", name, "ok", detail))
            continue
        if record.status == "incompatible":
            fix = f"install a {record.distribution} release for this cdadt's models API, or a cdadt that provides its"
        else:
            fix = f"reinstall {record.distribution} (pip install --force-reinstall {record.distribution}) or remove it"
        findings.append(Finding("plugins", name, "problem", f"{detail}; {record.status}: {record.error}", fix))
    return findings


# ------------------------------------------------------------------ MPI


def check_mpi(timeout: float = MPI_TIMEOUT_S) -> Finding:
    """Return whether MPI can run a sweep on two ranks: ``mpiexec``, mpi4py, and a 2-rank hello."""
    beside = Path(sys.executable).parent / "mpiexec"
    launcher = str(beside) if beside.exists() else shutil.which("mpiexec")
    has_mpi4py = util.find_spec("mpi4py") is not None
    if launcher is None and not has_mpi4py:
        found = "MPI is not installed: sweeps run serially (pip install 'cdadt[mpi]' for --jobs)"
        return Finding("mpi", "2-rank hello", "note", found)
    if launcher is None or not has_mpi4py:
        missing = "mpiexec is not found" if launcher is None else "mpi4py is not importable"
        return Finding("mpi", "2-rank hello", "problem", f"{missing}, so MPI cannot run", "pip install 'cdadt[mpi]'")
    environment = {key: value for key, value in os.environ.items() if not key.startswith(("PMI_", "PMIX_", "OMPI_"))}
    environment.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    start = time.perf_counter()
    try:
        answer = subprocess.run(
            [launcher, "-n", "2", sys.executable, "-c", _HELLO],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=environment,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired:
        return Finding(
            "mpi",
            "2-rank hello",
            "problem",
            f"{launcher} -n 2 did not answer within {timeout:g} s",
            "check the MPI installation (pip install --force-reinstall mpich mpi4py), or sweep without --jobs",
        )
    seconds = time.perf_counter() - start
    # mpiexec forwards both ranks' lines through one stream, and may join them: match, don't split.
    ranks = sorted(f"rank {rank} of {size}" for rank, size in re.findall(r"rank (\d+) of (\d+)", answer.stdout))
    if answer.returncode != 0 or ranks != ["rank 0 of 2", "rank 1 of 2"]:
        tail = " | ".join(line.strip() for line in (answer.stderr or answer.stdout).splitlines()[-3:] if line.strip())
        return Finding(
            "mpi",
            "2-rank hello",
            "problem",
            f"{launcher} -n 2 exited {answer.returncode} with ranks {ranks}: {tail or 'no output'}",
            "check the MPI installation (pip install --force-reinstall mpich mpi4py), or sweep without --jobs",
        )
    version = metadata.version("mpi4py") if has_mpi4py else "?"
    return Finding("mpi", "2-rank hello", "ok", f"{launcher}, mpi4py {version}: two ranks answered in {seconds:.1f} s")


# ------------------------------------------------------------------ engine deck


def check_engine_deck() -> Finding:
    """Return which CFM56 deck OpenConcept's cache holds: cdadt's shipped one, another, or none yet."""
    try:
        from cdadt.adapter.mission.engine_surrogate import engine_surrogate_trained, shipped_deck_installed

        trained, shipped = engine_surrogate_trained(), shipped_deck_installed()
    except Exception as exc:  # a broken OpenConcept install: say so rather than fail the doctor
        return Finding(
            "engine deck",
            "CFM56 surrogate",
            "problem",
            f"cannot be read: {type(exc).__name__}: {exc}",
            "pip install --force-reinstall openconcept",
        )
    if shipped:
        found = "cdadt's shipped deck is in OpenConcept's cache: the published numbers, no training"
        return Finding("engine deck", "CFM56 surrogate", "ok", found)
    if trained:
        found = (
            "OpenConcept's cache holds a deck trained in this environment: OpenConcept's own examples fly it; "
            "cdadt's first mission replaces it with the shipped deck"
        )
        return Finding("engine deck", "CFM56 surrogate", "note", found)
    return Finding(
        "engine deck",
        "CFM56 surrogate",
        "note",
        "not in OpenConcept's cache yet: the first mission installs cdadt's shipped deck there (only if "
        "OpenConcept's engine data changed does it train its own, about 45 s)",
    )


# ------------------------------------------------------------------ temporary directory


def check_temporary_directory() -> list[Finding]:
    """Return whether the temporary directory is writable and free of a dangling optvl link."""
    directory = tempfile.gettempdir()
    findings = []
    try:
        with tempfile.NamedTemporaryFile("w+", dir=directory, prefix="cdadt-doctor-") as probe:
            probe.write("cdadt")
            probe.flush()
            probe.seek(0)
            readable = probe.read() == "cdadt"
        findings.append(
            Finding("temporary directory", "write access", "ok" if readable else "problem", f"{directory} writable")
        )
    except OSError as exc:
        findings.append(
            Finding(
                "temporary directory",
                "write access",
                "problem",
                f"{directory} is not writable: {exc.strerror or exc}",
                "set TMPDIR to a writable directory, or free space in this one",
            )
        )
    links = dict.fromkeys(str(Path(place) / OPTVL_LINK) for place in ("/tmp", directory))
    stale = [link for link in links if os.path.islink(link) and not os.path.exists(link)]
    if stale:
        findings.append(
            Finding(
                "temporary directory",
                "optvl link",
                "problem",
                f"{', '.join(stale)} points at {os.readlink(stale[0])!r}, which is gone: vortex_lattice fails while "
                "it is there (left by an optvl process that was killed)",
                f"rm {' '.join(stale)}",
            )
        )
    else:
        findings.append(Finding("temporary directory", "optvl link", "ok", f"no stale {OPTVL_LINK} link"))
    return findings
