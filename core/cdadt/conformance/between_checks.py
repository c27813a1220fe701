r"""The between-samples check: what CD does between the panel's points is what its derivative says.

A finite difference looks at a point and a step on either side. A drag taken from a table, a
step, a kink or a branch whose derivative is missing or wrong can be exactly right there and
wrong everywhere else: the optimizer then follows a gradient that does not describe the drag it
meets. By the fundamental theorem of calculus, along any segment from :math:`a` to :math:`b`

.. math:: C_D(b) - C_D(a) = \int_a^b \frac{\partial C_D}{\partial x}\,dx,

and the right side is computed from the reported derivative alone, at Gauss-Legendre nodes
between the samples. For every declared input the segments run between neighbouring panel
values (:func:`segments_of`); a failure names the input, the segment and both numbers.

The tolerance
-------------
A segment passes when

.. math:: \left|\Delta C_D - I\right| \le \tau \max\left(V,\ |\Delta C_D|,\ C_{D,\text{floor}}\right)
   + \left|I - I_\text{coarser}\right|,
   \qquad V = \int_a^b \left|\frac{\partial C_D}{\partial x}\right| dx,

with :math:`\tau` = :data:`BETWEEN_RTOL` = 1e-4. :math:`V` is the total variation of CD along
the segment: a derivative within ``GRADIENT_RTOL`` (1e-5) of the truth everywhere integrates to
within 1e-5 :math:`V`, so a correct model's discrepancy is that plus the quadrature's error. The
quadrature is made small rather than assumed small: a segment along the flight condition or a
build argument (one vectorised call per refinement) is bisected (composite rule) until two
successive estimates agree within a tenth of the bound, so what remains is the model's; one
along a wing number (a solve per node) only until it passes, or settles. The last term, the
difference of the last two estimates, is in the bound only when the refinement ran out of
depth. What this check is after is an error
the size of a term (a step of a table, a missing branch): a discrepancy of a good fraction of
the change. 1e-4 of the variation, ten times the pointwise tolerance, still sees a term ten
thousand times smaller than the change, while leaving the n-point rule (:data:`GAUSS_NODES`)
room on a segment as long as the panel's gaps. The floor of one drag count keeps a segment
along which CD barely moves from being judged against its own rounding.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from cdadt.conformance.derivative_checks import unit_hint
from cdadt.conformance.differences import with_input
from cdadt.conformance.evaluation import build_wing, coefficients_problem, fail, gradients_problem
from cdadt.conformance.outcomes import CheckSkipped, Measurement
from cdadt.conformance.panel import CD_FLOOR, CHECKED_NAMES, LOWER_BOUNDS, PanelWing, panel_wings
from cdadt.conformance.subject import run_workspace
from cdadt.models import AerodynamicLoads, FlightCondition

__all__ = [
    "BETWEEN_RTOL",
    "BUILD_INPUT_SPANS",
    "GAUSS_NODES",
    "PLANFORM_GAUSS_NODES",
    "SegmentError",
    "check_between_samples",
    "segment_errors",
    "segments_of",
]

BETWEEN_RTOL = 1e-4
"""Largest discrepancy of a segment, relative to the variation of CD along it (see the module)."""

GAUSS_NODES = 4
"""Gauss-Legendre nodes per (sub)segment of a flight-condition input or build argument: exact to degree 7."""

PLANFORM_GAUSS_NODES = 3
"""Nodes per (sub)segment of a wing number, each a new geometry (a lattice solve): exact to degree 5."""

_DEPTH = {"cheap": 5, "planform": 2}
"""How often a segment is bisected at most: 32 subsegments along the condition, 4 along a wing number."""

BUILD_INPUT_SPANS = (0.5, 2.0)
"""The segments of CD0 and e: from half the wing's value to it, and from it to twice (three quarters
to 1.25 times for e, which has a physical ceiling): one panel value, so no neighbours to run to."""

_NODE_INPUTS = ("CL", "mach", "altitude")
_WING_INPUTS = ("area", "AR", "sweep", "taper")
_PLANFORM_FIELDS = {"area": "area", "AR": "aspect_ratio", "sweep": "sweep", "taper": "taper"}


@dataclass(frozen=True)
class SegmentError:
    """The worst segment of one input.

    Attributes
    ----------
    name : str
        The input.
    ratio : float
        Its discrepancy over the allowed one (a pass is at most 1).
    where : str
        The segment and the point, as a message names them.
    change, integral : float
        CD(b) - CD(a), and the integral of the reported derivative from a to b.
    allowed : float
        The bound the discrepancy was held to.
    """

    name: str
    ratio: float
    where: str
    change: float
    integral: float
    allowed: float


# evaluate(values of shape (segments, nodes, points), derivative?) -> CD or dCD/dx, same shape
Evaluator = Callable[[np.ndarray, bool], np.ndarray]


def _rule(a: np.ndarray, b: np.ndarray, pieces: int, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the composite Gauss-Legendre nodes and weights on [a, b] (shape (segments, points) each)."""
    t, w = np.polynomial.legendre.leggauss(nodes)
    start = np.arange(pieces)[:, None]
    fraction = ((start + (t[None, :] + 1.0) / 2.0) / pieces).ravel()  # (pieces * nodes,)
    weights = np.tile(w / (2.0 * pieces), pieces)
    x = a[:, None, :] + (b - a)[:, None, :] * fraction[None, :, None]
    return x, (b - a)[:, None, :] * weights[None, :, None]


