"""``cdadt new-model`` refuses a target it cannot write, naming it (never a bare errno)."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("/dev/null", "/dev/null exists and is not a directory"),
        ("a-file", "a-file exists and is not a directory"),
        ("missing/parent/x", "the directory 'missing/parent' (where x would go) does not exist"),
    ],
)
def test_a_target_that_is_not_a_directory_is_named(cdadt, tmp_path, target, message):
    (tmp_path / "a-file").write_text("mine")
    completed = cdadt("new-model", "my_polar", target)
    assert completed.status == 1 and f"cdadt: error: {message}" in completed.err
    assert "Errno" not in completed.err and (tmp_path / "a-file").read_text() == "mine"
