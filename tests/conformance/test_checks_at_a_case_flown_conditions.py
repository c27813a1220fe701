"""Checking a model where a case's mission flies it: ``cdadt check --case``, ``parametrize(case=)``, ``run --check``.

Each flies the B738 mission (slow): the flown conditions include the takeoff phases, the
rotation's lift among them, and the corners of the case's bands.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from cdadt.cases import default_case_path
from cdadt.conformance.case_panel import fly_case, load_check_case
from cdadt.conformance.derivative_checks import check_gradient_accuracy
from cdadt.conformance.panel import panel_wings
from cdadt.conformance.parametrize import parametrize_with_checks
from cdadt.conformance.runner import run_check
from cdadt_polar import PolarLoads

pytestmark = pytest.mark.slow

TAKEOFF = ("v0v1", "v1vr", "rotate", "v1v0")


def cdadt(*args):
    return subprocess.run([sys.executable, "-m", "cdadt", *args], capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def flown():
    return fly_case(load_check_case(default_case_path()))


def test_the_flown_panel_is_every_node_of_every_phase_and_the_sweep_corners(flown):
    phases = [wing.label.rsplit(" in phase ", 1)[1] for wing in flown.wings if " in phase " in wing.label]
    assert set(TAKEOFF) <= set(phases) and {"climb", "cruise", "descent", "loiter"} <= set(phases)
    rotate = next(wing for wing in flown.wings if wing.label.endswith("in phase rotate"))
    assert 1.5 < float(np.max(rotate.condition.CL)) < 2.0  # 0.83 CLmax_TO
    assert np.ndim(rotate.zero_lift_drag) == 1 and len(rotate.zero_lift_drag) == len(rotate.condition)
    corners = [wing for wing in flown.wings if wing.label.startswith("[sweep] corner")]
    assert len(corners) == 4  # S_ref 126..141 x AR 8.5..10.5 (b738.toml's [sweep])
    assert {(c.planform.area, c.planform.aspect_ratio) for c in corners} == {
        (126.0, 8.5),
        (126.0, 10.5),
        (141.0, 8.5),
        (141.0, 10.5),
    }
    assert flown.model.model_name == "parabolic_polar"


def test_a_flown_panel_replaces_the_default_one(flown):
    from cdadt.conformance.subject import checked_model

    subject = checked_model(flown.model, flown.wings)
    assert [wing.label for wing in panel_wings(subject)] == [wing.label for wing in flown.wings]
    result = run_check(subject, check_gradient_accuracy)
    assert result.status == "passed", result.message
    assert result.coverage["CL"][1] > 1.5  # the rotation's lift was evaluated


def test_parametrize_with_a_case_flies_it_when_the_first_check_runs():
    marker = parametrize_with_checks([PolarLoads], case=default_case_path())
    model, _ = marker.args[1][0].values
    wings = list(panel_wings(model))  # flown now, not at collection
    assert any(wing.label.endswith("in phase rotate") for wing in wings)


def test_cdadt_check_with_a_case_checks_the_case_model_where_it_flies():
    case = str(default_case_path())
    completed = cdadt("check", "--case", case, "--only", "gradient_accuracy", "between_samples", "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    (entry,) = json.loads(completed.stdout)["models"]
    assert entry["model"] == "parabolic_polar" and entry["case"] == case
    assert entry["coverage"]["CL"][1] > 1.5  # the rotation's CL
    assert "flying the case's mission" in completed.stderr  # the mission's progress, on stderr


def test_cdadt_run_check_reports_the_worst_gradient_error_at_the_flown_nodes():
    completed = cdadt("run", "--check", "--json")
    assert completed.returncode == 0, completed.stdout + completed.stderr
    checked = json.loads(completed.stdout)["check"]
    assert checked["passed"] and checked["worst_error"] < checked["tolerance"] == 1e-5
    assert checked["nodes"] >= 11 * 11 and set(checked["by_name"]) == {"CL", "CD0", "e", "AR"}