def _judge(evaluate: Evaluator, a: np.ndarray, b: np.ndarray, nodes: int, depth: int, settle: bool):
    """Return (change, integral, allowed) per segment and point, refining where needed.

    A segment is bisected until its estimate has settled (two successive ones within a tenth
    of the allowed discrepancy) or, unless ``settle``, as soon as it passes (a wing number's
    nodes are solves); past ``depth`` the last two estimates' difference is added to what is
    allowed, since the quadrature's own doubt is not the model's.
    """
    ends = evaluate(np.stack([a, b], axis=1), False)
    change = ends[:, 1, :] - ends[:, 0, :]
    open_ = np.ones(change.shape, dtype=bool)
    integral = allowed = previous = doubt = None
    for level in range(depth + 1):
        x, weights = _rule(a, b, 2**level, nodes)
        g = evaluate(x, True)  # every segment again: one vectorised call, or one open wing-number segment
        estimate = np.sum(weights * g, axis=1)
        variation = np.sum(np.abs(weights) * np.abs(g), axis=1)
        bound = BETWEEN_RTOL * np.maximum(np.maximum(variation, np.abs(change)), CD_FLOOR)
        integral = estimate if integral is None else np.where(open_, estimate, integral)
        allowed = bound if allowed is None else np.where(open_, bound, allowed)
        doubt = np.full(change.shape, np.inf) if previous is None else np.abs(integral - previous)
        settled = doubt <= 0.1 * allowed
        open_ &= ~settled if settle else ~settled & (np.abs(change - integral) > allowed)
        if not open_.any():
            break
        previous = integral.copy()
    if open_.any() and np.isfinite(doubt).all():  # out of depth: the quadrature's own doubt counts
        allowed = np.where(open_, allowed + doubt, allowed)
    return change, integral, allowed


def segments_of(values: np.ndarray) -> list[tuple[float, float]]:
    """Return the segments between neighbouring distinct ``values``, in increasing order."""
    distinct = np.unique(np.asarray(values, dtype=float))
    return list(zip(distinct[:-1].tolist(), distinct[1:].tolist(), strict=True))


def _condition_rows(wing: PanelWing, rows: np.ndarray) -> tuple[FlightCondition, object]:
    condition = FlightCondition(**{name: values[rows] for name, values in wing.condition.as_dict().items()})
    return condition, wing.zero_lift_drag_at(rows)


def _node_input(model, wing: PanelWing, name: str, store: object):
    """Return (evaluator, a, b, labels) for ``name`` along the wing's own points (one point per segment)."""
    values = getattr(wing.condition, name)
    segments = segments_of(values)
    if not segments:
        return None
    bases = np.array([int(np.flatnonzero(values == low)[0]) for low, _ in segments])
    a = np.array([[low] for low, _ in segments])
    b = np.array([[high] for _, high in segments])

    def evaluate(x: np.ndarray, derivative: bool) -> np.ndarray:
        count = x.shape[1]
        rows = np.repeat(bases, count)
        condition, cd0 = _condition_rows(wing, rows)
        condition = condition.replace(**{name: x[:, :, 0].ravel()})
        point = replace(wing, condition=condition, zero_lift_drag=cd0)
        return _evaluate(model, point, name, derivative, store).reshape(x.shape)

    labels = [(f"{name} {low:g} to {high:g}", [int(base)]) for (low, high), base in zip(segments, bases, strict=True)]
    return evaluate, a, b, labels


