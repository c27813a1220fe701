"""SolvedStore: two bounded kinds of entry, the costly one never pushed out by the cheap one."""

import pytest

from cdadt.models.store import SolvedStore


def test_values_only_entries_never_push_out_entries_with_derivatives():
    store = SolvedStore(kept=2)
    store.put("design", "design with derivatives", derivatives=True)
    for index in range(5):  # a burst of finite-difference wings
        store.put(f"perturbed {index}", f"values {index}", derivatives=False)
    assert store.get("design", derivatives=True) == "design with derivatives"
    assert store.get("perturbed 0", derivatives=False) is None  # the oldest values went
    assert store.get("perturbed 4", derivatives=False) == "values 4"
    assert len(store) == 3


def test_an_entry_with_derivatives_answers_values_and_replaces_a_values_entry():
    store = SolvedStore(kept=4)
    store.put("wing", "values", derivatives=False)
    assert store.get("wing", derivatives=False) == "values"
    assert store.get("wing", derivatives=True) is None
    store.put("wing", "both", derivatives=True)
    assert store.get("wing", derivatives=False) == "both" and len(store) == 1


def test_least_recently_used_goes_first_within_a_kind():
    store = SolvedStore(kept=2)
    store.put("a", 1, derivatives=True)
    store.put("b", 2, derivatives=True)
    store.get("a", derivatives=True)
    store.put("c", 3, derivatives=True)
    assert store.get("b", derivatives=False) is None and store.get("a", derivatives=False) == 1
    store.clear()
    assert len(store) == 0 and store.kept == 2


@pytest.mark.parametrize("kept", [0, -1, 2.5, True])
def test_kept_must_be_a_positive_integer(kept):
    with pytest.raises(ValueError, match="kept must be a positive integer"):
        SolvedStore(kept)
