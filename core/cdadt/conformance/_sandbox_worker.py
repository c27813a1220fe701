"""One of the two processes of check ``isolation``: ``python -m cdadt.conformance._sandbox_worker``.

Reads one JSON job from standard input (the model's recipe, a wing, how many repeats), makes
the model, says ``ready``, waits for ``go`` (so that both processes start evaluating together),
then evaluates the wing ``repeats`` times, each on a new workspace, and writes every result's
bits: the coefficients (what a solve produces; the gradients too if the job asks). Results go
to the original standard output; the model's own prints to standard error.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

from cdadt.conformance._protocol import protocol_stream

__all__ = ["main", "wing_from_job", "wing_job"]


def wing_job(wing: Any) -> dict[str, Any]:
    """Return a :class:`~cdadt.conformance.panel.PanelWing` as JSON (exact: floats as their hex)."""
    return {
        "planform": [float(value).hex() for value in wing.planform.key],
        "condition": {name: [float(v).hex() for v in values] for name, values in wing.condition.as_dict().items()},
        "span_efficiency": float(wing.span_efficiency).hex(),
        "zero_lift_drag": [float(v).hex() for v in np.atleast_1d(np.asarray(wing.zero_lift_drag, dtype=float))],
        "label": wing.label,
    }


def wing_from_job(job: dict[str, Any]) -> Any:
    """Return the wing :func:`wing_job` wrote."""
    from cdadt.conformance.panel import PanelWing
    from cdadt.models import FlightCondition, TrapezoidalPlanform

    numbers = [float.fromhex(value) for value in job["planform"]]
    condition = FlightCondition(
        **{name: [float.fromhex(v) for v in values] for name, values in job["condition"].items()}
    )
    cd0 = np.array([float.fromhex(v) for v in job["zero_lift_drag"]])
    return PanelWing(
        job["label"],
        TrapezoidalPlanform(*numbers),
        condition,
        float.fromhex(job["span_efficiency"]),
        float(cd0[0]) if cd0.size == 1 else cd0,
    )


def evaluation_bits(model: Any, wing: Any, workspace: object, gradients: bool = True) -> dict[str, list[str]]:
    """Return the six coefficients (and, with ``gradients``, the gradients) on ``wing`` as hex floats, by name."""
    built = model.build(
        planform=wing.planform,
        span_efficiency=wing.span_efficiency,
        zero_lift_drag=wing.zero_lift_drag,
        workspace=workspace,
    )
    found = {
        f"coefficient {name}": [float(v).hex() for v in np.asarray(values, dtype=float)]
        for name, values in built.coefficients(wing.condition, wing.planform).as_dict().items()
    }
    if gradients:
        for name, values in built.drag_gradients(wing.condition, wing.planform).items():
            found[f"gradient {name}"] = [float(v).hex() for v in np.atleast_1d(np.asarray(values, dtype=float))]
    return found


def main() -> int:
    """Run one job; exit 0 when it was answered (whatever the answers)."""
    stream = protocol_stream()
    job = json.loads(sys.stdin.readline())
    try:
        from cdadt.conformance.recipes import model_from_recipe

        model = model_from_recipe(job["recipe"])
        wing = wing_from_job(job["wing"])
    except Exception as exc:  # reported to the check, which says why it could not judge
        stream.write(json.dumps({"error": f"{type(exc).__name__}: {exc}"}) + "\n")
        return 0
    stream.write(json.dumps({"ready": True}) + "\n")
    stream.flush()
    if sys.stdin.readline().strip() != "go":
        return 0
    results = []
    try:
        for _ in range(int(job["repeats"])):
            workspace = model.new_workspace()
            results.append(evaluation_bits(model, wing, workspace, gradients=bool(job.get("gradients", False))))
            close = getattr(workspace, "close", None)
            if callable(close):
                close()
    except Exception as exc:  # the model failed here: the check reports it as this process's answer
        stream.write(json.dumps({"error": f"{type(exc).__name__}: {exc}"}) + "\n")
        return 0
    stream.write(json.dumps({"results": results}) + "\n")
    stream.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