def _build_input(model, wing: PanelWing, name: str, store: object):
    """Return (evaluator, a, b, labels) for CD0 or e: below and above the wing's value, at every point."""
    points = len(wing.condition)
    value = np.broadcast_to(np.asarray(wing.zero_lift_drag if name == "CD0" else wing.span_efficiency), (points,))
    low, high = BUILD_INPUT_SPANS if name == "CD0" else (0.75, 1.25)
    a = np.stack([low * value, value])
    b = np.stack([value, high * value])

    def evaluate(x: np.ndarray, derivative: bool) -> np.ndarray:
        out = np.empty(x.shape)
        if name == "CD0":  # one build: the zero-lift drag may be given per point
            segments, count, _ = x.shape
            condition, _ = _condition_rows(wing, np.tile(np.arange(points), segments * count))
            cd0 = x.reshape(-1)
            point = replace(wing, condition=condition, zero_lift_drag=cd0)
            return _evaluate(model, point, name, derivative, store).reshape(x.shape)
        for s in range(x.shape[0]):
            for k in range(x.shape[1]):  # e is one number per build: a build per node
                out[s, k] = _evaluate(model, with_input(wing, name, float(x[s, k, 0])), name, derivative, store)
        return out

    labels = [
        (f"{name} from {low:g} to 1 times the wing's ({name} {value[0]:g} at point 0)", list(range(points))),
        (f"{name} from 1 to {high:g} times the wing's ({name} {value[0]:g} at point 0)", list(range(points))),
    ]
    return evaluate, a, b, labels


def _wing_input(model, wing: PanelWing, others: list[PanelWing], name: str, store: object):
    """Return (evaluator, a, b, labels) for a wing number: to the nearest value another panel wing has.

    One segment, towards the closer of the neighbours below and above (each node is a new
    geometry: for a lattice, a solve with derivatives); the panel's own spread of the number
    is what the fixed and random wings' pointwise checks sample.
    """
    value = float(getattr(wing.planform, _PLANFORM_FIELDS[name]))
    neighbours = np.array([getattr(other.planform, _PLANFORM_FIELDS[name]) for other in others], dtype=float)
    neighbours = neighbours[(neighbours != value) & (neighbours > LOWER_BOUNDS.get(name, -np.inf))]
    if neighbours.size == 0:
        return None
    nearest = float(neighbours[np.argmin(np.abs(neighbours - value))])
    spans = [(min(value, nearest), max(value, nearest))]
    points = len(wing.condition)
    a = np.array([[low] * points for low, _ in spans])
    b = np.array([[high] * points for _, high in spans])

    def evaluate(x: np.ndarray, derivative: bool) -> np.ndarray:
        out = np.empty(x.shape)
        for s in range(x.shape[0]):
            for k in range(x.shape[1]):
                out[s, k] = _evaluate(model, with_input(wing, name, float(x[s, k, 0])), name, derivative, store)
        return out

    labels = [(f"{name} {low:g} to {high:g}, the other wing numbers held", list(range(points))) for low, high in spans]
    return evaluate, a, b, labels


def _every_point(wings: list[PanelWing]) -> PanelWing:
    """Return the first wing at every point of the wings sharing its planform and span efficiency.

    For a case's flown panel, the case's wing at every node of every phase; for the default
    panel, the first wing.
    """
    first = wings[0]
    same = [w for w in wings if w.planform.key == first.planform.key and w.span_efficiency == first.span_efficiency]
    if len(same) == 1:
        return first
    names = FlightCondition.NAMES
    condition = FlightCondition(**{n: np.concatenate([w.condition.as_dict()[n] for w in same]) for n in names})
    cd0 = np.concatenate(
        [np.broadcast_to(np.asarray(w.zero_lift_drag, dtype=float), (len(w.condition),)) for w in same]
    )
    label = first.label.split(" in phase ")[0] + " at every flown node" if " in phase " in first.label else first.label
    return PanelWing(label, first.planform, condition, first.span_efficiency, cd0)


