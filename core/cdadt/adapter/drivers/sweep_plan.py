"""A sweep's plan and what its points gave: the case, the settings, the design's points, the results.

A plan is the case (as its raw table, so that a resume flies exactly it), the validated
:class:`~cdadt.cases.sweep.SweepSettings` and the design's points, expanded once by OpenMDAO's
``FullFactorialGenerator``, ``LatinHypercubeGenerator`` or ``ListGenerator``; every point is
validated as the case it is before the first one is flown.
"""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.utils.units import convert_units

from cdadt.adapter.solve.study import OpenMDAOUnits, check_units, resolve_model
from cdadt.cases import Case, CaseError, parse_case
from cdadt.cases.sweep import SweepBand, SweepLimits, SweepSettings
from cdadt.cases.validation import check_band
from cdadt.schema import WING_AREA, WING_ASPECT_RATIO

__all__ = ["PointResult", "SweepOutcome", "SweepPlan", "design_points", "wing_span"]


@dataclass(frozen=True)
class PointResult:
    """What one point of a sweep gave.

    Attributes
    ----------
    point : int
        The index in the design.
    inputs : Mapping[str, float]
        Each swept input, in its band's units.
    values : Mapping[str, float]
        Each of :data:`~cdadt.cases.sweep.RESULTS`; NaN where the mission failed (the span, a
        geometric quantity, is always there).
    converged : bool
        Whether the point's mission converged.
    wall_time_s : float
        The point's setup and solves.
    message : str
        Why the point failed; empty if it did not.
    diagnosis : str
        The kind of failure, where the study diagnoses it (e.g. ``bound``: the aircraft cannot
        fly the mission; ``nan``: an iterate left the physical domain), ``error`` for an error
        raised inside the point; empty otherwise.
    """

    point: int
    inputs: Mapping[str, float]
    values: Mapping[str, float]
    converged: bool
    wall_time_s: float
    message: str = ""
    diagnosis: str = ""

    def feasible(self, limits: SweepLimits) -> bool:
        """Return whether the point converged within the field-length and span limits."""
        return self.converged and not self.violated(limits)

    def violated(self, limits: SweepLimits) -> list[str]:
        """Return the limits a converged point lies beyond (``"TOFL"``, ``"span"``), in that order."""
        if not self.converged:
            return []
        beyond = [("TOFL", self.values["tofl_m"] > limits.tofl_m), ("span", self.values["span_m"] > limits.span_m)]
        return [name for name, exceeded in beyond if exceeded]

    def as_dict(self, limits: SweepLimits) -> dict[str, Any]:
        """Return the flat record ``--json`` and ``--csv`` show (NaN as ``None``)."""
        numbers = {**self.inputs, **self.values}
        return {
            "point": self.point,
            **{key: value if math.isfinite(value) else None for key, value in numbers.items()},
            "converged": self.converged,
            "feasible": self.feasible(limits),
            "violated": self.violated(limits),
            "wall_time_s": self.wall_time_s,
            "message": self.message,
            "diagnosis": self.diagnosis,
        }


