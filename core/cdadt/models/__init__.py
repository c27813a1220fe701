"""The models API: what a loads model receives, what it returns, and the class it subclasses.

Imports numpy only, so a model can be written and tested without OpenMDAO, OpenConcept or any
solver installed.
"""

from cdadt.models.coefficients import AeroCoefficients
from cdadt.models.errors import LoadsError
from cdadt.models.loads import AerodynamicLoads, FlightCondition
from cdadt.models.planform import Planform, TrapezoidalPlanform, WingSection

__all__ = [
    "AeroCoefficients",
    "AerodynamicLoads",
    "FlightCondition",
    "LoadsError",
    "Planform",
    "TrapezoidalPlanform",
    "WingSection",
]