def _evaluate(model, wing: PanelWing, name: str, derivative: bool, store: object) -> np.ndarray:
    built = build_wing(model, wing, store)
    if not derivative:
        result = built.coefficients(wing.condition, wing.planform)
        problem = coefficients_problem(result, wing.condition)
        if problem:
            raise CheckSkipped(f"{problem} (judged by check coefficients_shape)")
        return np.asarray(result.CD, dtype=float)
    gradients = built.drag_gradients(wing.condition, wing.planform)
    problem = gradients_problem(gradients, model, wing.condition)
    if problem:
        raise CheckSkipped(f"{problem} (judged by check gradient_keys)")
    return np.asarray(gradients[name], dtype=float)


def segment_errors(model: type[AerodynamicLoads], store: object = None) -> dict[str, SegmentError]:
    """Return, for every declared input, its worst segment over the panel (see the module).

    The flight-condition inputs (CL, Mach, altitude) run between each fixed panel wing's own
    points; CD0 and e from half (three quarters) of the wing's value to twice (1.25 times) it; each
    wing number from the first panel wing's value (at every point of every wing sharing its
    planform: a case's wing at every flown node) to the nearest value another panel wing has,
    the other numbers held.
    """
    declared = [name for name in CHECKED_NAMES if name in model.DRAG_DEPENDS_ON]
    wings = list(panel_wings(model))
    if not wings:
        raise CheckSkipped("the model's ENVELOPE excludes every panel wing (judged by check envelope)")
    if store is None:
        store = model.new_workspace()
    worst: dict[str, SegmentError] = {}
    jobs = []
    for wing in wings:  # each wing's condition segments together: a lattice solves its wing once
        jobs += [
            (name, wing, _node_input(model, wing, name, store), "cheap") for name in declared if name in _NODE_INPUTS
        ]
        jobs += [
            (name, wing, _build_input(model, wing, name, store), "cheap") for name in declared if name in ("CD0", "e")
        ]
    first = _every_point(wings)
    jobs += [
        (name, first, _wing_input(model, first, wings[1:], name, store), "planform")
        for name in declared
        if name in _WING_INPUTS
    ]
    for name, wing, job, kind in jobs:
        if job is None:
            continue
        evaluate, a, b, labels = job
        nodes = PLANFORM_GAUSS_NODES if kind == "planform" else GAUSS_NODES
        change, integral, allowed = _judge(evaluate, a, b, nodes, _DEPTH[kind], settle=kind == "cheap")
        ratio = np.abs(change - integral) / allowed
        s, p = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
        if name not in worst or ratio[s, p] > worst[name].ratio:
            label, points = labels[s]
            index = points[p] if len(points) > p else points[0]
            condition = wing.condition
            where = (
                f"{label} on wing {wing.label} at point {index} (CL {condition.CL[index]:g}, Mach "
                f"{condition.mach[index]:g}, altitude {condition.altitude[index]:g} m)"
            )
            worst[name] = SegmentError(
                name, float(ratio[s, p]), where, float(change[s, p]), float(integral[s, p]), float(allowed[s, p])
            )
    return {name: worst[name] for name in declared if name in worst}


def check_between_samples(model: type[AerodynamicLoads]) -> Measurement:
    """Check for every declared input, the change in CD between neighbouring panel points is its derivative's integral.

    Gauss-Legendre along each segment (refined until the quadrature is settled), against
    ``CD(b) - CD(a)``; see :mod:`cdadt.conformance.between_checks` for the segments and the
    tolerance, 1e-4 of the variation of CD along the segment.
    """
    errors = segment_errors(model, run_workspace(model))
    if not errors:
        return Measurement(0.0, 1.0, "no declared input has two panel values to run between")
    wrong = [
        f"d CD/d {name} integrated along {found.where} gives {found.integral:.8g}, but CD changes by "
        f"{found.change:.8g} (difference {abs(found.change - found.integral):.3g}, allowed {found.allowed:.3g})"
        f"{unit_hint(found.integral, found.change)}"
        for name, found in errors.items()
        if found.ratio > 1.0
    ]
    if wrong:
        fail(
            model,
            "; ".join(wrong) + ". CD moves between the panel's samples in a way its derivative does not say: a step "
            "or table in CD, a branch whose derivative is missing or wrong, or a derivative of another quantity",
        )
    worst = max(errors.values(), key=lambda found: found.ratio)
    each = ", ".join(f"{name} {found.ratio:.1e}" for name, found in errors.items())
    return Measurement(
        worst.ratio, 1.0, f"discrepancy over allowed, worst d CD/d {worst.name} along {worst.where}; by input: {each}"
    )
