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
