"""Importing cdadt changes nothing process-wide: no stdout swap, no warning filter, no showwarning swap."""

from __future__ import annotations

import subprocess
import sys

import pytest

PROBE = """
import sys, warnings
# The libraries cdadt imports add warning filters of their own when imported: import them first.
import numpy, scipy.special, matplotlib, openmdao.api, openmdao.drivers.doe_generators
import openconcept.aerodynamics, openconcept.mission, openconcept.propulsion, openconcept.weights
filters, show, stdout, stderr = list(warnings.filters), warnings.showwarning, sys.stdout, sys.stderr
import cdadt.adapter, cdadt.adapter.drivers.optimize, cdadt.adapter.drivers.sweep, cdadt.adapter.plots.profile
import cdadt.adapter.conformance_partials, cdadt.cli, cdadt.conformance
assert warnings.filters == filters, [f for f in warnings.filters if f not in filters]
assert warnings.showwarning is show and sys.stdout is stdout and sys.stderr is stderr
"""


@pytest.mark.slow
def test_importing_every_part_of_cdadt_changes_no_process_wide_state():
    completed = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=False)
    assert completed.returncode == 0, completed.stderr
    assert (completed.stdout, completed.stderr) == ("", "")


def test_the_public_tables_of_the_component_cannot_be_changed():
    import pytest

    from cdadt.adapter.mission import component

    for table in (component.NODE_INPUTS, component.WING_INPUTS):
        with pytest.raises(TypeError):
            table["CL"] = ("elsewhere", None)  # type: ignore[index]
