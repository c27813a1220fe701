"""The bridge to OpenMDAO and OpenConcept: any loads model, flown in the full sizing mission.

The only part of cdadt that imports OpenMDAO or OpenConcept.

- :class:`AerodynamicLoadsComp`: a loads model as an OpenMDAO component with analytic partials.
- :class:`JetTransportAircraft`: OpenConcept's B738 sizing aircraft with that component's drag.
- :class:`SizingMissionAnalysis`: the full mission with reserve, closed on MTOW.
- :class:`Study` / :func:`run_study`: a case flown to a :class:`StudyResult`.
- :func:`flown_conditions`: what a flown mission handed its loads model at every node;
  :func:`wing_corners`: the wings at the corners of a case's bands.
"""

from cdadt.adapter import _quiet_import  # noqa: F401 -- first: OpenConcept imported without its tqdm hint
from cdadt.adapter.aircraft import JetTransportAircraft, aircraft_factory
from cdadt.adapter.analysis import SizingMissionAnalysis
from cdadt.adapter.component import AerodynamicLoadsComp
from cdadt.adapter.flown_conditions import FlownConditions, FlownPhase, flown_conditions, wing_corners
from cdadt.adapter.study import StageReport, Study, StudyResult, run_study

__all__ = [
    "AerodynamicLoadsComp",
    "FlownConditions",
    "FlownPhase",
    "JetTransportAircraft",
    "SizingMissionAnalysis",
    "StageReport",
    "Study",
    "StudyResult",
    "aircraft_factory",
    "flown_conditions",
    "run_study",
    "wing_corners",
]
