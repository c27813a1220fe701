"""The pytest entry point for model authors, in the style of scikit-learn's ``parametrize_with_checks``.

Imports pytest only when called, so ``import cdadt.conformance`` needs no test framework.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from cdadt.conformance.suite import all_checks, check_id, check_ids
from cdadt.models import AerodynamicLoads

__all__ = ["parametrize_with_checks"]


def parametrize_with_checks(
    models: Iterable[type[AerodynamicLoads]], expected_failures: Mapping[str, str] | None = None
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
        for check in all_checks():
            identifier = check_id(check)
            marks = [pytest.mark.xfail(strict=True, reason=expected[identifier])] if identifier in expected else []
            params.append(pytest.param(model, check, id=f"{label}-{identifier}", marks=marks))
    return pytest.mark.parametrize(("model", "check"), params)
