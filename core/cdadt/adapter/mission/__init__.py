"""What is flown: OpenConcept's sizing mission with an installed loads model's drag.

- :mod:`~cdadt.adapter.mission.component`: a loads model as an OpenMDAO component.
- :mod:`~cdadt.adapter.mission.aircraft`: the B738-class aircraft with that component's drag.
- :mod:`~cdadt.adapter.mission.analysis`: geometry, weights, MTOW closure and the full mission.
"""
