"""The verification report's script runs, writes what it declares, and covers what the page includes.

The quick run (no missions, reduced studies, its sections in parallel) takes ~12 s on a quiet
machine, and is what CI builds the page from; the missions it skips are covered by the mission
tests (tests/adapter/test_mission.py and beside it), the full report by running the script alone.
"""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "docs" / "verification" / "generate.py"
PAGE = ROOT / "docs" / "verification.rst"
GENERATED_REFERENCE = re.compile(r"verification/_generated/([\w.\-]+)")


@pytest.fixture(scope="module")
def generate():
    spec = importlib.util.spec_from_file_location("verification_generate", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses resolve annotations through sys.modules
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules[spec.name]


def undeclared_references(page: str, outputs: dict[str, tuple[str, ...]]) -> list[str]:
    """Return the generated files ``page`` includes that no section of the script writes."""
    declared = {name for names in outputs.values() for name in names}
    return sorted(set(GENERATED_REFERENCE.findall(page)) - declared)


def test_every_file_the_page_includes_is_written_by_the_script(generate):
    page = PAGE.read_text()
    assert GENERATED_REFERENCE.search(page)
    assert undeclared_references(page, generate.OUTPUTS) == []


def test_a_reference_to_a_file_nobody_writes_is_caught(generate):
    page = PAGE.read_text() + "\n.. image:: verification/_generated/missing.png\n"
    assert undeclared_references(page, generate.OUTPUTS) == ["missing.png"]


def test_a_section_cannot_write_an_undeclared_file(generate, tmp_path):
    context = generate.Context(output=tmp_path, quick=True, written=[], timings={}, section="mesh")
    assert context.path("mesh.csv") == tmp_path / "mesh.csv"
    with pytest.raises(RuntimeError, match="does not declare"):
        context.path("parity.csv")


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory, generate):
    output = tmp_path_factory.mktemp("verification")
    environment = dict(os.environ, MPLBACKEND="Agg")
    completed = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--output", str(output)],
        capture_output=True,
        text=True,
        env=environment,
        timeout=900,  # a bound against a hang, not a speed test: a loaded machine takes minutes
        check=False,
    )
    return completed, output


@pytest.mark.slow  # the quick run's subprocess, shared by the module
def test_quick_run_writes_exactly_the_declared_files_of_its_sections(quick_run, generate):
    completed, output = quick_run
    assert completed.returncode == 0, completed.stderr[-3000:]
    expected = {name for names in generate.OUTPUTS.values() for name in names}
    assert {path.name for path in output.iterdir()} == expected
    assert set(completed.stdout.split()) == {str(output / name) for name in expected}


@pytest.mark.slow  # the quick run's subprocess, shared by the module
def test_quick_run_says_which_sections_it_skipped_and_runs_the_others(quick_run, generate):
    # The page builds from a quick run: a skipped section's tables and sentences say so.
    _, output = quick_run
    for section, names in generate.OUTPUTS.items():
        for name in (n for n in names if not n.endswith(".png")):
            placeholder = "Not generated" in (output / name).read_text()
            assert placeholder == (section not in generate.QUICK_SECTIONS), (section, name)


@pytest.mark.slow  # the quick run's subprocess, shared by the module
def test_quick_run_tables_are_rectangular_and_finite(quick_run):
    _, output = quick_run
    for table in output.glob("*.csv"):
        rows = list(csv.reader(table.open()))
        assert len(rows) >= 2, table.name
        assert {len(row) for row in rows} == {len(rows[0])}, table.name
        for row in rows[1:]:
            for cell in row:
                number = re.fullmatch(r"[+-]?[\d.]+(e[+-]?\d+)?( %)?", cell)
                if number:
                    assert math.isfinite(float(cell.rstrip(" %"))), (table.name, row)
                else:
                    assert cell and "nan" not in cell.lower(), (table.name, row)


@pytest.mark.slow  # the quick run's subprocess, shared by the module
def test_quick_run_figures_are_png_and_snippets_have_text(quick_run):
    _, output = quick_run
    for figure in output.glob("*.png"):
        assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", figure.name
    for snippet in output.glob("*.inc"):
        assert snippet.read_text().strip(), snippet.name


@pytest.mark.slow  # the quick run's subprocess, shared by the module
def test_quick_gradient_tables_cover_every_declared_name(quick_run, generate):
    _, output = quick_run
    from cdadt.conformance.panel import CHECKED_NAMES
    from cdadt.plugins import get_model

    for name in generate.SHIPPED_MODELS:
        declared = [n for n in CHECKED_NAMES if n in get_model(name).DRAG_DEPENDS_ON]
        rows = list(csv.DictReader((output / f"gradients_{name}.csv").open()))
        assert [row["Gradient"] for row in rows] == [f"dCD/d{n}" for n in declared]


def test_one_section_run_alone_writes_its_declared_files(generate, tmp_path):
    # What each process of a parallel run (and the whole of a --jobs 1 run) does per section.
    written, seconds = generate.run_section("korn_oas", tmp_path, True)
    assert sorted(path.name for path in written) == sorted(generate.OUTPUTS["korn_oas"])
    assert all(path.stat().st_size > 0 for path in written) and seconds >= 0.0


def test_only_runs_the_chosen_sections_and_leaves_the_provenance_alone(generate, tmp_path, capsys):
    assert generate.main(["--quick", "--only", "korn_oas", "polars", "--jobs", "1", "--output", str(tmp_path)]) == 0
    expected = generate.OUTPUTS["polars"] + generate.OUTPUTS["korn_oas"]
    assert sorted(path.name for path in tmp_path.iterdir()) == sorted(expected)
    assert "section 2/2: korn_oas done" in capsys.readouterr().err


def test_an_unknown_section_is_refused(generate, capsys):
    with pytest.raises(SystemExit) as refused:
        generate.main(["--only", "nope", "--output", "unused"])
    assert refused.value.code == 2 and "invalid choice: 'nope'" in capsys.readouterr().err


def test_no_jobs_is_refused(generate, capsys):
    with pytest.raises(SystemExit) as refused:
        generate.main(["--jobs", "0", "--output", "unused"])
    assert refused.value.code == 2 and "--jobs must be at least 1, got 0" in capsys.readouterr().err


def children_of(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    found = set()
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry.name))
        except (OSError, IndexError, ValueError):
            continue
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads processes from Linux's /proc")
def test_the_sections_processes_end_when_the_generator_is_killed(tmp_path):
    import signal
    import time

    process = subprocess.Popen(
        [sys.executable, str(SCRIPT), "--quick", "--jobs", "2", "--output", str(tmp_path)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, MPLBACKEND="Agg"),
    )
    assert "section" in process.stderr.readline()  # the pool is up
    deadline = time.monotonic() + 120
    while len(workers := children_of(process.pid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert workers, "no section process started"
    process.send_signal(signal.SIGKILL)
    process.wait(30)
    deadline = time.monotonic() + 30
    while (alive := {pid for pid in workers if Path(f"/proc/{pid}").exists()}) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not alive, f"section processes {sorted(alive)} outlived the generator"
