"""Trade studies: one case flown at every point of a design, through OpenMDAO's ``DOEDriver``.

A sweep is a *plan* (the case, the :class:`~cdadt.cases.sweep.SweepSettings` and the design's
points, expanded once by OpenMDAO's ``FullFactorialGenerator``, ``LatinHypercubeGenerator`` or
``ListGenerator``) and a *record*. Each point is a whole :class:`~cdadt.adapter.solve.study.Study` (its
own problem and workspace, from the same starting guesses, so a point's numbers do not depend on
which points ran before it or on which rank).

The plan is :mod:`~cdadt.adapter.drivers.sweep_plan`, the record
:mod:`~cdadt.adapter.drivers.sweep_record`. For ``--record sweep.db`` the run writes

- ``sweep.db.parts/plan.json``: the plan, so that ``--resume sweep.db`` needs nothing else;
- ``sweep.db.parts/segment-K.rank-R.db``: one ``SqliteRecorder`` database per run segment K
  (the first run, then each resume) and MPI rank R, committed point by point, so a sweep killed
  at any moment keeps every finished point;
- ``sweep.db``: when the segment ends, every recorded point in design order, one ordinary
  ``SqliteRecorder`` database that ``om.CaseReader`` opens.

Every database holds the provenance of the run that wrote it (:mod:`cdadt.provenance`) as
root-model metadata, and ``sweep.db`` that of every segment as well
(:mod:`cdadt.adapter.drivers.provenance_record`). A resume whose provenance differs from a
segment's in what changes numbers (versions, the resolved case, the model) is refused, naming
the difference, unless forced.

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

import math
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from cdadt.adapter.drivers.provenance_record import resume_provenance
from cdadt.adapter.drivers.sweep_plan import PointResult, SweepOutcome, SweepPlan, design_points, wing_span
from cdadt.adapter.drivers.sweep_record import (
    PLAN_FILE,
    POINT,
    PendingPoints,
    check_record,
    comm_self,
    doe_problem,
    parts_directory,
    read_points,
    segment_files,
    segment_order,
    write_record,
)
from cdadt.adapter.solve.study import Study, resolve_model
from cdadt.cases import CaseError
from cdadt.cases.sweep import RESULTS

__all__ = [
    "POINT",
    "PointResult",
    "SweepOutcome",
    "SweepPlan",
    "check_record",
    "comm_self",
    "design_points",
    "fly_point",
    "read_points",
    "run_sweep",
    "segment_files",
    "world_communicator",
]

Progress = Callable[[str], None]


def fly_point(plan: SweepPlan, point: int, inputs: Mapping[str, float], comm: Any = None) -> PointResult:
    """Fly the case of one point of ``plan``; never raise for a point that cannot be flown.

    A mission that does not converge, a loads model refusing the planform or any other error
    inside the point is a failed point with its message, so that the sweep goes on.
    """
    start = time.perf_counter()
    values = dict.fromkeys(RESULTS, math.nan)
    try:
        case = plan.point_case(inputs)
        values["span_m"] = wing_span(case)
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


def run_sweep(
    record: Path,
    plan: SweepPlan | None = None,
    *,
    comm: Any = None,
    progress: Progress | None = None,
    command: Sequence[str] | None = None,
    force: bool = False,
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
    command : sequence of str, optional
        The command line the provenance names (default: this process's).
    force : bool
        Resume even when the record's provenance differs from this run's in what changes numbers;
        the record then holds both.

    Raises
    ------
    CaseError
        A new sweep over an existing record, a resume without one or whose provenance differs
        (unless ``force``), or a model no mission can fly, before any point is flown.
    """
    say = progress or (lambda line: None)
    new = plan is not None
    rank, size = (0, 1) if comm is None else (comm.rank, comm.size)
    start = time.perf_counter()
    shared = None
    if rank == 0:
        try:
            shared = _prepare(Path(record), plan, command, force, say)
        except CaseError as exc:
            shared = exc
    if comm is not None:
        shared = comm.bcast(shared, root=0)
    if isinstance(shared, CaseError):
        raise shared
    plan, done, segment, provenance, history = shared
    record = Path(record)
    pending = [index for index in range(len(plan.points)) if index not in done]
    mine = pending[rank::size]
    if rank == 0:
        where = f" on {size} MPI ranks" if size > 1 else ""
        say(f"{len(plan.points)} points, {len(done)} already recorded, {len(pending)} to fly{where}")
    bands = plan.settings.bands
    self_comm = None if comm is None else comm_self()
    clock = _Clock(len(mine), rank if size > 1 else None, say)

    def evaluate(point: int, inputs: Mapping[str, float]) -> PointResult:
        clock.last = fly_point(plan, point, inputs, comm=self_comm)
        return clock.last

    if mine:
        segment_file = parts_directory(record) / f"segment-{segment}.rank-{rank}.db"
        points = PendingPoints(plan.points, mine)
        try:
            problem = doe_problem(bands, evaluate, points, segment_file, self_comm, clock.tick, (provenance, ()))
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
    write_record(record, plan, results, (provenance, [*history, provenance]))
    say(f"wrote {record} ({len(results)} of {len(plan.points)} points)")
    return SweepOutcome(
        plan=plan,
        record=record,
        results=tuple(results[index] for index in sorted(results)),
        computed=len(pending),
        ranks=size,
        wall_time_s=time.perf_counter() - start,
        segment_files=tuple(segments),
        provenance=provenance,
    )


def _prepare(
    record: Path, plan: SweepPlan | None, command: Sequence[str] | None, force: bool, say: Progress
) -> tuple[SweepPlan, set[int], int, dict[str, Any], list[dict[str, Any]]]:
    """On rank 0: write or read the plan, find the recorded points, the next segment and the provenances."""
    parts = parts_directory(record)
    plan_file = parts / PLAN_FILE
    if plan is None:
        plan = check_record(record, resume=True)
        assert plan is not None
    else:
        check_record(record, resume=False)
        resolve_model(plan.case().model, plan.source)  # a model no mission can fly: refused before the record
        parts.mkdir(parents=True)
        try:
            plan.save(plan_file)
        except BaseException:
            shutil.rmtree(parts, ignore_errors=True)  # a plan half written is no sweep to resume
            raise
    segments = segment_files(record)
    done = set(read_points(segments, plan.settings.bands))
    segment = 1 + max((segment_order(path)[0] for path in segments), default=-1)
    provenance, history = resume_provenance(record, plan.case(), segments, command=command, force=force, say=say)
    return plan, done, segment, provenance, history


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


def world_communicator() -> Any:
    """Return ``MPI.COMM_WORLD`` when this process is one of several MPI ranks, else ``None``.

    OpenMDAO's own test: mpi4py importable and more than one rank (``OPENMDAO_USE_MPI=0`` turns
    MPI off).
    """
    from openmdao.utils.mpi import MPI

    return None if MPI is None else MPI.COMM_WORLD
