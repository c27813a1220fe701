"""The pytest entry point for model authors, in the style of scikit-learn's ``parametrize_with_checks``.

Imports pytest only when called, so ``import cdadt.conformance`` needs no test framework.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

from cdadt.conformance.outcomes import CheckSkipped, ConformanceWarning
from cdadt.conformance.subject import checked_model
from cdadt.conformance.suite import Check, all_checks, check_id, check_ids, provisional_note
from cdadt.models import AerodynamicLoads

__all__ = ["parametrize_with_checks"]


class _CasePanel:
    """A case's flown wings, flown the first time a check asks for them (not when tests are collected)."""

    def __init__(self, case: Any, model: type[AerodynamicLoads]) -> None:
        self._case, self._model = case, model
        self._wings: tuple[Any, ...] | None = None

    def __iter__(self) -> Iterator[Any]:
        if self._wings is None:
            from cdadt.conformance.case_panel import fly_case

            self._wings = fly_case(self._case, model=self._model).wings
        return iter(self._wings)


def _as_configured(model: type[AerodynamicLoads], case_path: str | Path) -> tuple[type[AerodynamicLoads], Any]:
    """Return ``model`` with the case's ``[model]`` options when the case names it, and the case."""
    from cdadt.conformance.case_panel import case_model_name, load_check_case

    case = load_check_case(case_path)
    if case_model_name(case) == getattr(model, "model_name", None) and case.model.options:
        model = model.configured(**dict(case.model.options))
    return model, case


def _provisional(check: Check, note: str) -> Check:
    """Return ``check`` reporting a failure as a ConformanceWarning, as a check new in this API version does."""

    @functools.wraps(check)
    def new_check(model: type[AerodynamicLoads]) -> Any:
        try:
            return check(model)
        except CheckSkipped:
            raise
        except Exception as exc:  # a new check fails no model yet (see cdadt.conformance.suite.INTRODUCED)
            warnings.warn(ConformanceWarning(f"{exc} ({note})"), stacklevel=2)
            return None

    return new_check


def parametrize_with_checks(
    models: Iterable[type[AerodynamicLoads]],
    expected_failures: Mapping[str, str] | None = None,
    case: str | Path | None = None,
) -> Any:
    """Return a ``pytest.mark.parametrize`` over every (model, check) pair.

    Parameters
    ----------
    models : iterable of AerodynamicLoads subclasses
        The models to check.
    expected_failures : mapping of str to str, optional
        Check id -> the reason it is known to fail, for every model given. Such a check is
        marked ``xfail(strict=True)``: when it unexpectedly passes, the test fails, so the mark
        is removed once the model is fixed.
    case : str or Path, optional
        A case file: each model is checked as ``cdadt check MODEL --case FILE`` checks it,
        configured with the case's ``[model]`` options when the case names it, at every node of
        the case's converged mission flown with it and at the corners of its bands. The mission
        is flown once per model, when the first of its tests runs (the case's own model must be
        installed; the model given replaces it).

    Raises
    ------
    ValueError
        If ``expected_failures`` names a check that does not exist.

    Examples
    --------
    ::

        from cdadt.conformance import parametrize_with_checks
        from my_models import MyLoads

        @parametrize_with_checks([MyLoads], expected_failures={"determinism": "solver is threaded"})
        def test_conformance(model, check):
            check(model)

    Test ids read ``my_loads-gradient_accuracy``. Warnings are issued as
    :class:`~cdadt.conformance.ConformanceWarning`; run pytest with
    ``-W error::cdadt.conformance.ConformanceWarning`` to fail on them.
    """
    import pytest

    expected = dict(expected_failures or {})
    unknown = sorted(set(expected) - set(check_ids()))
    if unknown:
        raise ValueError(f"expected_failures names unknown checks {unknown}; the checks are {list(check_ids())}")
    params = []
    for model in models:
        name = getattr(model, "model_name", None)
        label = name if isinstance(name, str) and name else getattr(model, "__qualname__", repr(model))
        if case is not None:
            configured, loaded = _as_configured(model, case)
            subject = checked_model(configured, _CasePanel(loaded, configured))  # type: ignore[arg-type]
        else:
            subject = checked_model(model)  # one per model: its tests share its evaluations
        for check in all_checks():
            identifier = check_id(check)
            note = provisional_note(identifier)
            marks = [pytest.mark.xfail(strict=True, reason=expected[identifier])] if identifier in expected else []
            params.append(
                pytest.param(
                    subject, _provisional(check, note) if note else check, id=f"{label}-{identifier}", marks=marks
                )
            )
    return pytest.mark.parametrize(("model", "check"), params)
