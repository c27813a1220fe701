# SPDX-License-Identifier: GPL-3.0-or-later
"""Make the (not yet installed) cdadt-openavl plugin importable and share test wings."""

import sys
from pathlib import Path

import numpy as np
import pytest

PLUGIN_ROOT = Path(__file__).resolve().parents[2] / "plugins" / "cdadt-openavl"
if str(PLUGIN_ROOT) not in sys.path:
    sys.path.insert(0, str(PLUGIN_ROOT))

from cdadt_openavl.lattice import HalfWing, LatticeEngine  # noqa: E402


def trapezoid(
    area: float = 124.6,
    aspect_ratio: float = 9.45,
    taper: float = 0.159,
    sweep_c4_deg: float = 25.0,
    dihedral_deg: float = 0.0,
) -> HalfWing:
    """Trapezoidal half wing; quarter-chord line carries the sweep, XYZref at quarter MAC."""
    span = np.sqrt(area * aspect_ratio)
    semi = span / 2.0
    c_root = 2.0 * area / (span * (1.0 + taper))
    c_tip = taper * c_root
    x_tip = 0.25 * c_root + semi * np.tan(np.radians(sweep_c4_deg)) - 0.25 * c_tip
    z_tip = semi * np.tan(np.radians(dihedral_deg))
    mac = 2.0 / 3.0 * c_root * (1 + taper + taper**2) / (1 + taper)
    y_mac = semi / 3.0 * (1 + 2 * taper) / (1 + taper)
    x_mac_le = x_tip * y_mac / semi
    xyz_ref = [x_mac_le + 0.25 * mac, 0.0, z_tip * y_mac / semi]
    return HalfWing(
        xles=[0.0, x_tip],
        yles=[0.0, semi],
        zles=[0.0, z_tip],
        chords=[c_root, c_tip],
        Sref=area,
        Cref=mac,
        Bref=span,
        XYZref=xyz_ref,
    )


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
