# SPDX-License-Identifier: GPL-3.0-or-later
"""The engine's adjoint against optvl's own: bit-identical, and every optvl name it relies on present."""

import numpy as np
import pytest

from cdadt_openavl.lattice import LatticeEngine
from cdadt_openavl.lattice.adjoint import OPTVL_NAMES_USED, has_fast_adjoint, sensitivities

FUNCS = ("CLff", "CDff", "Cm", "CL")


def _flattened(sens: dict) -> dict[str, np.ndarray]:
    """Every leaf of a sensitivity dictionary by its path, as a float array."""
    leaves: dict[str, np.ndarray] = {}

    def walk(value: object, path: str) -> None:
        if isinstance(value, dict):
            for key in value:
                walk(value[key], f"{path}/{key}")
        else:
            leaves[path] = np.asarray(value, dtype=float)

    walk(sens, "")
    return leaves


@pytest.fixture(scope="module")
def own_engine():
    """A solver of its own (a dihedral wing solved at 6x20), apart from the session's engine."""
    engine = LatticeEngine(cache_size=0)
    yield engine
    engine.close()


@pytest.mark.parametrize("dihedral_deg", [0.0, 5.0])
def test_the_sensitivities_are_optvl_s_to_the_bit(own_engine, make_wing, dihedral_deg):
    engine = own_engine
    for mach, alpha in ((0.0, 3.0), (0.78, 6.0)):
        engine.solve(make_wing(sweep_c4_deg=30.0, taper=0.3, dihedral_deg=dihedral_deg), mach, 6, 20)
        ovl = engine._slots[(6, 20)].solver
        ovl.set_variable("alpha", alpha)
        ovl.execute_run()
        reference = ovl.execute_run_sensitivities(list(FUNCS))
        ours = sensitivities(ovl, FUNCS)
        again = ovl.execute_run_sensitivities(list(FUNCS))  # and ours left optvl's state as optvl does
        expected, found, repeated = _flattened(reference), _flattened(ours), _flattened(again)
        assert found.keys() == expected.keys()
        for path, value in expected.items():
            assert found[path].tobytes() == value.tobytes(), path
            assert repeated[path].tobytes() == value.tobytes(), path
        assert any(np.any(value != 0.0) for value in found.values())


@pytest.mark.parametrize("name", OPTVL_NAMES_USED)
def test_each_optvl_name_the_adjoint_calls_exists(own_engine, b738, name):
    own_engine.solve(b738, 0.5, 6, 20)
    owner = own_engine._slots[(6, 20)].solver
    for part in name.split("."):
        assert hasattr(owner, part), f"optvl's OVLSolver no longer has {name}: see cdadt_openavl.lattice.adjoint"
        owner = getattr(owner, part)
    assert callable(owner)


def test_a_solver_without_those_names_is_differentiated_by_optvl_s_own_method():
    class Minimal:
        def __init__(self) -> None:
            self.asked: list[list[str]] = []

        def execute_run_sensitivities(self, funcs: list[str]) -> dict:
            self.asked.append(funcs)
            return {func: {} for func in funcs}

    minimal = Minimal()
    assert not has_fast_adjoint(minimal)
    assert sensitivities(minimal, ("CLff", "CDff")) == {"CLff": {}, "CDff": {}}
    assert minimal.asked == [["CLff", "CDff"]]
