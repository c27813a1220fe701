"""The benchmarks' recorded ratios and the verification page's performance table generated from them."""

from __future__ import annotations

import csv
import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses resolve annotations through sys.modules
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def ratios():
    yield load("benchmark_ratios_under_test", ROOT / "benchmarks" / "ratios.py")
    del sys.modules["benchmark_ratios_under_test"]


@pytest.fixture(scope="module")
def performance():
    sections = ROOT / "docs" / "verification"
    sys.path.insert(0, str(sections))
    try:
        yield load("verification_performance_under_test", sections / "verification_performance.py")
    finally:
        sys.path.remove(str(sections))
        del sys.modules["verification_performance_under_test"]
        sys.modules.pop("benchmark_ratios", None)  # what the section loaded


def test_a_ratio_is_met_against_its_sense_and_a_target_needs_a_sense(ratios):
    assert ratios.Ratio("a", 1.2, "<=", 1.3).met is True
    assert ratios.Ratio("a", 1.4, "<=", 1.3).met is False
    assert ratios.Ratio("a", 3.0, ">=", 3.0).met is True
    assert ratios.Ratio("a", 2.9, ">=", 3.0).verdict() == "target >= 3: NOT met"
    assert ratios.Ratio("a", 2.9).met is None and ratios.Ratio("a", 2.9).verdict() == ""
    for sense, target in (("<=", None), ("", 1.0), ("<", 1.0)):
        with pytest.raises(ValueError, match="do not match"):
            ratios.Ratio("a", 1.0, sense, target)


def test_a_saved_run_is_loaded_with_its_ratios_and_a_broken_file_is_named(ratios, tmp_path, capsys):
    log = ratios.RatioLog("/somewhere/benchmarks/trim.py")
    log.add("mission, cpu: trimmed / untrimmed (median)", 1.04, "<=", 1.1)
    log.add("unjudged", 0.5)
    path = log.save(tmp_path)
    assert path == tmp_path / "trim.json" and str(path) in capsys.readouterr().out
    (tmp_path / "startup.json").write_text("{not json")
    runs = ratios.load_results(tmp_path)
    assert list(runs) == ["startup.py", "trim.py"]
    assert "startup.json" in runs["startup.py"]["error"]
    trim = runs["trim.py"]
    assert trim["script"] == "trim.py" and trim["machine"]["cpus"] >= 1
    assert [(r.name, r.value, r.met) for r in trim["ratios"]] == [
        ("mission, cpu: trimmed / untrimmed (median)", 1.04, True),
        ("unjudged", 0.5, None),
    ]
    assert ratios.load_results(tmp_path / "absent") == {}


def section(performance, output: Path, results: Path) -> tuple[list[dict[str, str]], str]:
    from verification_common import Context

    context = Context(output=output, quick=True, written=[], timings={}, section="performance")
    performance.section_performance(context, results=results)
    rows = list(csv.DictReader((output / "performance.csv").open()))
    return rows, (output / "performance.inc").read_text()


def test_the_table_holds_every_recorded_ratio_and_names_the_benchmarks_not_run(performance, ratios, tmp_path):
    results = tmp_path / "results"
    log = ratios.RatioLog("optimize_wing.py")
    log.add("driver time: (b) / (a)", 1.87, "<=", 1.3)
    log.add("driver time: (d) / (a)", 3.04, ">=", 3.0)
    log.save(results)
    (results / "trim.json").write_text(json.dumps({"ratios": [{"name": "x"}]}))  # no value: unreadable
    rows, text = section(performance, tmp_path, results)
    assert [(r["Benchmark"], r["Measured"], r["Target"], r["Met"]) for r in rows] == [
        ("optimize_wing.py", "1.87", "<= 1.3", "no"),
        ("optimize_wing.py", "3.04", ">= 3", "yes"),
        ("trim.py", "none", "none", "none"),
    ]
    assert "unreadable result: trim.json" in rows[2]["Ratio"]
    assert "``optimize_wing.py``: ``" in text
    not_run = text.split("Not run on this machine: ")[1]
    assert "``startup.py``" in not_run and "``optimize_wing.py``" not in not_run and "ratios.py" not in not_run


def test_without_any_recorded_run_the_table_says_so(performance, tmp_path):
    rows, text = section(performance, tmp_path, tmp_path / "none")
    assert [r["Ratio"] for r in rows] == ["no benchmark has recorded a run on this machine"]
    assert "- none" in text and "``mission_polar.py``" in text
