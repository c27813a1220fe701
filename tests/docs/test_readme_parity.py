"""The README's parity claim names the discretization it holds at, and both numbers are the code's."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

from cdadt.cases import load_case

ROOT = Path(__file__).resolve().parents[2]


def test_the_parity_sentence_names_the_node_counts_of_the_case_and_of_openconcept_s_example():
    from openconcept.examples.B738_sizing import run_738_sizing_analysis

    text = " ".join((ROOT / "README.md").read_text().split())
    claim = re.search(r"round-off \(~1e-14 relative\) when both fly (\d+) nodes per phase", text)
    assert claim, "the README's parity sentence does not say at how many nodes it holds"
    assert int(claim.group(1)) == load_case(None).mission.num_nodes
    example = re.search(r"OpenConcept's example \(`run_738_sizing_analysis\(\)`\) flies (\d+) by default", text)
    assert example, "the README does not say how many nodes OpenConcept's example flies"
    assert int(example.group(1)) == inspect.signature(run_738_sizing_analysis).parameters["num_nodes"].default


@pytest.mark.slow
def test_the_readme_shows_what_the_first_command_prints(capsys):
    from cdadt.cli import main

    block = re.search(r"```console\n\$ cdadt run\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert block, "the README has no `$ cdadt run` output block"
    assert main(["run"]) == 0
    printed = capsys.readouterr().out.splitlines()
    shown = block.group(1).splitlines()
    # Everything but the wall time, which is the machine's.
    assert [line for line in shown if not line.startswith("wall time")] == [
        line for line in printed if not line.startswith("wall time")
    ]
    assert any(line.startswith("wall time") for line in shown)


def readme_command(marker: str) -> str:
    """The shell line under ``<!-- marker -->`` in the README, as ``.ci/run`` reads it."""
    block = re.search(rf"<!-- {marker} -->\n```sh\n(.*?)\n```", (ROOT / "README.md").read_text(), re.S)
    assert block, f"the README has no command under <!-- {marker} -->"
    return block.group(1).strip()


@pytest.mark.parametrize("marker", ["main-command", "test-command"])
def test_the_getting_started_page_shows_the_readmes_commands(marker):
    assert readme_command(marker) in (ROOT / "docs" / "getting-started.rst").read_text()


def test_the_readmes_layout_names_every_package_of_the_core():
    text = (ROOT / "README.md").read_text()
    layout = text[text.index("## How it fits together") :]
    core = ROOT / "core" / "cdadt"
    packages = [path for path in core.rglob("__init__.py") if "_" not in path.parent.name[:1]]
    missing = [
        str(path.parent.relative_to(core))
        for path in packages
        if path.parent != core and f"{path.parent.name}/" not in layout
    ]
    assert not missing, f"README's layout does not show {missing}"
