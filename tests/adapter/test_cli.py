"""``cdadt run`` as a user runs it: stdout and stderr kept apart, in one real subprocess and in-process.

The flight of the B738 with ``--json --plot`` is a real ``python -m cdadt run``; every other
command line goes through ``cdadt.cli.main`` in this process (the ``cdadt_main`` fixture).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

RESULTS = ["mtow_kg", "oew_kg", "block_fuel_kg", "total_fuel_kg", "tofl_m"]
KEYS = ["model", *RESULTS, "converged", "wall_time_s", "message", "diagnosis", "error", "provenance"]


def cdadt(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cdadt", "run", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


@pytest.mark.slow
def test_run_json_flies_the_b738_and_plots(tmp_path, published_b738):
    figure = tmp_path / "profile.png"
    completed = cdadt("--json", "--plot", str(figure), cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    result = json.loads(completed.stdout)  # stdout is exactly one JSON object
    assert list(result) == KEYS
    assert result["model"] == "parabolic_polar" and result["converged"] is True
    assert result["message"] is None and result["diagnosis"] is None and result["error"] is None
    published, rtol = published_b738
    for key, value in published.items():
        assert result[key] == pytest.approx(value, rel=rtol, abs=0.0), key
    provenance = result["provenance"]
    assert provenance["model"]["name"] == "parabolic_polar" and provenance["case_hash"].startswith("sha256:")
    assert provenance["plugins"][0]["distribution"] == "cdadt-polar" and provenance["packages"]["openmdao"]
    assert provenance["command"] == f"cdadt run --json --plot {figure}"
    assert "stage 3/3 (full mission) converged" in completed.stderr
    assert figure.stat().st_size > 10_000
    assert not (tmp_path / "reports").exists()


@pytest.mark.slow
def test_non_converged_mission_exits_non_zero_with_a_message(cdadt_main):
    completed = cdadt_main("run", "--set", "solver.maxiter=2")
    assert completed.returncode == 3
    assert "cdadt: the mission did not converge" in completed.stderr
    assert "converged                 NO" in completed.stdout
    # No iterate printed as a result; the reason and the remedy said.
    assert "MTOW                      - (not converged)" in completed.stdout and " kg" not in completed.stdout
    assert "the Newton solver did not reach the tolerance in 2 iterations" in completed.stderr
    assert "what to change: raise solver.maxiter" in completed.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "mission.range_nmi=far"], "mission.range_nmi must be a number, got 'far'"),
        (["--model", "nope"], "no installed loads model is named 'nope'; installed:"),
        (["--set", "overrides.ac|geom|wing|S_ref={value=1,units='ft'}"], "'ft' cannot be converted to 'm**2'"),
        (["absent.toml"], "case file 'absent.toml' does not exist"),
    ],
)
def test_bad_case_fails_before_running(cdadt_main, args, message):
    completed = cdadt_main("run", *args)
    assert completed.returncode == 1
    assert message in completed.stderr
    assert "stage 1/3" not in completed.stderr and completed.stdout == ""


# One JSON document whatever happens; --plot checked before the mission.
@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "overrides.ac|geom|wing|AR=-1"], "overrides.ac|geom|wing|AR must be positive, got -1.0"),
        (["--model", "nope"], "no installed loads model is named 'nope'"),
        (["--model", "korn_wave"], "korn_wave is an increment"),
        (["absent.toml"], "case file 'absent.toml' does not exist"),
        (["--plot", "profile.xyz"], "unknown figure format 'xyz'"),
    ],
)
def test_refused_case_under_json_prints_one_document_with_the_error(cdadt_main, args, message):
    completed = cdadt_main("run", "--json", *args)
    assert completed.returncode == 1
    document = json.loads(completed.stdout)
    assert list(document) == KEYS
    assert message in document["error"] and document["converged"] is False
    assert all(document[key] is None for key in RESULTS)
    assert document["provenance"]["cdadt"] and document["provenance"]["command"].startswith("cdadt run --json")
    assert message in completed.stderr and "stage 1/3" not in completed.stderr


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("missing-dir/profile.png", "the directory 'missing-dir' does not exist"),
        ("profile.xyz", "unknown figure format 'xyz'; use one of"),
        (".", "is a directory"),
    ],
)
def test_bad_plot_path_fails_before_the_mission(cdadt_main, target, message):
    completed = cdadt_main("run", "--plot", target)
    assert completed.returncode == 1
    assert message in completed.stderr
    assert "stage 1/3" not in completed.stderr and completed.stdout == ""


def test_unwritable_plot_directory_fails_before_the_mission(cdadt_main, tmp_path):
    import os

    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        completed = cdadt_main("run", "--plot", str(locked / "profile.png"))
    finally:
        locked.chmod(0o700)
    assert completed.returncode == 1 and "cannot be written" in completed.stderr
    assert "stage 1/3" not in completed.stderr


def test_plot_without_suffix_writes_and_reports_png(tmp_path):
    import numpy as np

    from cdadt.adapter.plots.profile import check_plot_path, plot_profile
    from cdadt.adapter.solve.result import StudyResult

    assert check_plot_path(tmp_path / "profile") == tmp_path / "profile.png"
    line = {key: np.linspace(0.0, 1.0, 3) for key in ("range_nmi", "altitude_ft", "mach", "CL", "drag_N")}
    result = StudyResult("parabolic_polar", 1.0, 1.0, 1.0, 1.0, 1.0, True, 0.0, profile={"climb": line})
    written = plot_profile(result, tmp_path / "profile")
    assert written == tmp_path / "profile.png" and written.stat().st_size > 1000
    assert not (tmp_path / "profile").exists()


@pytest.mark.slow
def test_mission_that_cannot_climb_is_diagnosed_in_the_json(cdadt_main):
    # e = 0.6 leaves the climb throttle at its 1.05 bound (3 nodes per phase: a diagnosis, not a
    # published number; 10 iterations per stage are enough to see the bound held).
    completed = cdadt_main(
        "run",
        "--json",
        "--set",
        "overrides.ac|aero|polar|e=0.6",
        "--set",
        "mission.num_nodes=3",
        "--set",
        "solver.maxiter=10",
    )
    assert completed.returncode == 3
    document = json.loads(completed.stdout)
    assert list(document) == KEYS and document["converged"] is False and document["error"] is None
    assert all(document[key] is None for key in RESULTS)  # an unconverged iterate is not a result
    diagnosis = document["diagnosis"]
    assert diagnosis["kind"] == "bound"
    bound = diagnosis["bounds"][0]
    assert bound["variable"] == "mission.climb.steadyflt.throttle" and bound["side"] == "upper"
    assert bound["bound"] == 1.05 and bound["nodes"]
    assert "the engines cannot give the thrust the prescribed climb needs" in document["message"]
    assert "what to change: raise ac|propulsion|engine|rating" in completed.stderr
