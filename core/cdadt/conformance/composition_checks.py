"""The composition check: a drag buildup is its parts, each checked where the buildup takes it.

A buildup (``vortex_lattice+viscous_lift``) is flown wherever the mission goes, but its parts
are checked alone only inside their own envelopes: ``viscous_lift`` states CL 0 to 1.2, and a
takeoff rotates at CL 1.9. The buildup is therefore checked over the union of its parts'
envelopes (:func:`~cdadt.conformance.panel.checked_envelope`), each part configured as the
buildup configures it (its ``parts()``), and this check names the part that is wrong there.
"""

from __future__ import annotations

import numpy as np

from cdadt.conformance.derivative_checks import gradient_errors
from cdadt.conformance.differences import GRADIENT_RTOL
from cdadt.conformance.evaluation import build_wing, coefficients_problem, fail, gradients_problem, observe
from cdadt.conformance.outcomes import CheckSkipped, Measurement
from cdadt.conformance.panel import PanelWing, envelope_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, CompositeLoads
from cdadt.models.envelope import inside_envelope

__all__ = ["COMPOSITION_RTOL", "check_composition", "outside_own_envelope", "part_errors"]

COMPOSITION_RTOL = 1e-12
"""How closely the buildup's CD and gradients must equal the sum of its parts' (both sums in float64)."""


def outside_own_envelope(part: type[AerodynamicLoads], wings: list[PanelWing]) -> list[PanelWing]:
    """Return the points of ``wings`` outside ``part``'s own ENVELOPE, where its own check never looks."""
    envelope = dict(getattr(part, "ENVELOPE", {}) or {})
    if not envelope:
        return []
    found = []
    for wing in wings:
        shape = {"area": wing.planform.area, "AR": wing.planform.aspect_ratio}
        shape.update(sweep=wing.planform.sweep, taper=wing.planform.taper)
        if not inside_envelope(envelope, shape).all():
            found.append(wing)
            continue
        points = {name: getattr(wing.condition, name) for name in ("CL", "mach", "altitude")}
        outside = ~inside_envelope(envelope, points)
        if outside.any():
            found.append(wing.with_points(np.flatnonzero(outside)))
    return found


def part_errors(part: type[AerodynamicLoads], wings: list[PanelWing]) -> list[str]:
    """Return a sentence for each gradient of ``part`` that is off on ``wings``, naming the part."""
    return [
        f"part {part.model_name}: d CD/d {name} is off by {error.error:.2g} at {error.where}: analytic "
        f"{error.analytic:.6g}, finite difference {error.estimate:.6g}"
        for name, error in gradient_errors(part, wings=wings).items()
        if error.error > GRADIENT_RTOL
    ]


def _sums(model: type[CompositeLoads], wing: PanelWing) -> dict[str, np.ndarray]:
    """Return the base's coefficients plus each increment's above CD0, and the summed gradients, by name."""
    cd0 = np.broadcast_to(np.asarray(wing.zero_lift_drag, dtype=float), (len(wing.condition),))
    expected: dict[str, np.ndarray] = {}
    for index, part in enumerate(model.parts()):
        built = build_wing(part, wing, part.new_workspace())
        coefficients = built.coefficients(wing.condition, wing.planform)
        gradients = built.drag_gradients(wing.condition, wing.planform)
        if coefficients_problem(coefficients, wing.condition) or gradients_problem(gradients, part, wing.condition):
            raise CheckSkipped(f"part {part.model_name} returns malformed results (its own checks report them)")
        if index == 0:
            expected.update({f"coefficient {k}": np.array(v, dtype=float) for k, v in coefficients.as_dict().items()})
        else:
            expected["coefficient CD"] = expected["coefficient CD"] + (coefficients.CD - cd0)
        for name in model.DRAG_DEPENDS_ON:
            if name in gradients and (name in part.GRADIENT_NAMES or name in part.DRAG_DEPENDS_ON):
                value = np.asarray(gradients[name], dtype=float) - (1.0 if name == "CD0" and index > 0 else 0.0)
                expected[f"gradient {name}"] = expected.get(f"gradient {name}", 0.0) + value
    return expected


def check_composition(model: type[AerodynamicLoads]) -> Measurement | None:
    """Check a buildup is its parts' sum over the union of their envelopes, each part right where it is taken.

    At every panel point of the buildup (inside the union of its parts' envelopes): its CD is the
    base's plus each increment's drag above CD0 and its gradients the sum of theirs (relative
    1e-12); and each part's gradients agree with finite differences (GRADIENT_RTOL) at the points
    outside that part's own ENVELOPE, where its own conformance run never evaluates it. A
    failure names the part. A model that is not a buildup passes: there is nothing to compose.
    """
    if not (isinstance(model, type) and issubclass(model, CompositeLoads)):
        return None
    wings = list(envelope_wings(model))
    if not wings:
        raise CheckSkipped("the parts' ENVELOPEs exclude every panel wing (judged by check envelope)")
    store = run_workspace(model)
    worst = 0.0
    for wing in wings:
        coefficients, gradients = observe(model, wing, store)
        if coefficients_problem(coefficients, wing.condition) or gradients_problem(gradients, model, wing.condition):
            raise CheckSkipped(
                "the buildup returns malformed results (judged by checks coefficients_shape, gradient_keys)"
            )
        observed = {f"coefficient {k}": np.asarray(v, dtype=float) for k, v in coefficients.as_dict().items()}
        observed.update({f"gradient {k}": np.asarray(v, dtype=float) for k, v in gradients.items()})
        for name, expected in _sums(model, wing).items():
            actual = observed[name]
            scale = np.maximum(np.abs(expected), 1e-4 if name.startswith("coefficient") else 1e-6)
            error = float(np.max(np.abs(actual - expected) / scale))
            worst = max(worst, error)
            if error > COMPOSITION_RTOL:
                index = int(np.argmax(np.abs(actual - expected) / scale))
                fail(
                    model,
                    f"on wing {wing.label}, point {index}, the buildup's {name} is {actual[index]:.12g} but its parts "
                    f"give {expected[index]:.12g} (the base's plus each increment's above CD0)",
                )
    problems = []
    for part in model.parts():
        outside = outside_own_envelope(part, wings)
        if outside:
            problems += [
                f"{p} (outside its own ENVELOPE, where the buildup takes it)" for p in part_errors(part, outside)
            ]
    if problems:
        fail(model, "; ".join(problems))
    return Measurement(worst, COMPOSITION_RTOL, f"the buildup against the sum of its {len(model.parts())} parts")
