"""Trade studies: one case flown at every point of a design, through OpenMDAO's ``DOEDriver``.

A sweep is a *plan* (the case, the :class:`~cdadt.cases.sweep.SweepSettings` and the design's
points, expanded once by OpenMDAO's ``FullFactorialGenerator``, ``LatinHypercubeGenerator`` or
``ListGenerator``) and a *record*. Each point is a whole :class:`~cdadt.adapter.study.Study` (its
own problem and workspace, from the same starting guesses, so a point's numbers do not depend on
which points ran before it or on which rank).

The record. For ``--record sweep.db`` the run writes

- ``sweep.db.parts/plan.json``: the plan, so that ``--resume sweep.db`` needs nothing else;
- ``sweep.db.parts/segment-K.rank-R.db``: one ``SqliteRecorder`` database per run segment K
  (the first run, then each resume) and MPI rank R, committed point by point, so a sweep killed
  at any moment keeps every finished point;
- ``sweep.db``: when the segment ends, every recorded point in design order, one ordinary
  ``SqliteRecorder`` database that ``om.CaseReader`` opens.

Each recorded case holds the design variables (``point``, the index in the design, and every
swept input in its band's units), the summary quantities of ``cdadt run``, the span, the
``converged`` flag, the ``message`` (why a point failed) and its ``diagnosis`` (what kind of
failure). OpenMDAO 3.41's ``DOEDriver`` records every case with ``success = 1`` whatever
happened, so these outputs are the record of a failure.

Under MPI every rank runs its own ``DOEDriver`` on ``MPI.COMM_SELF`` over its round-robin share
of the pending points (``DOEDriver``'s own split), rather than ``run_parallel`` on the world: with
one process per model OpenMDAO's parallel mode still demands PETSc's distributed vectors, and
per-rank databases of one run segment never share a metadata file that a rerun could find stale.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import shutil
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import openmdao.api as om
from openmdao.drivers.doe_generators import DOEGenerator
from openmdao.utils.units import convert_units

from cdadt.adapter.study import OpenMDAOUnits, Study, check_units, resolve_model
from cdadt.cases import Case, CaseError, parse_case
from cdadt.cases.sweep import RESULTS, SweepBand, SweepLimits, SweepSettings
from cdadt.cases.validation import check_band

__all__ = [
    "POINT",
    "PointResult",
    "SweepOutcome",
    "SweepPlan",
    "check_record",
    "design_points",
    "fly_point",
    "read_points",
    "run_sweep",
    "world_communicator",
]

POINT = "point"
"""The design variable holding a point's index in the design: how a record names its points."""

