"""The plain runner's statuses, and the pytest entry point model authors use."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import warnings

import pytest

from cdadt.conformance import (
    CheckSkipped,
    ConformanceWarning,
    check_ids,
    parametrize_with_checks,
    run_check,
    run_checks,
)
from cdadt_polar import PolarLoads


def check_passes(model):
    pass


def check_fails(model):
    raise AssertionError("the model is wrong")


def check_warns(model):
    warnings.warn(ConformanceWarning("the model is odd"), stacklevel=1)


def check_skips(model):
    raise CheckSkipped("cannot judge")


def check_errors(model):
    raise ZeroDivisionError("float division by zero")


@pytest.mark.parametrize(
    ("check", "status", "message"),
    [
        (check_passes, "passed", ""),
        (check_fails, "failed", "the model is wrong"),
        (check_warns, "warning", "the model is odd"),
        (check_skips, "skipped", "cannot judge"),
        (check_errors, "error", "ZeroDivisionError: float division by zero"),
    ],
)
def test_run_check_records_each_status(check, status, message):
    result = run_check(PolarLoads, check)
    assert (result.check, result.status, result.message) == (check.__name__.removeprefix("check_"), status, message)
    assert result.seconds >= 0.0


def test_a_report_fails_on_failures_and_errors_and_on_warnings_only_when_strict():
    warned = run_checks(PolarLoads, [check_passes, check_warns, check_skips])
    assert warned.checks_run == 3 and warned.passed() and not warned.passed(strict=True)
    assert not run_checks(PolarLoads, [check_errors]).passed()
    assert not run_checks(PolarLoads, [check_fails]).passed()


def test_every_check_has_a_distinct_id():
    ids = check_ids()
    assert len(ids) == len(set(ids)) >= 16
    assert {"gradient_accuracy", "sparsity", "adapter_partials", "bad_input", "determinism", "workspace"} <= set(ids)


def test_parametrize_gives_readable_ids_and_strict_expected_failures():
    mark = parametrize_with_checks([PolarLoads], expected_failures={"determinism": "threaded solver"})
    params = {param.id: param for param in mark.args[1]}
    assert "parabolic_polar-gradient_accuracy" in params
    (xfail,) = params["parabolic_polar-determinism"].marks
    assert xfail.name == "xfail" and xfail.kwargs == {"strict": True, "reason": "threaded solver"}
    assert not params["parabolic_polar-sparsity"].marks


def test_parametrize_refuses_an_unknown_check_id():
    with pytest.raises(ValueError, match="unknown checks \\['determinsm'\\]"):
        parametrize_with_checks([PolarLoads], expected_failures={"determinsm": "typo"})


@parametrize_with_checks([PolarLoads])
def test_parabolic_polar_conforms(model, check):
    check(model)


@pytest.mark.slow
def test_under_pytest_an_unexpected_pass_fails_and_a_known_failure_is_xfailed(tmp_path):
    test_file = tmp_path / "test_author.py"
    test_file.write_text(
        textwrap.dedent(
            """
            import numpy as np
            from cdadt.conformance import parametrize_with_checks
            from cdadt.models import AeroCoefficients
            from cdadt_polar import PolarLoads

            class Noisy(PolarLoads):
                model_name = "author_noisy"

                def coefficients(self, condition, planform):
                    plain = super().coefficients(condition, planform)
                    noise = 1e-14 * np.random.default_rng().standard_normal(len(condition))
                    return AeroCoefficients(CL=plain.CL, CD=plain.CD * (1.0 + noise))

            @parametrize_with_checks([Noisy], expected_failures={"determinism": "noisy on purpose"})
            def test_noisy(model, check):
                check(model)

            @parametrize_with_checks([PolarLoads], expected_failures={"bad_input": "claimed, but it passes"})
            def test_polar(model, check):
                check(model)
            """
        )
    )
    completed = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfX", str(test_file)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=False,
    )
    summary = completed.stdout.strip().splitlines()[-1]
    assert "1 failed" in summary and "1 xfailed" in summary, completed.stdout
    assert "[XPASS(strict)] claimed, but it passes" in completed.stdout
    assert "test_polar[parabolic_polar-bad_input]" in completed.stdout
