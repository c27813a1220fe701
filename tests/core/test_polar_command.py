"""``cdadt polar``: installed models' drag polars on one wing, side by side."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cdadt import cli
from cdadt.cli.polar_command import CL_GRID
from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.plugins import get_model

B738_WING = {"area_m2": 124.6, "AR": 9.45, "sweep_deg": 25.0, "taper": 0.159}


def polar(capsys, *args):
    status = cli.main(["polar", *args])
    out, err = capsys.readouterr()
    return status, out, err


def test_default_is_the_b738_cruise_and_the_polar_is_the_parabola(capsys):
    status, out, err = polar(capsys, "parabolic_polar", "--json")
    assert status == 0, err
    document = json.loads(out)
    assert document["wing"] == B738_WING
    # 252 kn EAS at 35,000 ft in the standard atmosphere
    assert document["mach"] == pytest.approx(0.785, abs=5e-4)
    assert document["altitude_m"] == pytest.approx(10668.0)
    assert document["span_efficiency_input"] == 0.801 and document["CD0"] == 0.0
    assert document["CL"] == list(CL_GRID)
    result = document["models"]["parabolic_polar"]
    assert result["error"] is None
    cl = np.array(CL_GRID)
    np.testing.assert_allclose(result["CD"], cl**2 / (math.pi * 9.45 * 0.801), rtol=1e-12)
    assert result["e"][0] is None  # undefined without lift
    np.testing.assert_allclose(result["e"][1:], 0.801, rtol=1e-12)


@pytest.mark.slow
def test_models_side_by_side_on_a_given_wing(capsys):
    status, out, err = polar(
        capsys, "parabolic_polar", "vortex_lattice", "--wing", "60,12,35,0.3", "--mach", "0.6", "--e", "0.9", "--json"
    )
    assert status == 0, err
    document = json.loads(out)
    assert list(document["models"]) == ["parabolic_polar", "vortex_lattice"]
    assert document["wing"] == {"area_m2": 60.0, "AR": 12.0, "sweep_deg": 35.0, "taper": 0.3}
    np.testing.assert_allclose(document["models"]["parabolic_polar"]["e"][1:], 0.9, rtol=1e-12)
    # the lattice's own span efficiency, and exactly the model's drag on that wing
    lattice = document["models"]["vortex_lattice"]
    assert all(0.9 < e < 1.0 for e in lattice["e"][1:])
    model, wing = get_model("vortex_lattice"), TrapezoidalPlanform(60.0, 12.0, 35.0, 0.3)
    workspace = model.new_workspace()
    built = model.build(planform=wing, span_efficiency=0.9, zero_lift_drag=0.0, workspace=workspace)
    expected = built.coefficients(FlightCondition(CL=CL_GRID, mach=0.6), wing).CD
    workspace.close()
    np.testing.assert_allclose(lattice["CD"], expected, rtol=1e-12, atol=1e-15)


@pytest.mark.slow
def test_table_names_every_installed_model_by_default(capsys):
    status, out, err = polar(capsys)
    assert status == 0, err
    header = out.splitlines()[1]
    assert "CD parabolic_polar" in header and "e vortex_lattice" in header
    assert out.splitlines()[0].startswith("wing S 124.6 m^2, AR 9.45, sweep 25 deg, taper 0.159; Mach 0.785")
    assert len(out.splitlines()) == 3 + len(CL_GRID)


def test_a_model_that_fails_is_named_and_the_others_are_shown(capsys):
    status, out, err = polar(capsys, "parabolic_polar", "vortex_lattice", "--mach", "0.95", "--json")
    assert status == 1
    document = json.loads(out)
    assert document["models"]["parabolic_polar"]["error"] is None
    assert "outside the solved range" in document["models"]["vortex_lattice"]["error"]
    assert "cdadt: vortex_lattice: LoadsError: vortex_lattice: Mach 0.95 is outside the solved range" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["nope"], "no installed loads model is named 'nope'"),
        (["--wing", "124.6,9.45,25"], "--wing must be four numbers S,AR,SWEEP,TAPER"),
        (["--wing", "a,b,c,d"], "--wing must be four numbers"),
        (["--wing", "124.6,-9.45,25,0.159"], "aspect_ratio"),
        (["--mach", "nan"], "--mach must be a finite number >= 0, got nan"),
        (["--e", "0"], "--e must be a finite number > 0, got 0.0"),
        (["--plot", "polar.txt"], "the file name must end in .png, .pdf or .svg"),
        (["--plot", "/nonexistent/dir/polar.png"], "cannot write to '/nonexistent/dir'"),
    ],
)
def test_bad_arguments_are_one_line_errors(capsys, args, message):
    status, out, err = polar(capsys, "parabolic_polar", *args)
    assert status == 1
    assert out == ""  # refused before any model ran
    assert err.startswith("cdadt: error: ") and message in err


def test_plot_is_written(capsys, tmp_path):
    figure = tmp_path / "polar.png"
    status, out, err = polar(capsys, "parabolic_polar", "--plot", str(figure))
    assert status == 0, err
    assert out.splitlines()[-1] == f"wrote {figure}"
    assert figure.stat().st_size > 10_000
