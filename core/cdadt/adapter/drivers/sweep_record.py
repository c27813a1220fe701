"""A sweep's record: OpenMDAO's ``DOEDriver`` over one component per point, and its databases.

Each recorded case holds the design variables (``point``, the index in the design, and every
swept input in its band's units), the summary quantities of ``cdadt run``, the span, the
``converged`` flag, the ``message`` (why a point failed) and its ``diagnosis`` (what kind of
failure). OpenMDAO 3.41's ``DOEDriver`` records every case with ``success = 1`` whatever
happened, so these outputs are the record of a failure. A run segment writes one database per
MPI rank, committed point by point; :func:`write_record` merges them, in design order, into the
one database ``om.CaseReader`` opens.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import openmdao.api as om
from openmdao.drivers.doe_generators import DOEGenerator

from cdadt.adapter.drivers.provenance_record import record_provenance
from cdadt.adapter.drivers.sweep_plan import PointResult, SweepPlan
from cdadt.cases import CaseError
from cdadt.cases.sweep import RESULTS, SweepBand
from cdadt.schema import RESULTS as SCHEMA_RESULTS
from cdadt.schema import SPAN_KEY

__all__ = [
    "PLAN_FILE",
    "POINT",
    "PendingPoints",
    "SweepPointComp",
    "check_record",
    "comm_self",
    "doe_problem",
    "parts_directory",
    "read_points",
    "segment_files",
    "segment_order",
    "write_record",
]

POINT = "point"
"""The design variable holding a point's index in the design: how a record names its points."""

PLAN_FILE = "plan.json"
"""The plan's file name in a record's ``.parts`` directory."""

_UNITS = {**{key: entry.units for key, entry in SCHEMA_RESULTS.items()}, SPAN_KEY: "m"}
_SEGMENT = re.compile(r"segment-(\d+)\.rank-(\d+)\.db")


class SweepPointComp(om.ExplicitComponent):
    """One sweep point as a component: the swept inputs in, the point's recorded results out.

    It has no partials: a design of experiments differentiates nothing, and the mission inside
    has its own analytic derivatives.

    .. rubric:: Options

    bands : tuple of SweepBand
        The swept inputs (their names and units).
    evaluate : callable
        ``evaluate(point, inputs) -> PointResult``.
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("bands", types=tuple, desc="the swept inputs")
        self.options.declare("evaluate", recordable=False, desc="evaluate(point, inputs) -> PointResult")

    def setup(self) -> None:
        """Add the design inputs and the recorded outputs."""
        self.add_input(POINT, 0.0, desc="index of the point in the design")
        for band in self.options["bands"]:
            self.add_input(band.name, 0.0, units=band.units)
        for key in RESULTS:
            self.add_output(key, math.nan, units=_UNITS[key])
        self.add_output("converged", 0.0, desc="1 if the point's mission converged")
        self.add_output("wall_time_s", 0.0, units="s")
        # Set to the point's index only once the point is finished, so that a record written
        # while a point was interrupted (OpenMDAO records on the way out) is recognisably stale.
        self.add_output("finished_point", -1.0)
        self.add_discrete_output("message", "")
        self.add_discrete_output("diagnosis", "")

    def compute(self, inputs, outputs, discrete_inputs=None, discrete_outputs=None) -> None:
        """Evaluate the point; a failure is an output (``converged`` 0 and its ``message``), not an exception."""
        outputs["finished_point"] = -1.0
        point = round(float(inputs[POINT].item()))
        swept = {band.name: float(inputs[band.name].item()) for band in self.options["bands"]}
        result: PointResult = self.options["evaluate"](point, swept)
        for key in RESULTS:
            outputs[key] = result.values[key]
        outputs["converged"] = float(result.converged)
        outputs["wall_time_s"] = result.wall_time_s
        discrete_outputs["message"] = result.message
        discrete_outputs["diagnosis"] = result.diagnosis
        outputs["finished_point"] = float(point)


class PendingPoints(DOEGenerator):
    """The points of a design not yet recorded, this rank's round-robin share of them."""

    def __init__(self, points: Sequence[Mapping[str, float]], indices: Sequence[int]) -> None:
        super().__init__()
        self._points = points
        self._indices = indices

    def __call__(self, design_vars, model=None) -> Iterator[list[tuple[str, float]]]:
        """Yield each pending point as the design variables' values, its index first."""
        for index in self._indices:
            yield [(POINT, float(index)), *self._points[index].items()]