_UNITS = {"mtow_kg": "kg", "oew_kg": "kg", "block_fuel_kg": "kg", "total_fuel_kg": "kg", "tofl_m": "m", "span_m": "m"}
_PLAN = "plan.json"
_SEGMENT = re.compile(r"segment-(\d+)\.rank-(\d+)\.db")
Progress = Callable[[str], None]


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
        return self.converged and self.values["tofl_m"] <= limits.tofl_m and self.values["span_m"] <= limits.span_m

    def as_dict(self, limits: SweepLimits) -> dict[str, Any]:
        """Return the flat record ``--json`` and ``--csv`` show (NaN as ``None``)."""
        numbers = {**self.inputs, **self.values}
        return {
            "point": self.point,
            **{key: value if math.isfinite(value) else None for key, value in numbers.items()},
            "converged": self.converged,
            "feasible": self.feasible(limits),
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
            Naming the file, when it is not a plan this module wrote (damaged, truncated, foreign).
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


def fly_point(plan: SweepPlan, point: int, inputs: Mapping[str, float], comm: Any = None) -> PointResult:
    """Fly the case of one point of ``plan``; never raise for a point that cannot be flown.

    A mission that does not converge, a loads model refusing the planform or any other error
    inside the point is a failed point with its message, so that the sweep goes on.
    """
    start = time.perf_counter()
    values = dict.fromkeys(RESULTS, math.nan)
    try:
        case = plan.point_case(inputs)
        values["span_m"] = _span(case)
        result = Study(case, comm=comm).run()
    except Exception as exc:
        # Any error of one point (a model refusing a planform, a NaN in the mission) is that
        # point's failure, never the sweep's.
        message = f"{type(exc).__name__}: {exc}"
        return PointResult(point, dict(inputs), values, False, time.perf_counter() - start, message, "error")
    if result.converged:
        values.update({key: getattr(result, key) for key in RESULTS if key != "span_m"})
    # A study that diagnoses its failures says what kind each is.
    diagnosis = getattr(result, "diagnosis", None)
    kind = "" if result.converged else str(getattr(diagnosis, "kind", "") or "")
    elapsed = time.perf_counter() - start
    return PointResult(point, dict(inputs), values, result.converged, elapsed, result.message or "", kind)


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


class _PendingPoints(DOEGenerator):
    """The points of a design not yet recorded, this rank's round-robin share of them."""

    def __init__(self, points: Sequence[Mapping[str, float]], indices: Sequence[int]) -> None:
        super().__init__()
        self._points = points
        self._indices = indices

    def __call__(self, design_vars, model=None) -> Iterator[list[tuple[str, float]]]:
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


def _problem(
    bands: tuple[SweepBand, ...],
    evaluate,
    generator: DOEGenerator,
    record: Path,
    comm,
    on_recorded: Callable[[], None] | None = None,
) -> om.Problem:
    problem = om.Problem(comm=comm, reports=False)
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
    return sorted((path for path in parts.iterdir() if _SEGMENT.fullmatch(path.name)), key=_segment_order)


def run_sweep(
    record: Path,
    plan: SweepPlan | None = None,
    *,
    comm: Any = None,
    progress: Progress | None = None,
) -> SweepOutcome | None:
    """Fly the points of a sweep not yet in its record; return the outcome on rank 0 (``None`` elsewhere).

    Parameters
    ----------
    record : Path
        The record's file name (see the module docstring for what is written beside it).
    plan : SweepPlan, optional
        A new sweep. ``None`` resumes the one recorded in ``record``'s plan.
    comm : MPI communicator, optional
        ``MPI.COMM_WORLD`` under MPI (every rank calls this); ``None`` for a serial run.
    progress : callable, optional
        Called with one line per finished point (done / total, time left) and per step.

    Raises
    ------
    CaseError
        A new sweep over an existing record, or a resume without one.
    """
    say = progress or (lambda line: None)
    new = plan is not None
    rank, size = (0, 1) if comm is None else (comm.rank, comm.size)
    start = time.perf_counter()
    shared = None
    if rank == 0:
        try:
            shared = _prepare(Path(record), plan)
        except CaseError as exc:
            shared = exc
    if comm is not None:
        shared = comm.bcast(shared, root=0)
    if isinstance(shared, CaseError):
        raise shared
    plan, done, segment = shared
    record = Path(record)
    pending = [index for index in range(len(plan.points)) if index not in done]
    mine = pending[rank::size]
    if rank == 0:
        where = f" on {size} MPI ranks" if size > 1 else ""
        say(f"{len(plan.points)} points, {len(done)} already recorded, {len(pending)} to fly{where}")
    bands = plan.settings.bands
    self_comm = None if comm is None else _comm_self()
    clock = _Clock(len(mine), rank if size > 1 else None, say)

    def evaluate(point: int, inputs: Mapping[str, float]) -> PointResult:
        clock.last = fly_point(plan, point, inputs, comm=self_comm)
        return clock.last

    if mine:
        segment_file = parts_directory(record) / f"segment-{segment}.rank-{rank}.db"
        try:
            problem = _problem(bands, evaluate, _PendingPoints(plan.points, mine), segment_file, self_comm, clock.tick)
            try:
                problem.run_driver()
            finally:
                problem.cleanup()
        except Exception:
            if new and size == 1 and not read_points(segment_files(record), bands):
                # A sweep that failed before its first point is no sweep to resume: leave nothing behind.
                shutil.rmtree(parts_directory(record), ignore_errors=True)
            raise
    if comm is not None:
        comm.barrier()
    if rank != 0:
        return None
    segments = segment_files(record)
    results = read_points(segments, bands)
    _write_record(record, plan, results)
    say(f"wrote {record} ({len(results)} of {len(plan.points)} points)")
    return SweepOutcome(
        plan=plan,
        record=record,
        results=tuple(results[index] for index in sorted(results)),
        computed=len(pending),
        ranks=size,
        wall_time_s=time.perf_counter() - start,
        segment_files=tuple(segments),
    )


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
    plan_file = parts / _PLAN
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
        raise CaseError(
            f"--record {record}: {parts} exists but holds no sweep plan; remove it or give another --record"
        )
    folder = record.parent
    if not folder.is_dir():
        raise CaseError(f"--record {record}: the directory {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CaseError(f"--record {record} cannot be written (permission denied in {str(folder)!r})")
    return None


def _prepare(record: Path, plan: SweepPlan | None) -> tuple[SweepPlan, set[int], int]:
    """On rank 0: write or read the plan, find the recorded points and the next segment number."""
    parts = parts_directory(record)
    plan_file = parts / _PLAN
    if plan is None:
        plan = check_record(record, resume=True)
        assert plan is not None
    else:
        check_record(record, resume=False)
        parts.mkdir(parents=True)
        try:
            plan.save(plan_file)
        except BaseException:
            shutil.rmtree(parts, ignore_errors=True)  # a plan half written is no sweep to resume
            raise
    segments = segment_files(record)
    done = set(read_points(segments, plan.settings.bands))
    segment = 1 + max((_segment_order(path)[0] for path in segments), default=-1)
    return plan, done, segment


def _write_record(record: Path, plan: SweepPlan, results: Mapping[int, PointResult]) -> None:
    """Write every recorded point, in design order, to one database (replacing it atomically)."""
    temporary = record.with_name(record.name + ".writing")

    def replay(point: int, inputs: Mapping[str, float]) -> PointResult:
        return results[point]

    bands = plan.settings.bands
    problem = _problem(bands, replay, _PendingPoints(plan.points, sorted(results)), temporary, _comm_self())
    try:
        problem.run_driver()
    finally:
        problem.cleanup()
    os.replace(temporary, record)


class _Clock:
    """Progress lines: points done of this rank's share, and an estimate of the time left."""

    def __init__(self, total: int, rank: int | None, say: Progress) -> None:
        self._total, self._rank, self._say = total, rank, say
        self._done = 0
        self._start = time.perf_counter()
        self.last: PointResult | None = None

    def tick(self) -> None:
        """Report the last point evaluated, now that it is in the record."""
        result = self.last
        if result is None:
            return
        self.last = None
        self._done += 1
        elapsed = time.perf_counter() - self._start
        left = elapsed / self._done * (self._total - self._done)
        inputs = ", ".join(f"{name.rsplit('|', 1)[-1]}={value:.6g}" for name, value in result.inputs.items())
        status = "converged" if result.converged else "FAILED"
        who = "" if self._rank is None else f"rank {self._rank}: "
        line = (
            f"{who}[{self._done}/{self._total}] point {result.point} ({inputs}) {status} in {result.wall_time_s:.1f} s"
        )
        self._say(f"{line}; about {_duration(left)} left" if self._done < self._total else f"{line}; done")
        if not result.converged:
            self._say(f"{who}point {result.point}: {result.message}")


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    minutes, seconds = divmod(seconds, 60)
    if minutes < 60:
        return f"{minutes} min {seconds:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


def _segment_order(path: Path) -> tuple[int, int]:
    # segment-K.rank-R.db
    segment, rank = _SEGMENT.fullmatch(path.name).groups()  # type: ignore[union-attr]
    return int(segment), int(rank)


def world_communicator() -> Any:
    """Return ``MPI.COMM_WORLD`` when this process is one of several MPI ranks, else ``None``.

    OpenMDAO's own test: mpi4py importable and more than one rank (``OPENMDAO_USE_MPI=0`` turns
    MPI off).
    """
    from openmdao.utils.mpi import MPI

    return None if MPI is None else MPI.COMM_WORLD


def _comm_self() -> Any:
    # Under MPI every problem a rank builds is its own; OpenMDAO's default would be the world.
    from openmdao.utils.mpi import MPI

    return MPI.COMM_SELF if MPI is not None else None


def _describe(point: Mapping[str, float]) -> str:
    return ", ".join(f"{name}={value:.6g}" for name, value in point.items())


def _span(case: Case) -> float:
    aircraft = case.aircraft_inputs()
    area = aircraft["ac|geom|wing|S_ref"]
    area_m2 = convert_units(area.value, area.units, "m**2")
    return math.sqrt(area_m2 * aircraft["ac|geom|wing|AR"].value)


def _check_band_units(bands: Sequence[SweepBand], source: str) -> None:
    for band in bands:
        bounds = band.values if band.values is not None else (band.lower, band.upper)
        check_band(f"{source}: sweep.vary.{band.name}", band.name, bounds, band.units, OpenMDAOUnits)
