"""The bridge to OpenMDAO and OpenConcept: any loads model, flown in the full sizing mission.

The only part of cdadt that imports OpenMDAO or OpenConcept.

- :class:`AerodynamicLoadsComp`: a loads model as an OpenMDAO component with analytic partials.
- :class:`JetTransportAircraft`: OpenConcept's B738 sizing aircraft with that component's drag.
- :class:`SizingMissionAnalysis`: the full mission with reserve, closed on MTOW.
- :class:`Study` / :func:`run_study`: a case flown to a :class:`StudyResult`.

The subpackages show the layers: :mod:`~cdadt.adapter.mission` (what is flown),
:mod:`~cdadt.adapter.solve` (how one case is solved: the study and its start strategies),
:mod:`~cdadt.adapter.drivers` (optimization and sweeps, each composing studies) and
:mod:`~cdadt.adapter.plots`. :mod:`~cdadt.adapter.openmdao_internals` holds every private
OpenMDAO name the others rely on. Importing the adapter changes nothing process-wide.
:func:`flown_conditions` reads what a flown mission handed its loads model at every node;
:func:`wing_corners` gives the wings at the corners of a case's bands.
"""

from cdadt.adapter.mission.aircraft import JetTransportAircraft, aircraft_factory
from cdadt.adapter.mission.analysis import SizingMissionAnalysis
from cdadt.adapter.mission.component import AerodynamicLoadsComp
from cdadt.adapter.solve.flown_conditions import FlownConditions, FlownPhase, flown_conditions, wing_corners
from cdadt.adapter.solve.study import StageReport, Study, StudyResult, run_study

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
