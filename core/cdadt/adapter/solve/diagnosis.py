"""Why a mission did not converge: a bound that holds the solution back, a NaN's origin, or divergence.

"Failed to converge in 20 iterations" tells a user nothing they can act on. :func:`diagnose` reads
the state a failed solve left behind and returns a :class:`Diagnosis`: what kind of failure it
is, where it sits (variable, mission phase, nodes), a one-line message and what to change.

- **bound**: a variable the Newton solver kept pushing past a limit OpenConcept puts on it (the
  steady-flight throttle's 1.05, the balanced-field V1's speed range, ...). The mission asks for
  something the aircraft cannot do; the solver stalls against the wall.
- **nan**: a component returned NaN from finite inputs (OpenConcept's skin-friction fit at a
  negative airspeed takes the log of a negative Reynolds number); the first such component in
  execution order is the origin, whoever later refused the NaN.
- **model_error**: an installed loads model refused the state it was handed.
- **diverged** / **iteration_limit**: none of the above, and the residual grew / shrank but not
  to the tolerance in the iterations allowed.

:class:`~cdadt.adapter.solve.bound_watch.BoundWatch` (re-exported here) records, while a solve
runs, which variables the line search pulled back to a bound: that is what separates a bound
that blocks the solution from a variable that simply sits on one (every fuel-burn integral
starts at its lower bound, zero).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.openmdao_internals import NEWTON_LIMIT, initial_residual_norm
from cdadt.adapter.solve.bound_watch import BoundWatch

__all__ = ["BoundHit", "BoundWatch", "Diagnosis", "NaNOrigin", "diagnose"]


@dataclass(frozen=True)
class BoundHit:
    """A variable the solver pushed against one of its bounds, where it stays.

    Attributes
    ----------
    variable : str
        The output's absolute name, e.g. ``mission.climb.steadyflt.throttle``.
    phase : str or None
        The mission phase it belongs to (``climb``), if any.
    side : str
        ``"upper"`` or ``"lower"``.
    bound : float
        The bound's value, in the variable's units.
    units : str or None
        Those units.
    nodes : tuple of int
        The nodes (indices into the variable) sitting at the bound.
    size : int
        How many entries the variable has (the phase's node count for a per-node variable).
    """

    variable: str
    phase: str | None
    side: str
    bound: float
    units: str | None
    nodes: tuple[int, ...]
    size: int

    def describe(self) -> str:
        """Say where, in words: ``mission.climb.steadyflt.throttle at its upper bound 1.05 at nodes 5-10 of 11``."""
        where = "" if self.size == 1 else f" at {_nodes(self.nodes)} of {self.size}"
        units = f" {self.units}" if self.units else ""
        return f"{self.variable} at its {self.side} bound {self.bound:g}{units}{where}"


@dataclass(frozen=True)
class NaNOrigin:
    """The first component (in execution order) that produced a non-finite value from finite inputs.

    Attributes
    ----------
    component : str
        Its path, e.g. ``mission.v1v0.acmodel.zero_lift_drag.wing_friction``.
    component_type : str
        Its class, e.g. ``SkinFrictionCoefficient_JetTransport``.
    phase : str or None
        The mission phase it belongs to.
    outputs : tuple of str
        Its outputs that are not finite.
    nodes : tuple of int
        The entries of the first of them that are not finite.
    suspect_inputs : Mapping[str, float]
        Its inputs that are zero or negative at those nodes (the most negative value of each):
        speeds, densities and temperatures that no flight condition has.
    suspect_units : Mapping[str, str or None]
        The units of each of those values.
    component_module : str
        The module its class is defined in (``openconcept.aerodynamics...``).
    """

    component: str
    component_type: str
    phase: str | None
    outputs: tuple[str, ...]
    nodes: tuple[int, ...]
    suspect_inputs: Mapping[str, float] = field(default_factory=dict)
    suspect_units: Mapping[str, str | None] = field(default_factory=dict)
    component_module: str = ""


@dataclass(frozen=True)
class Diagnosis:
    """Why a solve failed, and what to change.

    Attributes
    ----------
    kind : str
        ``"bound"``, ``"nan"``, ``"model_error"``, ``"diverged"`` or ``"iteration_limit"``
        (``"unknown"`` if diagnosing itself failed).
    message : str
        One line: the cause, where it is.
    advice : str
        One line: what to change in the case.
    error : str or None
        The solver's or the model's own message.
    bounds : tuple of BoundHit
        Every blocking bound (also listed for the other kinds, as context).
    nan_origin : NaNOrigin or None
        Where a NaN first appeared, if one did.
    residual_norm, initial_residual_norm : float or None
        The Newton residual norm at the end and at the start of the failed solve.
    """

    kind: str
    message: str
    advice: str
    error: str | None = None
    bounds: tuple[BoundHit, ...] = ()
    nan_origin: NaNOrigin | None = None
    residual_norm: float | None = None
    initial_residual_norm: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """Return plain data for JSON (tuples as lists, non-finite numbers as ``None``)."""
        return _plain(asdict(self))


def diagnose(
    problem: om.Problem,
    error: BaseException | str | None = None,
    *,
    pushed: Iterable[tuple[str, str]] | None = None,
) -> Diagnosis:
    """Return why the last solve of ``problem`` failed, from the state it left behind.

    Parameters
    ----------
    problem : openmdao.api.Problem
        The problem whose ``run_model()`` failed (call before changing anything).
    error : exception or str, optional
        What the solve raised (an ``AnalysisError``), if it raised.
    pushed : iterable of (str, str), optional
        ``(variable, side)`` pairs a :class:`BoundWatch` recorded during the solve. Without them,
        every variable sitting on a bound is reported, including those that merely start on one
        (a fuel-burn integral at zero): watch the solve to tell the blocking ones apart.

    Returns
    -------
    Diagnosis
    """
    text = None if error is None else str(error)
    outputs = {
        name: meta
        for name, meta in problem.model.list_outputs(
            residuals=True, bounds=True, units=True, out_stream=None, return_format="dict"
        ).items()
    }
    bounds = _blocking_bounds(outputs, None if pushed is None else set(pushed))
    origin = _nan_origin(problem, outputs)
    residual = _norm(outputs)
    initial = _initial_norm(problem)

    if origin is not None:
        return _nan_diagnosis(origin, bounds, text, residual, initial)
    if bounds:
        message, advice = _bound_words(bounds)
        return Diagnosis("bound", message, advice, text, bounds, None, residual, initial)
    if text is not None and NEWTON_LIMIT.search(text) is None:
        return Diagnosis(
            "model_error",
            f"the analysis refused a state: {text}",
            "the loads model refused a Newton iterate; check the case's wing and flight values against "
            "the model's documented range",
            text,
            bounds,
            None,
            residual,
            initial,
        )
    limit = NEWTON_LIMIT.search(text or "")
    iterations = f" in {limit['iterations']} iterations" if limit else ""
    worst = _worst_residual(outputs)
    if initial is not None and residual is not None and residual > initial:
        return Diagnosis(
            "diverged",
            f"the Newton solver diverged{iterations}: residual {initial:.3g} -> {residual:.3g}, largest in {worst}",
            "the mission's starting point is too far from a solution: fly a shorter or lower mission "
            "first, or move the changed values towards the shipped case's in steps",
            text,
            bounds,
            None,
            residual,
            initial,
        )
    progress = f": residual {initial:.3g} -> {residual:.3g}" if initial is not None and residual is not None else ""
    return Diagnosis(
        "iteration_limit",
        f"the Newton solver did not reach the tolerance{iterations}{progress}, largest residual in {worst}",
        "raise solver.maxiter, or loosen solver.atol / solver.rtol if the residual is already small",
        text,
        bounds,
        None,
        residual,
        initial,
    )


def _blocking_bounds(
    outputs: Mapping[str, Mapping[str, Any]], pushed: set[tuple[str, str]] | None
) -> tuple[BoundHit, ...]:
    hits = []
    for name, meta in outputs.items():
        value = np.atleast_1d(np.asarray(meta["val"], dtype=float)).ravel()
        for side in ("upper", "lower"):
            bound = meta.get(side)
            if bound is None or (pushed is not None and (name, side) not in pushed):
                continue
            limit = np.broadcast_to(np.asarray(bound, dtype=float).ravel(), value.shape)
            at = np.isclose(value, limit, rtol=1e-9, atol=1e-12)
            if at.any():
                hits.append(
                    BoundHit(
                        variable=name,
                        phase=_phase(name),
                        side=side,
                        bound=float(limit[at][0]),
                        units=meta.get("units"),
                        nodes=tuple(int(i) for i in np.flatnonzero(at)),
                        size=value.size,
                    )
                )
    return tuple(hits)


def _nan_origin(problem: om.Problem, outputs: Mapping[str, Mapping[str, Any]]) -> NaNOrigin | None:
    bad = {name for name, meta in outputs.items() if not np.all(np.isfinite(meta["val"]))}
    if not bad:
        return None
    inputs = problem.model.list_inputs(out_stream=None, return_format="dict", units=True)
    for component in problem.model.system_iter(recurse=True, typ=om.ExplicitComponent):
        prefix = component.pathname + "."
        own_bad = [name for name in bad if name.startswith(prefix) and "." not in name[len(prefix) :]]
        if not own_bad:
            continue
        own_inputs = {
            name[len(prefix) :]: np.atleast_1d(np.asarray(meta["val"], dtype=float)).ravel()
            for name, meta in inputs.items()
            if name.startswith(prefix) and "." not in name[len(prefix) :]
        }
        if not all(np.all(np.isfinite(value)) for value in own_inputs.values()):
            continue  # the NaN came in; keep looking upstream (earlier in execution order)
        own_bad.sort()
        first = np.atleast_1d(np.asarray(outputs[own_bad[0]]["val"], dtype=float)).ravel()
        nodes = np.flatnonzero(~np.isfinite(first))
        suspects, units = {}, {}
        for name, value in own_inputs.items():
            at = value[nodes] if value.size == first.size else value
            if at.size and np.min(at) <= 0.0:
                suspects[name] = float(np.min(at))
                units[name] = inputs[prefix + name].get("units")
        return NaNOrigin(
            component=component.pathname,
            component_type=type(component).__name__,
            phase=_phase(component.pathname),
            outputs=tuple(name[len(prefix) :] for name in own_bad),
            nodes=tuple(int(i) for i in nodes),
            suspect_inputs=suspects,
            suspect_units=units,
            component_module=type(component).__module__,
        )
    return None


def _nan_diagnosis(
    origin: NaNOrigin, bounds: tuple[BoundHit, ...], error: str | None, residual: float | None, initial: float | None
) -> Diagnosis:
    if origin.component.endswith(".aero_loads"):
        owner = "the loads model"
    elif origin.component_module.startswith("openconcept"):
        owner = f"OpenConcept's {origin.component_type}"
    else:
        owner = origin.component_type
    suspects = ", ".join(
        f"{name} = {value:.4g}{' ' + origin.suspect_units[name] if origin.suspect_units.get(name) else ''}"
        for name, value in origin.suspect_inputs.items()
    )
    inputs = f" (non-physical inputs there: {suspects})" if suspects else ""
    message = (
        f"a Newton iterate left the physical domain: NaN first appears in {owner} at {origin.component} "
        f"({', '.join(origin.outputs)} at {_nodes(origin.nodes)}){inputs}"
    )
    if error and "aero_loads" in error and not origin.component.endswith(".aero_loads"):
        message += "; the loads model only refused the NaN it was handed"
    if bounds:
        bound_message, advice = _bound_words(bounds)
        message += f"; meanwhile {bound_message}"
    else:
        advice = (
            "the solver stepped far from any solution, often because the aircraft cannot fly the mission: "
            "move the changed values towards the shipped case's (a nearby case that fails names the limit "
            "it meets), or fly a shorter or lower mission"
        )
    return Diagnosis("nan", message, advice, error, bounds, origin, residual, initial)


# What each known OpenConcept limit means, and what a case can change about it.
_THROTTLE_UPPER = (
    "the engines cannot give the thrust the prescribed {phase} needs",
    "raise ac|propulsion|engine|rating, or lower mission.{phase}.vertical_speed_ft_min or eas_kn, "
    "or reduce the induced drag (a higher span efficiency or aspect ratio)",
)
_THROTTLE_LOWER = (
    "even idle thrust is more than the prescribed {phase} needs",
    "make mission.{phase}.vertical_speed_ft_min shallower (closer to zero) or its eas_kn lower",
)
_V1 = (
    "the balanced-field takeoff has no decision speed in OpenConcept's range",
    "check the takeoff: ac|propulsion|engine|rating, ac|aero|airfoil_Cl_max, ac|aero|takeoff_flap_deg and the weights",
)
_GENERIC = (
    "the solution lies beyond a limit OpenConcept puts on it",
    "change the case so that the mission no longer needs {variable} past {bound:g}",
)


def _bound_words(bounds: tuple[BoundHit, ...]) -> tuple[str, str]:
    hit = bounds[0]
    short = hit.variable.rsplit(".", 1)[-1]
    if short == "throttle":
        cause, advice = _THROTTLE_UPPER if hit.side == "upper" else _THROTTLE_LOWER
    elif short == "takeoff|v1":
        cause, advice = _V1
    else:
        cause, advice = _GENERIC
    fields = {"phase": hit.phase or "phase", "variable": hit.variable, "bound": hit.bound}
    others = f" (and {len(bounds) - 1} more bound{'s' if len(bounds) > 2 else ''})" if len(bounds) > 1 else ""
    return f"{hit.describe()}: {cause.format(**fields)}{others}", advice.format(**fields)


def _phase(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 2 and parts[0] == "mission" else None


def _nodes(nodes: tuple[int, ...]) -> str:
    if not nodes:
        return "no node"
    runs, start, previous = [], nodes[0], nodes[0]
    for node in (*nodes[1:], None):
        if node is not None and node == previous + 1:
            previous = node
            continue
        runs.append(str(start) if start == previous else f"{start}-{previous}")
        if node is not None:
            start = previous = node
    return ("node " if len(nodes) == 1 else "nodes ") + ", ".join(runs)


def _norm(outputs: Mapping[str, Mapping[str, Any]]) -> float | None:
    total = sum(float(np.sum(np.square(np.asarray(meta["resids"], dtype=float)))) for meta in outputs.values())
    return float(np.sqrt(total)) if np.isfinite(total) else None


def _initial_norm(problem: om.Problem) -> float | None:
    return initial_residual_norm(problem.model.nonlinear_solver)


def _worst_residual(outputs: Mapping[str, Mapping[str, Any]]) -> str:
    worst, where = -1.0, "no variable"
    for name, meta in outputs.items():
        residual = np.abs(np.atleast_1d(np.asarray(meta["resids"], dtype=float)).ravel())
        if residual.size and np.nanmax(residual) > worst:
            worst = float(np.nanmax(residual))
            where = f"{name} ({_nodes((int(np.nanargmax(residual)),))})" if residual.size > 1 else name
    return where


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(key): _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(item) for item in value]
    if isinstance(value, float | np.floating):
        return float(value) if np.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value
