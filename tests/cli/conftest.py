"""The CLI as its entry function runs it, in-process: exit status, stdout and stderr kept apart."""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from cdadt.cli import main

NOTHING_FLOWN = ("setting up the mission", "stage 1/3", " already recorded, ")
"""Progress lines a command prints once it starts flying: a refusal comes before all of them."""


@dataclass
class Completed:
    """One command's exit status and output."""

    status: int
    out: str
    err: str

    def document(self) -> dict:
        """Return the one JSON document on stdout (and fail unless there is exactly one)."""
        lines = [line for line in self.out.splitlines() if line.strip()]
        document = json.loads(self.out)  # the whole of stdout is one document
        assert lines and isinstance(document, dict | list), self.out
        return document


@pytest.fixture
def cdadt(capsys, tmp_path, monkeypatch):
    """Return ``cdadt(*argv) -> Completed``, run in-process from an empty directory (``tmp_path``)."""
    monkeypatch.chdir(tmp_path)

    def run(*argv: str) -> Completed:
        status = main(list(argv))
        out, err = capsys.readouterr()
        return Completed(status, out, err)

    return run


def assert_refused(completed: Completed, message: str, *, as_json: bool) -> None:
    """A refusal: exit 1, the message on stderr (and in the one JSON document's ``error``), nothing flown."""
    assert completed.status == 1, completed.err
    assert message in completed.err, completed.err
    assert not any(line in completed.err for line in NOTHING_FLOWN), completed.err
    if as_json:
        document = completed.document()
        assert message in document["error"], document
    else:
        assert completed.out == ""