class _SegmentRecorder(om.SqliteRecorder):
    """A ``SqliteRecorder`` that reports each point once it is committed, not merely computed."""

    def __init__(self, filepath: str, on_recorded: Callable[[], None] | None) -> None:
        super().__init__(filepath, record_viewer_data=False)
        self._on_recorded = on_recorded

    def record_iteration_driver(self, driver, data, metadata) -> None:
        super().record_iteration_driver(driver, data, metadata)
        if self._on_recorded is not None:
            self._on_recorded()


def doe_problem(
    bands: tuple[SweepBand, ...],
    evaluate,
    generator: DOEGenerator,
    record: Path,
    comm,
    on_recorded: Callable[[], None] | None = None,
    provenance: tuple[Mapping[str, Any] | None, Sequence[Mapping[str, Any]]] = (None, ()),
) -> om.Problem:
    """Return the set-up ``DOEDriver`` problem that evaluates ``generator``'s points into ``record``.

    ``evaluate(point, inputs) -> PointResult`` flies (or replays) one point; ``on_recorded`` is
    called once each point is committed to the database. ``provenance`` (this run's and the
    history of earlier ones) is recorded as root-model metadata
    (:mod:`~cdadt.adapter.drivers.provenance_record`).
    """
    problem = om.Problem(comm=comm, reports=False)
    record_provenance(problem, *provenance)
    design = problem.model.add_subsystem("design", om.IndepVarComp(), promotes=["*"])
    design.add_output(POINT, 0.0)
    problem.model.add_design_var(POINT)
    for band in bands:
        design.add_output(band.name, 0.0, units=band.units)
        problem.model.add_design_var(band.name, units=band.units)
    problem.model.add_subsystem("sweep", SweepPointComp(bands=bands, evaluate=evaluate), promotes=["*"])
    driver = problem.driver = om.DOEDriver(generator)
    driver.recording_options["record_outputs"] = True
    driver.recording_options["record_inputs"] = False
    driver.recording_options["includes"] = ["*"]
    # Absolute: OpenMDAO puts a relative recorder path under the problem's own output directory.
    driver.add_recorder(_SegmentRecorder(str(Path(record).resolve()), on_recorded))
    problem.setup()
    return problem


def read_points(paths: Sequence[Path], bands: Sequence[SweepBand]) -> dict[int, PointResult]:
    """Return every finished point recorded in ``paths`` (the first record of a point wins).

    A database cut short before its first case, or a case recorded while its point was
    interrupted, holds no finished point and is skipped.
    """
    found: dict[int, PointResult] = {}
    for path in paths:
        try:
            cases = om.CaseReader(str(path)).get_cases("driver", recurse=False)
        except Exception:
            # Killed while the database was being created: nothing was finished in it.
            continue
        for recorded in cases:
            try:
                outputs = recorded.outputs
                point = round(float(outputs[POINT].item()))
                if round(float(outputs["finished_point"].item())) != point or point in found:
                    continue
                found[point] = PointResult(
                    point=point,
                    inputs={band.name: float(outputs[band.name].item()) for band in bands},
                    values={key: float(outputs[key].item()) for key in RESULTS},
                    converged=bool(outputs["converged"].item()),
                    wall_time_s=float(outputs["wall_time_s"].item()),
                    message=str(outputs["message"]),
                    diagnosis=str(outputs["diagnosis"]),
                )
            except (KeyError, AttributeError, TypeError, ValueError) as exc:
                raise CaseError(
                    f"{path} does not record this sweep's points ({type(exc).__name__}: {exc}): it belongs to "
                    f"another sweep or is damaged; move it out of {path.parent} to resume"
                ) from None
    return found


