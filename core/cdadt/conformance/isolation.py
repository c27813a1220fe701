"""Running the suite on installed models, each in its own subprocess, several at a time.

A model is native code as often as not, and native code can end its process: a segmentation
fault, LAPACK calling ``exit``. Running each model in a worker process
(:mod:`cdadt.conformance._worker`) turns that into one failed model with the signal or exit
code named, while the other models still run.

When ``cdadt check`` itself is stopped (Ctrl-C, or SIGINT or SIGTERM to it alone, as a CI cancel
sends), :func:`run_isolated` stops every worker before it returns: SIGTERM, then SIGKILL to any
still alive two seconds later. A worker whose parent dies without that (SIGKILL) sees its
standard input, a pipe from the parent, close, and stops itself.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import queue
import subprocess
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from cdadt.conformance.outcomes import CheckResult, ConformanceReport
from cdadt.conformance.targets import WORKER, Target, ended_how, stderr_tail

__all__ = ["ModelRun", "plan", "run_isolated"]

_UNIT_FINISHED = "unit finished"  # one worker process of a target ended; the target's "finished" follows the last

Event = tuple[str, str, Any]
"""(kind, model, payload): ``("start", model, check_id)``, ``("result", model, CheckResult)``,
``("finished", model, ModelRun)``, ``("progress", model, line)``.

``model`` names the configuration once the worker has said it: ``vortex_lattice [spanwise_panels=10]``."""


@dataclass
class ModelRun:
    """Every check result of one model in one configuration, and how long its checks ran.

    Attributes
    ----------
    options : dict
        The options it was configured with beyond the defaults (a CHECK_OPTIONS variant or
        ``--option``); empty at the defaults, and under ``--case`` (the case configures it).
    case : str or None
        The case file whose flown conditions it was checked at.
    """

    model: str
    distribution: str
    results: list[CheckResult] = field(default_factory=list)
    seconds: float = 0.0
    options: dict[str, Any] = field(default_factory=dict)
    case: str | None = None

    @property
    def label(self) -> str:
        """The model's name, with its options when it has any: ``vortex_lattice [spanwise_panels=10]``."""
        from cdadt.conformance.variant_checks import variant_label

        return f"{self.model} [{variant_label(self.options)}]" if self.options else self.model

    @property
    def report(self) -> ConformanceReport:
        """The results as a :class:`ConformanceReport`."""
        return ConformanceReport(self.label, tuple(self.results))

    def as_dict(self, strict: bool = False) -> dict[str, Any]:
        """Return the record ``cdadt check --json`` prints for this model."""
        report = self.report
        return {
            "model": self.model,
            "distribution": self.distribution,
            "options": self.options,
            "case": self.case,
            "passed": report.passed(strict),
            "points": report.points,
            "coverage": report.coverage,
            "checks": [result.as_dict() for result in self.results],
        }


class _StoppedError(Exception):
    """The workers are being stopped: no new one may start."""


