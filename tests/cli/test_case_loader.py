"""One case, one ``--model`` and ``--set``: the same model flown by ``run``, ``optimize``, ``sweep`` and ``check``.

Each command is run in-process through the CLI's entry function with the study's ``run``
replaced by a recorder of the model it was given, so every command's own path from its command
line to the model is exercised, and no mission flies.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from cdadt.adapter.solve.study import Study
from cdadt.cases import load, optimize_case_path
from cdadt.conformance.targets import discover
from cdadt.plugins import get_model

CASES = Path(optimize_case_path()).parent
BUILDUP = str(CASES / "b738_buildup.toml")


class FlownError(Exception):
    """Raised instead of flying: the study got this far with this model."""


@pytest.fixture
def flown(monkeypatch):
    """Record the model (name and options of every part) each study would fly."""
    models = []

    def run(self):
        parts = getattr(self.model, "parts", lambda: (self.model,))()
        models.append(tuple((part.model_name, dict(part.options)) for part in parts))
        raise FlownError(self.model.model_name)

    monkeypatch.setattr(Study, "run", run)
    return models


def commands(case: str, model: list[str], settings: list[str]) -> dict[str, list[str]]:
    common = [case, *model, *[item for setting in settings for item in ("--set", setting)]]
    return {
        "run": ["run", *common],
        "optimize": [
            "optimize",
            *common,
            "--set",
            'optimize={objective="block_fuel", design={"ac|geom|wing|AR"={lower=8, upper=11}}}',
        ],
        "sweep": ["sweep", *common, "--vary", "ac|geom|wing|AR=9.45:9.55:2", "--record", "s.db"],
    }


@pytest.mark.parametrize(
    ("model", "settings", "expected"),
    [
        # --model replaces the case's whole model: the buildup's increments do not stay
        (["--model", "parabolic_polar"], ["mission.num_nodes=3"], (("parabolic_polar", {}),)),
        ([], ["mission.num_nodes=3"], None),  # the case's own buildup
        (
            ["--model", "vortex_lattice+viscous_lift"],
            ["model.spanwise_panels=12"],
            (("vortex_lattice", {"spanwise_panels": 12}), ("viscous_lift", {})),
        ),
        (["--model", "parabolic_polar"], ["model={}"], (("parabolic_polar", {}),)),
    ],
    ids=["--model drops the increments", "the case's buildup", "options reach the new base", "--set model={}"],
)
@pytest.mark.slow
def test_every_mission_command_flies_the_model_the_loader_names(cdadt, flown, model, settings, expected):
    loaded = load(BUILDUP, model=model[1] if model else None, settings=settings)
    if expected is None:
        expected = tuple((name, dict(options)) for name, options in loaded.case.model.parts)
    for command, argv in commands(BUILDUP, model, settings).items():
        flown.clear()
        completed = cdadt(*argv)
        assert flown, f"{command} flew nothing: {completed.err}"
        names = [
            (name, {k: v for k, v in options.items() if k in dict(given)})
            for (name, options), (_, given) in zip(flown[0], expected, strict=True)
        ]
        assert names == [(name, dict(given)) for name, given in expected], command
    if model:
        # cdadt check resolves the same name, through the same model validation, in its worker
        # (one target per configuration the model declares for the suite: the polar has two)
        targets = discover([model[1]])
        assert targets
        for target in targets:
            assert target.load_error is None
            assert get_model(target.model).model_name == "+".join(name for name, _ in expected)


def test_the_sweep_of_a_buildup_case_with_model_flies_the_polar_alone(cdadt, flown):
    cdadt("sweep", BUILDUP, "--model", "parabolic_polar", "--vary", "ac|geom|wing|AR=9.45:9.55:2")
    from cdadt_polar import PolarLoads

    assert flown == [(("parabolic_polar", dict(PolarLoads.OPTIONS)),)] * 2  # the polar's default moment options
