"""A configuration's checks split over processes when cores would idle, and reported as one run."""

from __future__ import annotations

from cdadt.conformance.isolation import plan, run_isolated
from cdadt.conformance.suite import check_ids, shards
from cdadt.conformance.targets import Target


def test_the_shards_partition_the_suite_in_suite_order():
    groups = shards()
    assert len(groups) == 2
    assert sorted(name for group in groups for name in group) == sorted(check_ids())
    order = {name: number for number, name in enumerate(check_ids())}
    for group in groups:
        assert list(group) == sorted(group, key=order.__getitem__)
    # the checks that read the run's shared evaluations stay together
    assert {"reported_coefficients", "gradient_accuracy", "moment_gradient_accuracy", "between_samples"} <= set(
        groups[0]
    )
    assert shards(["sparsity", "determinism", "gradient_accuracy"]) == (
        ("gradient_accuracy", "sparsity"),
        ("determinism",),
    )
    assert shards(["gradient_accuracy"]) == (("gradient_accuracy",),)


def test_targets_are_split_only_while_processes_would_otherwise_idle():
    default, variant = Target("m", "d"), Target("m", "d", options=("x=1",))
    first, second = shards()
    assert plan([default, variant], jobs=2) == [(0, first), (0, second), (1, first), (1, second)]
    assert plan([default, variant], jobs=1) == [(0, None), (1, None)]
    assert plan([default, variant, Target("n", "d"), Target("o", "d")], jobs=2) == [(index, None) for index in range(4)]
    # one mission per case, and nothing to split in a model that cannot load
    assert plan([Target("m", "d", case="b738.toml")], jobs=2) == [(0, None)]
    assert plan([Target("m", "d", load_error="no")], jobs=2) == [(0, None)]
    assert plan([default], jobs=2, checks=["gradient_accuracy"]) == [(0, ("gradient_accuracy",))]


def test_the_shards_of_a_model_are_reported_as_one_run_in_suite_order():
    chosen = ["model_name", "determinism", "workspace", "gradient_accuracy", "sparsity"]
    events = []
    (run,) = run_isolated([Target("parabolic_polar", "cdadt-polar")], jobs=2, on_event=events.append, checks=chosen)
    assert [result.check for result in run.results] == [name for name in check_ids() if name in chosen]
    assert {result.status for result in run.results} == {"passed"}
    finished = [event for event in events if event[0] == "finished"]
    assert len(finished) == 1 and finished[0][2].results == run.results
    assert sum(event[0] == "result" for event in events) == len(chosen)
