"""The conformance suite on openaerostruct, in-process, at a 2 x 6 mesh (the physics of every size).

``cdadt check openaerostruct --strict`` runs the same checks on the default mesh and Mach samples
in a worker process; here a coarse mesh and two Mach samples (0 and 0.9: the panel flies Mach 0
to 0.8 and its finite differences step beyond) keep the suite's cost to what CI affords. Three
configurations are checked: with Prandtl-Glauert (``mach`` declared), incompressible (``mach``
not declared, which the sparsity check holds it to), and incompressible with the opt-in wave
drag (``mach`` declared again), all on the 2 x 6 mesh alone; and the default Richardson
extrapolation to the converged mesh, on the smallest mesh it takes (4 x 4, from 2 x 2 and 3 x 3).
Warnings fail.
"""

import pytest

from cdadt.conformance import parametrize_with_checks
from cdadt_oas import OpenAeroStructLoads

ALONE = {"chordwise_panels": 2, "spanwise_panels": 6, "mesh_extrapolation": False}
COARSE = OpenAeroStructLoads.configured(**ALONE, mach_samples=(0.0, 0.9))
INCOMPRESSIBLE = OpenAeroStructLoads.configured(**ALONE, compressible=False)
EXTRAPOLATED = OpenAeroStructLoads.configured(chordwise_panels=4, spanwise_panels=4, mach_samples=(0.0, 0.9))


@pytest.mark.slow
@pytest.mark.filterwarnings("error::cdadt.conformance.ConformanceWarning")
@parametrize_with_checks([COARSE])
def test_openaerostruct_conforms(model, check):
    check(model)


@pytest.mark.slow
@pytest.mark.filterwarnings("error::cdadt.conformance.ConformanceWarning")
@parametrize_with_checks([INCOMPRESSIBLE])
def test_incompressible_openaerostruct_conforms(model, check):
    check(model)


WAVE = OpenAeroStructLoads.configured(**ALONE, compressible=False, with_wave=True)


@pytest.mark.slow
@pytest.mark.filterwarnings("error::cdadt.conformance.ConformanceWarning")
@parametrize_with_checks([WAVE])
def test_openaerostruct_with_wave_drag_conforms(model, check):
    check(model)


@pytest.mark.slow
@pytest.mark.filterwarnings("error::cdadt.conformance.ConformanceWarning")
@parametrize_with_checks([EXTRAPOLATED])
def test_extrapolated_openaerostruct_conforms(model, check):
    check(model)
