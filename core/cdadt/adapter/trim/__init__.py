"""Trimmed flight: the wing and the horizontal tail share the lift so that the moment about the CG vanishes.

``component``
    :class:`TrimmedLoadsComp`, which takes the place of the loads component in a trimmed mission:
    the lift and moment balance at every node, the drag that reaches OpenConcept, the static margin.
``relations``
    The named conceptual-design relations it uses (lift-curve slope, downwash, neutral point).
``tail``
    The horizontal tail's settings, from a case's ``[trim]`` section.
``report``
    What a trimmed study reports (static margin, neutral point, tail lift, trim drag).
"""

from cdadt.adapter.trim.component import (
    INPUT_NAMES,
    TRIM_INPUTS,
    TailSettings,
    TrimmedLoadsComp,
    tail_settings,
    untrimmed_drag_coefficient,
)

__all__ = [
    "INPUT_NAMES",
    "TRIM_INPUTS",
    "TailSettings",
    "TrimmedLoadsComp",
    "tail_settings",
    "untrimmed_drag_coefficient",
]
