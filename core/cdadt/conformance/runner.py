"""The plain runner: every check on one model, each outcome recorded rather than raised."""

from __future__ import annotations

import time
import warnings
from collections.abc import Iterable, Iterator

from cdadt.conformance.mutation_checks import check_input_mutation, write_attempt
from cdadt.conformance.outcomes import CheckResult, CheckSkipped, ConformanceReport, ConformanceWarning, Measurement
from cdadt.conformance.subject import Ledger, checked_model, run_state
from cdadt.conformance.suite import Check, all_checks, check_id, provisional_note
from cdadt.models import AerodynamicLoads

__all__ = ["iter_results", "run_check", "run_checks"]


def run_check(model: type[AerodynamicLoads], check: Check) -> CheckResult:
    """Run one check and return its result; never raises (except KeyboardInterrupt and SystemExit).

    ``AssertionError`` is ``failed``; a :class:`ConformanceWarning` issued (and no failure) is
    ``warning``; :class:`CheckSkipped` is ``skipped``; any other exception, usually one the
    model raised where none was expected, is ``error``. A check that returns a
    :class:`Measurement` has its worst error and tolerance recorded, and its summary is the
    message of a pass. A check still new in this API version
    (:func:`~cdadt.conformance.suite.provisional_note`) reports a failure or error as ``warning``.

    The check is handed ``model`` as :func:`~cdadt.conformance.subject.checked_model` wraps it,
    which counts its evaluations for the result.
    """
    subject = checked_model(model)
    state = run_state(subject)
    ledger = Ledger()
    if state is not None:
        state.ledger = ledger
    start = time.perf_counter()
    measured: Measurement | None = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConformanceWarning)
        try:
            returned = check(subject)
        except AssertionError as exc:
            status, message = "failed", str(exc) or "assertion failed"
        except CheckSkipped as exc:
            status, message = "skipped", str(exc)
        except Exception as exc:  # a check reports whatever the model raised, it does not die of it
            status, message = "error", f"{type(exc).__name__}: {exc}"
            if write_attempt(exc) and check is not check_input_mutation:
                # One mistake, one report: a write into a frozen input stops every check that gets there.
                status = "skipped"
                message = f"not judged: the model tried to write into its input ({message}); see check input_mutation"
        else:
            measured = returned if isinstance(returned, Measurement) else None
            raised = [str(w.message) for w in caught if issubclass(w.category, ConformanceWarning)]
            if raised:
                status, message = "warning", "; ".join(raised)
            else:
                status, message = "passed", measured.summary() if measured else ""
    note = provisional_note(check_id(check))
    if note and status in ("failed", "error"):
        status, message = "warning", f"{message} ({note})"
    return CheckResult(
        check_id(check),
        status,  # type: ignore[arg-type]
        message,
        time.perf_counter() - start,
        None if measured is None else measured.worst_error,
        None if measured is None else measured.tolerance,
        evaluations=ledger.evaluations,
        points=ledger.points,
        coverage=ledger.coverage(),
    )


def iter_results(model: type[AerodynamicLoads], checks: Iterable[Check] | None = None) -> Iterator[CheckResult]:
    """Yield each check's result as soon as it is known (for progress reporting).

    The checks share one :func:`~cdadt.conformance.subject.checked_model` of ``model``, so they
    share its evaluations (:func:`~cdadt.conformance.evaluation.observe`).
    """
    subject = checked_model(model)
    for check in all_checks() if checks is None else checks:
        yield run_check(subject, check)


def run_checks(model: type[AerodynamicLoads], checks: Iterable[Check] | None = None) -> ConformanceReport:
    """Run every check (or ``checks``) on ``model`` and return the report.

    Examples
    --------
    >>> from cdadt.conformance import run_checks
    >>> from cdadt.plugins import get_model
    >>> report = run_checks(get_model("parabolic_polar"))  # doctest: +SKIP
    >>> report.passed(), report.checks_run  # doctest: +SKIP
    (True, 16)
    """
    name = getattr(model, "model_name", None)
    label = name if isinstance(name, str) and name else getattr(model, "__qualname__", repr(model))
    return ConformanceReport(model=label, results=tuple(iter_results(model, checks)))