class _Workers:
    """The live worker processes of one :func:`run_isolated` call, so that they can all be stopped."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._processes: set[subprocess.Popen[str]] = set()
        self._stopping = False

    def start(self, command: list[str], **options: Any) -> subprocess.Popen[str]:
        """Start a worker, unless :meth:`stop` was called; raise :class:`_StoppedError` then."""
        with self._lock:
            if self._stopping:
                raise _StoppedError
            process = subprocess.Popen(command, **options)
            self._processes.add(process)
            return process

    def finished(self, process: subprocess.Popen[str]) -> None:
        """Forget a worker that has ended."""
        with self._lock:
            self._processes.discard(process)

    def stop(self, grace: float = 2.0) -> None:
        """Stop every worker: SIGTERM (it unwinds and cleans up), SIGKILL after ``grace`` seconds."""
        with self._lock:
            self._stopping = True
            processes = list(self._processes)
        for process in processes:
            with contextlib.suppress(ProcessLookupError):
                process.terminate()
        deadline = time.monotonic() + grace
        for process in processes:
            try:
                process.wait(max(deadline - time.monotonic(), 0.0))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def _load_failure(target: Target) -> ModelRun:
    return ModelRun(target.model, target.distribution, [CheckResult("load", "error", target.load_error or "", 0.0)])


def _command(target: Target, checks: Sequence[str] | None) -> list[str]:
    command = [*WORKER, target.model] + ([] if target.entry_point is None else ["--entry-point", target.entry_point])
    if checks is not None:
        command += ["--only", *checks]
    for option in target.options:
        command += ["--option", option]
    if target.case is not None:
        command += ["--case", target.case]
    return command


def _run_one(
    target: Target,
    events: queue.Queue[Event],
    timeout: float,
    workers: _Workers,
    checks: Sequence[str] | None = None,
    unit: int = 0,
) -> ModelRun:
    """Run one worker of a target, forwarding its progress and, at its end, ``(unit, run)``; never raises."""
    run = ModelRun(target.model, target.distribution, case=target.case)
    if target.load_error is not None:
        run = _load_failure(target)
        events.put((_UNIT_FINISHED, target.model, (unit, run)))
        return run
    start = time.perf_counter()
    current, finished, timed_out = None, False, threading.Event()
    # The worker's temporary directory is this process's to remove: a worker that crashes or is
    # killed cannot remove its working directory or a model's scratch files itself.
    with (
        tempfile.TemporaryDirectory(prefix="cdadt-check-", ignore_cleanup_errors=True) as scratch,
        tempfile.TemporaryFile(mode="w+") as stderr,
    ):
        try:
            # stdin: a pipe never written to; the worker stops itself when it closes (this process gone).
            process = workers.start(
                [*_command(target, checks), "--scratch", scratch],
                stdout=subprocess.PIPE,
                stderr=stderr,
                text=True,
                stdin=subprocess.PIPE,
                env={**os.environ, "TMPDIR": scratch},
            )
        except _StoppedError:
            events.put((_UNIT_FINISHED, run.label, (unit, run)))
            return run

        def kill() -> None:
            timed_out.set()
            process.kill()

        watchdog = threading.Timer(timeout, kill)
        watchdog.start()
        try:
            assert process.stdout is not None
            for line in process.stdout:
                try:
                    message = json.loads(line)
                except json.JSONDecodeError:
                    continue
                kind = message.pop("event", None)
                if kind == "configuration":
                    run.options = message["options"]
                elif kind == "progress":
                    events.put(("progress", run.label, message["line"]))
                elif kind == "start":
                    current = message["check"]
                    events.put(("start", run.label, current))
                elif kind == "result":
                    result = CheckResult(**message)
                    run.results.append(result)
                    events.put(("result", run.label, result))
                    current = None
                elif kind == "load_error":
                    run.results.append(CheckResult("load", "error", message["message"], 0.0))
                elif kind == "done":
                    finished = True
            returncode = process.wait()
        finally:
            watchdog.cancel()
            workers.finished(process)
            assert process.stdin is not None
            process.stdin.close()
        stderr.seek(0)
        output = stderr.read()
    if not finished and not any(r.check == "load" for r in run.results):
        if timed_out.is_set():
            why = f"did not finish within {timeout:g} s and was stopped"
        else:
            why = ended_how(returncode)
        during = f" during check {current!r}" if current else ""
        message = f"the worker process {why}{during}{stderr_tail(output)}"
        result = CheckResult(current or "process", "error", message, 0.0)
        run.results.append(result)
        events.put(("result", run.label, result))
    run.seconds = time.perf_counter() - start
    events.put((_UNIT_FINISHED, run.label, (unit, run)))
    return run


def plan(
    targets: Sequence[Target], jobs: int, checks: Sequence[str] | None = None
) -> list[tuple[int, tuple[str, ...] | None]]:
    """Return the worker processes to start: ``(index of the target, its checks or None for all)``, in order.

    With fewer targets than twice ``jobs``, the first targets' checks are split into the
    suite's :func:`~cdadt.conformance.suite.shards`, a process each, until there are that many
    processes: otherwise one expensive configuration would keep one core busy long after the
    others finished. A target checked at a case's flown wings is never split (each process
    would fly the mission), nor one that cannot be loaded.
    """
    from cdadt.conformance.suite import shards

    units: list[tuple[int, tuple[str, ...] | None]] = []
    budget = 2 * jobs - len(targets)
    for index, target in enumerate(targets):
        groups = shards(checks) if jobs > 1 and target.load_error is None and target.case is None else ()
        if len(groups) > 1 and budget >= len(groups) - 1:
            units.extend((index, group) for group in groups)
            budget -= len(groups) - 1
        else:
            units.append((index, None if checks is None else tuple(checks)))
    return units


def _merged(shards: Sequence[ModelRun]) -> ModelRun:
    """Return one target's run from the runs of its shards: results in suite order, the longest shard's time."""
    from cdadt.conformance.suite import check_ids

    order = {name: number for number, name in enumerate(check_ids())}
    first = shards[0]
    results = sorted((r for run in shards for r in run.results), key=lambda r: order.get(r.check, len(order)))
    loads = [r for r in results if r.check == "load"]
    if loads:  # a model that cannot be loaded fails each shard alike: one report
        results = loads[:1]
    options = next((run.options for run in shards if run.options), first.options)
    return ModelRun(first.model, first.distribution, results, max(run.seconds for run in shards), options, first.case)


def run_isolated(
    targets: Sequence[Target],
    jobs: int = 1,
    on_event: Callable[[Event], None] | None = None,
    timeout: float = 3600.0,
    checks: Sequence[str] | None = None,
) -> list[ModelRun]:
    """Check every target in its own process (or processes: :func:`plan`), ``jobs`` at a time, in the order given.

    Parameters
    ----------
    targets : sequence of Target
        From :func:`~cdadt.conformance.targets.discover`.
    jobs : int
        How many worker processes run at once.
    on_event : callable, optional
        Called in the calling thread with every progress event; ``"finished"`` once per target,
        when all its processes have.
    timeout : float
        Seconds one worker process may take before it is killed and reported (finite, > 0).
    checks : sequence of str, optional
        Check ids to run (in suite order); default all.
    """
    if not (isinstance(timeout, int | float) and math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"timeout must be a finite number of seconds greater than 0, got {timeout!r}")
    events: queue.Queue[Event] = queue.Queue()
    workers = _Workers()
    pool = ThreadPoolExecutor(max_workers=max(1, jobs))
    units = plan(targets, jobs, checks)
    processes = Counter(index for index, _ in units)
    ended: dict[int, list[ModelRun]] = {index: [] for index in range(len(targets))}
    merged: dict[int, ModelRun] = {}
    try:
        for number, (index, subset) in enumerate(units):
            pool.submit(_run_one, targets[index], events, timeout, workers, subset, number)
        while len(merged) < len(targets):
            event = events.get()
            if event[0] == _UNIT_FINISHED:
                number, run = event[2]
                index = units[number][0]
                ended[index].append(run)
                if len(ended[index]) < processes[index]:
                    continue
                merged[index] = _merged(ended[index])
                event = ("finished", event[1], merged[index])
            if on_event is not None:
                on_event(event)
        return [merged[index] for index in range(len(targets))]
    except BaseException:
        # Interrupted, terminated, or on_event failed: no worker may outlive this call.
        workers.stop()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