def parts_directory(record: Path) -> Path:
    """Return the directory holding a record's plan and run segments."""
    return record.with_name(record.name + ".parts")


def segment_files(record: Path) -> list[Path]:
    """Return the run segments' databases of a record, oldest first."""
    parts = parts_directory(record)
    if not parts.is_dir():
        return []
    return sorted((path for path in parts.iterdir() if _SEGMENT.fullmatch(path.name)), key=segment_order)


def write_record(
    record: Path,
    plan: SweepPlan,
    results: Mapping[int, PointResult],
    provenance: tuple[Mapping[str, Any] | None, Sequence[Mapping[str, Any]]] = (None, ()),
) -> None:
    """Write every recorded point, in design order, to one database (replacing it atomically)."""
    temporary = record.with_name(record.name + ".writing")

    def replay(point: int, inputs: Mapping[str, float]) -> PointResult:
        return results[point]

    bands = plan.settings.bands
    points = PendingPoints(plan.points, sorted(results))
    problem = doe_problem(bands, replay, points, temporary, comm_self(), provenance=provenance)
    try:
        problem.run_driver()
    finally:
        problem.cleanup()
    os.replace(temporary, record)


def segment_order(path: Path) -> tuple[int, int]:
    """Return (segment, rank) of a run segment's database, ``segment-K.rank-R.db``."""
    segment, rank = _SEGMENT.fullmatch(path.name).groups()  # type: ignore[union-attr]
    return int(segment), int(rank)


def check_record(record: Path, *, resume: bool) -> SweepPlan | None:
    """Refuse a record a new sweep cannot write, or one ``--resume`` cannot finish; return a resumed plan.

    Raises
    ------
    CaseError
        Naming the record and what is wrong: a sweep already there (a new sweep), no plan or a
        damaged or foreign one (a resume), a directory, a file that is not a sweep's, a
        directory that does not exist or cannot be written.
    """
    record = Path(record)
    option = "--resume" if resume else "--record"
    if record.is_dir() or record.name in ("", ".", ".."):
        raise CaseError(f"{option} {record} is a directory; give the record's file name")
    parts = parts_directory(record)
    plan_file = parts / PLAN_FILE
    if resume:
        if not plan_file.is_file():
            raise CaseError(
                f"--resume {record}: no sweep plan at {plan_file}; was the sweep started with --record {record}?"
            )
        try:
            return SweepPlan.load(plan_file)
        except CaseError as exc:
            raise CaseError(f"--resume {record}: {exc}") from None
    if plan_file.exists():
        raise CaseError(
            f"{record} already has a sweep: finish it with --resume {record}, or remove {record} and {parts}"
        )
    if record.exists() or record.is_symlink():
        kind = "a regular file" if record.is_file() else "not a regular file (a device, FIFO or socket)"
        raise CaseError(
            f"--record {record} exists and is {kind} without a sweep plan beside it ({plan_file}): "
            "not a sweep record; give another --record"
        )
    if parts.exists():
        raise CaseError(f"--record {record}: {parts} exists without a sweep plan; remove it or give another --record")
    folder = record.parent
    if not folder.is_dir():
        raise CaseError(f"--record {record}: the directory {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CaseError(f"--record {record} cannot be written (permission denied in {str(folder)!r})")
    return None


def comm_self() -> Any:
    """Return ``MPI.COMM_SELF`` under MPI, else ``None``: every problem a rank builds is its own.

    OpenMDAO's default communicator would be the world.
    """
    from openmdao.utils.mpi import MPI

    return MPI.COMM_SELF if MPI is not None else None
