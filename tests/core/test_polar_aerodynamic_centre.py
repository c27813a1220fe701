"""``cdadt polar --json`` reports each model's aerodynamic centre at every CL: a local derivative."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdadt import cli
from cdadt.cli.polar_command import CL_GRID
from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.plugins import get_model


@pytest.mark.slow
def test_each_model_reports_its_aerodynamic_centre_or_null_without_moment_gradients(capsys):
    status = cli.main(["polar", "parabolic_polar", "vortex_lattice", "korn_wave", "--mach", "0.6", "--json"])
    out, err = capsys.readouterr()
    assert status == 0, err
    models = json.loads(out)["models"]
    assert models["parabolic_polar"]["aerodynamic_center"] == [0.25] * len(CL_GRID)  # x_ac's default
    assert models["korn_wave"]["aerodynamic_center"] is None  # an increment: no moment of its own
    lattice = np.array(models["vortex_lattice"]["aerodynamic_center"])
    model, wing = get_model("vortex_lattice"), TrapezoidalPlanform(124.6, 9.45, 25.0, 0.159)
    built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.0)
    slope = built.moment_gradients(FlightCondition(CL=CL_GRID, mach=0.6), wing)["CL"]
    np.testing.assert_allclose(lattice, 0.25 - slope, rtol=1e-12)
    # swept: behind the quarter chord, and moving with lift (not the slope of a fitted line)
    assert np.all(lattice > 0.3) and np.ptp(lattice) > 1e-4


def test_the_table_is_unchanged_by_the_aerodynamic_centre(capsys):
    assert cli.main(["polar", "parabolic_polar"]) == 0
    out, _ = capsys.readouterr()
    assert "x_ac" not in out and "aerodynamic" not in out
    assert len(out.splitlines()) == 3 + len(CL_GRID)