@dataclass(frozen=True)
class SweepPlan:
    """A sweep to fly: the case (as its raw table, so a resume flies exactly it) and the design's points."""

    table: Mapping[str, Any]
    source: str
    settings: SweepSettings
    points: tuple[Mapping[str, float], ...]

    @classmethod
    def create(cls, table: Mapping[str, Any], source: str, settings: SweepSettings) -> SweepPlan:
        """Validate ``settings`` against the case and expand the design.

        Raises
        ------
        CaseError
            If the case or the sweep settings cannot be flown.
        """
        plan = cls(table, source, settings.validated(), ())
        case = plan.case()
        resolve_model(case.model, source)  # an unknown model is the sweep's refusal, not every point's failure
        check_units(case)
        _check_band_units(settings.bands, source)
        plan = replace(plan, points=tuple(design_points(plan.settings)))
        for index, point in enumerate(plan.points):
            # Every point is validated as the case it is, before the first one is flown.
            try:
                check_units(plan.point_case(point))
            except CaseError as exc:
                raise CaseError(f"sweep point {index} ({_describe(point)}): {exc}") from None
        return plan

    def case(self) -> Case:
        """Return the validated case every point starts from."""
        return parse_case(self.table, self.source)

    def point_case(self, inputs: Mapping[str, float]) -> Case:
        """Return the case of one point: the swept inputs as ``[overrides]``, validated like any case."""
        table = copy.deepcopy(dict(self.table))
        overrides = table.setdefault("overrides", {})
        for band in self.settings.bands:
            value = float(inputs[band.name])
            overrides[band.name] = value if band.units is None else {"value": value, "units": band.units}
        return parse_case(table, self.source)

    def save(self, path: Path) -> None:
        """Write the plan as JSON."""
        document = {
            "source": self.source,
            "table": self.table,
            "settings": asdict(self.settings),
            "points": [dict(point) for point in self.points],
        }
        path.write_text(json.dumps(document, indent=1))

    @classmethod
    def load(cls, path: Path) -> SweepPlan:
        """Read a plan written by :meth:`save`.

        Raises
        ------
        CaseError
            Naming the file, when it is not a plan this module wrote (damaged, truncated,
            foreign) or its case no longer validates.
        """
        try:
            document = json.loads(path.read_text())
            raw = document["settings"]
            settings = SweepSettings(
                **{
                    **raw,
                    "bands": tuple(
                        SweepBand(**{**band, "values": None if band["values"] is None else tuple(band["values"])})
                        for band in raw["bands"]
                    ),
                    "limits": SweepLimits(**raw["limits"]),
                }
            )
            points = tuple({str(name): float(value) for name, value in point.items()} for point in document["points"])
            plan = cls(document["table"], str(document["source"]), settings.validated(), points)
            if any(set(point) != {band.name for band in settings.bands} for point in points):
                raise ValueError("its points do not name the swept inputs")
            plan.case()  # an edited plan whose case no longer validates is not flown point after point
        except CaseError as exc:
            raise CaseError(f"the sweep plan {path} holds a case that cannot be flown: {exc}") from None
        except OSError as exc:
            raise CaseError(f"the sweep plan {path} cannot be read: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise CaseError(f"the sweep plan {path} is not text: it is damaged or not a cdadt sweep plan") from None
        except json.JSONDecodeError as exc:
            raise CaseError(f"the sweep plan {path} is damaged (not JSON: {exc})") from None
        except KeyError as exc:
            raise CaseError(f"the sweep plan {path} is not a cdadt sweep plan: it has no {exc}") from None
        except (TypeError, ValueError, AttributeError) as exc:
            raise CaseError(f"the sweep plan {path} is damaged or not a cdadt sweep plan: {exc}") from None
        return plan


@dataclass(frozen=True)
class SweepOutcome:
    """The state of a sweep's record after a run segment (on MPI rank 0)."""

    plan: SweepPlan
    record: Path
    results: tuple[PointResult, ...]
    computed: int
    ranks: int
    wall_time_s: float
    segment_files: tuple[Path, ...] = field(default=())
    provenance: Mapping[str, Any] | None = None
    """What this segment was flown with (:func:`cdadt.provenance.build_provenance`)."""

    @property
    def complete(self) -> bool:
        """Whether every point of the design is in the record."""
        return len(self.results) == len(self.plan.points)


def design_points(settings: SweepSettings) -> list[dict[str, float]]:
    """Expand a validated design into its points, with OpenMDAO's DOE generators.

    Full factorial: every combination of each band's levels, the first band varying fastest.
    A full-factorial design is generated over each band's level *indices*, so that explicit
    ``values`` and ``n`` evenly spaced levels go through the same generator.
    """
    bands = settings.bands
    if settings.design == "lhs":
        meta = {
            band.name: {"size": 1, "distributed": False, "lower": band.lower, "upper": band.upper} for band in bands
        }
        generator = om.LatinHypercubeGenerator(samples=settings.samples, seed=settings.seed)
        return [{name: float(np.asarray(value).item()) for name, value in case} for case in generator(meta)]
    levels = {band.name: band.levels() for band in bands}
    if settings.design == "list":
        count = len(next(iter(levels.values())))
        cases = om.ListGenerator([[(name, values[i]) for name, values in levels.items()] for i in range(count)])
        return [{name: float(value) for name, value in case} for case in cases({key: {} for key in levels})]
    meta = {
        name: {"size": 1, "distributed": False, "lower": 0.0, "upper": len(values) - 1.0}
        for name, values in levels.items()
    }
    generator = om.FullFactorialGenerator(levels={name: len(values) for name, values in levels.items()})
    return [
        {name: levels[name][round(float(np.asarray(index).item()))] for name, index in case} for case in generator(meta)
    ]


def _describe(point: Mapping[str, float]) -> str:
    return ", ".join(f"{name}={value:.6g}" for name, value in point.items())


def wing_span(case: Case) -> float:
    """Return the span of the case's wing, in metres: √(S_ref·AR)."""
    aircraft = case.aircraft_inputs()
    area = aircraft[WING_AREA]
    area_m2 = convert_units(area.value, area.units, "m**2")
    return math.sqrt(area_m2 * aircraft[WING_ASPECT_RATIO].value)


def _check_band_units(bands: Sequence[SweepBand], source: str) -> None:
    for band in bands:
        bounds = band.values if band.values is not None else (band.lower, band.upper)
        check_band(f"{source}: sweep.vary.{band.name}", band.name, bounds, band.units, OpenMDAOUnits)
