"""The models API: what a loads model receives, what it returns, and the class it subclasses.

Imports numpy only, so a model can be written and tested without OpenMDAO, OpenConcept or any
solver installed.
"""

from cdadt.models.buildup import compose
from cdadt.models.coefficients import AeroCoefficients
from cdadt.models.composite import CompositeLoads, CompositeWorkspace
from cdadt.models.errors import LoadsError
from cdadt.models.loads import AerodynamicLoads, FlightCondition
from cdadt.models.planform import Planform, TrapezoidalPlanform, WingSection

API_VERSION: tuple[int, int] = (1, 1)
"""The version of what a model author relies on: the hook, this API and the conformance check ids.

``(major, minor)``. A minor increase only adds (an optional class attribute, a check, a
name); a major increase may remove or change, and only what was deprecated for at least one
minor release before. See "Stability" in the documentation's *Writing a model*. A model states
the version it was written against in :attr:`AerodynamicLoads.REQUIRES_API`; discovery refuses
one written for a newer API. 1.1 added :attr:`AerodynamicLoads.REQUIRES_API`,
:attr:`AerodynamicLoads.ROLE`, :attr:`AerodynamicLoads.CHECK_OPTIONS` and the checks of
:data:`cdadt.conformance.suite.INTRODUCED`.
"""

__all__ = [
    "API_VERSION",
    "AeroCoefficients",
    "AerodynamicLoads",
    "CompositeLoads",
    "CompositeWorkspace",
    "FlightCondition",
    "LoadsError",
    "Planform",
    "TrapezoidalPlanform",
    "WingSection",
    "compose",
]
