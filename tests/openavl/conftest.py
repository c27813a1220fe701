# SPDX-License-Identifier: GPL-3.0-or-later
"""Make the (not yet installed) cdadt-openavl plugin importable and share test wings."""

import sys
from pathlib import Path

import numpy as np
import pytest

PLUGIN_ROOT = Path(__file__).resolve().parents[2] / "plugins" / "cdadt-openavl"
if str(PLUGIN_ROOT) not in sys.path:
    sys.path.insert(0, str(PLUGIN_ROOT))

from cdadt.models import TrapezoidalPlanform  # noqa: E402
from cdadt_openavl.lattice import HalfWing, LatticeEngine  # noqa: E402
from cdadt_openavl.workspace import lattice_inputs  # noqa: E402


def trapezoid(
    area: float = 124.6,
    aspect_ratio: float = 9.45,
    taper: float = 0.159,
    sweep_c4_deg: float = 25.0,
    dihedral_deg: float = 0.0,
) -> HalfWing:
    """The model's half wing of this planform (``lattice_inputs``), optionally with dihedral.

    Dihedral is not a planform number; the engine tests tilt the wing to exercise the ``zles``
    derivatives and the in-place update of every section coordinate.
    """
    inputs = lattice_inputs(area, aspect_ratio, sweep_c4_deg, taper)
    if dihedral_deg:
        z_tip = inputs["yles"][1] * np.tan(np.radians(dihedral_deg))
        mac_y = TrapezoidalPlanform.geometry(area, aspect_ratio, sweep_c4_deg, taper)["mac_y"]
        inputs["zles"] = np.array([0.0, z_tip])
        inputs["XYZref"] = np.array([inputs["XYZref"][0], 0.0, z_tip * mac_y / inputs["yles"][1]])
    return HalfWing(**inputs)


@pytest.fixture(scope="session")
def engine() -> LatticeEngine:
    """One engine for the whole session (a new OVLSolver per test would leak memory)."""
    eng = LatticeEngine()
    yield eng
    eng.close()


@pytest.fixture(scope="session")
def b738() -> HalfWing:
    """B737-800 class wing: S 124.6 m^2, AR 9.45, quarter-chord sweep 25 deg, taper 0.159."""
    return trapezoid()


@pytest.fixture(scope="session")
def make_wing():
    """The :func:`trapezoid` builder (conftest is not importable under importlib mode)."""
    return trapezoid


@pytest.fixture(scope="session")
def plugin_root() -> str:
    return str(PLUGIN_ROOT)
