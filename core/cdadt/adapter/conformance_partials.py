"""The adapter's side of the conformance suite: ``check_partials`` on a loaded component.

It runs OpenMDAO's ``check_partials`` on an :class:`AerodynamicLoadsComp` carrying a given model.
The conformance suite judges the result; this module only builds the problem, because only
:mod:`cdadt.adapter` may import OpenMDAO. What it returns is plain numpy, so the caller needs
no OpenMDAO types to read it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import openmdao.api as om

from cdadt.adapter.mission.component import AerodynamicLoadsComp
from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform
from cdadt.schema import DYNAMIC_PRESSURE, LOADS_INPUTS

__all__ = ["GRADIENT_INPUTS", "PartialComparison", "compare_drag_partials"]

GRADIENT_INPUTS: Mapping[str, str] = MappingProxyType({name: entry.variable for name, entry in LOADS_INPUTS.items()})
"""Gradient name -> the component input it reaches, OpenConcept's names."""


@dataclass(frozen=True)
class PartialComparison:
    """The partial of ``drag`` with respect to one input, as declared and as finite-differenced.

    Attributes
    ----------
    wrt : str
        The input's name.
    declared : bool
        Whether the component declares this partial.
    sparse : bool
        Whether the declaration gives rows and columns (False for a dense declaration).
    analytic : numpy.ndarray or None
        The component's partial as a dense matrix; ``None`` when not declared.
    finite_differences : tuple of numpy.ndarray
        OpenMDAO's central finite difference of ``drag`` as a dense matrix, one per step.
    steps : tuple of float
        The relative steps, in the order of ``finite_differences``.
    """

    wrt: str
    declared: bool
    sparse: bool
    analytic: np.ndarray | None
    finite_differences: tuple[np.ndarray, ...]
    steps: tuple[float, ...] = ()

    @property
    def finite_difference(self) -> np.ndarray:
        """The finite difference at the first step."""
        return self.finite_differences[0]


def compare_drag_partials(
    model: type[AerodynamicLoads],
    planform: TrapezoidalPlanform,
    condition: FlightCondition,
    *,
    span_efficiency: float,
    zero_lift_drag: float,
    workspace: object = None,
    relative_steps: Sequence[float] = (1e-6,),
) -> dict[str, PartialComparison]:
    """Install ``model`` in a component with one node per point of ``condition`` and check its partials.

    One central difference per relative step (OpenMDAO's ``rel_avg``), so that a caller can
    take the best step, as the conformance suite's gradient study does.

    Returns
    -------
    dict
        Input name -> :class:`PartialComparison`, for every input of the component.
    """
    nodes = len(condition)
    problem = om.Problem(reports=False)
    component = AerodynamicLoadsComp(num_nodes=nodes, model=model, workspace=workspace)
    problem.model.add_subsystem("loads", component, promotes=["*"])
    problem.setup(check=False)
    values = {
        (GRADIENT_INPUTS["CL"], None): condition.CL,
        (GRADIENT_INPUTS["mach"], None): condition.mach,
        (GRADIENT_INPUTS["altitude"], "m"): condition.altitude,
        (DYNAMIC_PRESSURE, "Pa"): condition.dynamic_pressure,
        (GRADIENT_INPUTS["CD0"], None): np.full(nodes, zero_lift_drag),
        (GRADIENT_INPUTS["area"], "m**2"): planform.area,
        (GRADIENT_INPUTS["AR"], None): planform.aspect_ratio,
        (GRADIENT_INPUTS["sweep"], "deg"): planform.sweep,
        (GRADIENT_INPUTS["taper"], None): planform.taper,
        (GRADIENT_INPUTS["e"], None): span_efficiency,
    }
    for (name, units), value in values.items():
        problem.set_val(name, value, units=units)
    problem.run_model()
    # rel_avg scales the step by each input's mean magnitude, so a CL of zero at one node
    # does not shrink the step to nothing.
    steps = [float(step) for step in relative_steps]
    data = problem.check_partials(
        out_stream=None, method="fd", form="central", step=steps if len(steps) > 1 else steps[0], step_calc="rel_avg"
    )["loads"]
    comparisons = {}
    for (output, wrt), entry in data.items():
        if output != "drag":
            continue
        analytic = entry.get("J_fwd")
        estimates = entry["J_fd"] if isinstance(entry["J_fd"], list) else [entry["J_fd"]]
        comparisons[wrt] = PartialComparison(
            wrt=wrt,
            declared=analytic is not None,
            sparse=entry.get("rows") is not None,
            analytic=None if analytic is None else np.array(analytic, dtype=float),
            finite_differences=tuple(np.array(estimate, dtype=float) for estimate in estimates),
            steps=tuple(steps),
        )
    return comparisons
