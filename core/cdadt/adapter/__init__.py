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
"""

from cdadt.adapter.mission.aircraft import JetTransportAircraft, aircraft_factory
from cdadt.adapter.mission.analysis import SizingMissionAnalysis
from cdadt.adapter.mission.component import AerodynamicLoadsComp
from cdadt.adapter.solve.study import StageReport, Study, StudyResult, run_study

__all__ = [
    "AerodynamicLoadsComp",
    "JetTransportAircraft",
    "SizingMissionAnalysis",
    "StageReport",
    "Study",
    "StudyResult",
    "aircraft_factory",
    "run_study",
]
