"""The aircraft numbers a sizing case must state, and the units the analysis reads them in.

The table itself is :data:`cdadt.schema.AIRCRAFT_INPUTS`, where every part of cdadt reads it;
it is named here too because a case is where a user meets it.
"""

from __future__ import annotations

from cdadt.schema import AIRCRAFT_INPUTS

__all__ = ["AIRCRAFT_INPUTS"]
