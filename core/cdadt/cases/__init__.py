"""Sizing cases: TOML files naming the aircraft, the mission and the loads model to fly.

Standard library only (``tomllib``), so a case can be read and validated without OpenMDAO.
The default case, ``b738.toml``, ships inside this package: OpenConcept's B738 sizing example
flown with the ``parabolic_polar`` model. Every command reads its case through
:func:`~cdadt.cases.loader.load`; every section is validated through :mod:`cdadt.cases.validation`.
"""

from __future__ import annotations

from cdadt.cases.band import Band, parse_band
from cdadt.cases.case import (
    PHASES,
    Case,
    MissionProfile,
    ModelChoice,
    PhaseProfile,
    Quantity,
    SolverSettings,
    parse_case,
    parse_model,
)
from cdadt.cases.errors import CaseError
from cdadt.cases.files import default_case_path, read_case_table
from cdadt.cases.inputs import AIRCRAFT_INPUTS
from cdadt.cases.loader import LoadedCase, load, load_case, model_choice
from cdadt.cases.optimize import OptimizeSettings, optimize_case_path
from cdadt.cases.settings import apply_setting, apply_settings, parse_setting

__all__ = [
    "AIRCRAFT_INPUTS",
    "PHASES",
    "Band",
    "Case",
    "CaseError",
    "LoadedCase",
    "MissionProfile",
    "ModelChoice",
    "OptimizeSettings",
    "PhaseProfile",
    "Quantity",
    "SolverSettings",
    "apply_setting",
    "apply_settings",
    "default_case_path",
    "load",
    "load_case",
    "model_choice",
    "optimize_case_path",
    "parse_band",
    "parse_case",
    "parse_model",
    "parse_setting",
    "read_case_table",
]
