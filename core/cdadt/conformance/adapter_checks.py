"""The adapter check: the model installed in :class:`~cdadt.adapter.AerodynamicLoadsComp` passes check_partials.

The OpenMDAO problem is built by :mod:`cdadt.adapter.conformance_partials` (only the adapter may import
OpenMDAO); the judgement is here, in :func:`partials_problems`, a plain function of the
comparisons so that it can be shown to fail without a broken adapter.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from cdadt.conformance.differences import GRADIENT_RTOL
from cdadt.conformance.evaluation import build, coefficients_of, gradients_of
from cdadt.conformance.outcomes import CheckSkipped
from cdadt.conformance.panel import (
    CD_FLOOR,
    NAME_SCALES,
    PANEL_SPAN_EFFICIENCY,
    PANEL_ZERO_LIFT_DRAG,
    panel_condition,
    panel_wings,
)
from cdadt.models import AerodynamicLoads
from cdadt.models.contract import contract_problems

__all__ = ["ADAPTER_NODES", "ADAPTER_RTOL", "check_adapter_partials", "partials_problems"]

ADAPTER_RTOL = GRADIENT_RTOL
"""Largest error of a declared partial against OpenMDAO's central difference (relative step 1e-6).

The error is the largest entry of ``|J - J_fd|`` over the largest entry of ``|J|``, ``|J_fd|``
or one drag count of force (``CD_FLOOR * q * S``) per unit of the input's reference magnitude.
"""

ADAPTER_NODES = 3
"""Nodes of the component: the panel's three flight points above Mach 0.

Mach 0 is left out because OpenMDAO's central difference would step it negative, which a
FlightCondition refuses.
"""


def partials_problems(
    comparisons: Mapping[str, Any],
    expected: set[str],
    references: Mapping[str, float],
    force_floor: float,
) -> list[str]:
    """Return what is wrong with the component's partials of ``drag``.

    Parameters
    ----------
    comparisons : mapping
        Input name -> :class:`cdadt.adapter.conformance_partials.PartialComparison`.
    expected : set of str
        The inputs a partial must be declared for, and no others.
    references : mapping
        Input name -> its reference magnitude (for the error floor).
    force_floor : float
        One drag count of force, newtons: ``CD_FLOOR * q * S``.
    """
    problems = []
    declared = {name for name, comparison in comparisons.items() if comparison.declared}
    for name in sorted(expected - declared):
        problems.append(f"no partial of drag is declared with respect to {name}, which DRAG_DEPENDS_ON implies")
    for name in sorted(declared - expected):
        problems.append(f"a partial of drag with respect to {name} is declared, but DRAG_DEPENDS_ON does not imply it")
    for name in sorted(declared & expected):
        comparison = comparisons[name]
        if not comparison.sparse:
            problems.append(f"the partial with respect to {name} is declared dense; rows and cols are required")
        analytic, estimate = comparison.analytic, comparison.finite_difference
        scale = max(np.max(np.abs(analytic)), np.max(np.abs(estimate)), force_floor / references[name])
        error = float(np.max(np.abs(analytic - estimate)) / scale)
        if error > ADAPTER_RTOL:
            problems.append(
                f"d drag/d {name} is off by {error:.2g} (tolerance {ADAPTER_RTOL:g}): analytic "
                f"{np.ravel(analytic)[np.argmax(np.abs(np.ravel(analytic - estimate)))]:.6g}, finite difference "
                f"{np.ravel(estimate)[np.argmax(np.abs(np.ravel(analytic - estimate)))]:.6g}"
            )
    return problems


def check_adapter_partials(model: type[AerodynamicLoads]) -> None:
    """AerodynamicLoadsComp with this model passes check_partials and declares exactly the implied sparsity."""
    try:
        from cdadt.adapter.conformance_partials import DYNAMIC_PRESSURE, GRADIENT_INPUTS, compare_drag_partials
    except ImportError as exc:
        raise CheckSkipped(f"the OpenMDAO adapter is not importable: {exc}") from exc
    problems = contract_problems(model)
    if problems:
        # The component refuses such a class outright; the contract checks report why.
        raise CheckSkipped(f"the adapter refuses this class ({'; '.join(problems)}), judged by the contract checks")
    wing = next(panel_wings())
    condition = panel_condition()[1 : 1 + ADAPTER_NODES]
    # A model that returns malformed results would fail here for reasons other checks own.
    workspace = model.new_workspace()
    built = build(model, wing.planform, workspace=workspace)
    coefficients_of(built, condition, wing.planform)
    gradients_of(built, model, condition, wing.planform)

    comparisons = compare_drag_partials(
        model,
        wing.planform,
        condition,
        span_efficiency=PANEL_SPAN_EFFICIENCY,
        zero_lift_drag=PANEL_ZERO_LIFT_DRAG,
        workspace=workspace,
    )
    area_input = GRADIENT_INPUTS["area"]
    expected = {DYNAMIC_PRESSURE, area_input} | {GRADIENT_INPUTS[name] for name in model.DRAG_DEPENDS_ON}
    values = {
        "CL": condition.CL,
        "mach": condition.mach,
        "altitude": condition.altitude,
        "CD0": PANEL_ZERO_LIFT_DRAG,
        "e": PANEL_SPAN_EFFICIENCY,
        "area": wing.planform.area,
        "AR": wing.planform.aspect_ratio,
        "sweep": wing.planform.sweep,
        "taper": wing.planform.taper,
    }
    references = {
        GRADIENT_INPUTS[name]: float(np.max(np.maximum(np.abs(value), NAME_SCALES[name])))
        for name, value in values.items()
    }
    q = float(np.max(condition.dynamic_pressure))
    references[DYNAMIC_PRESSURE] = q
    problems = partials_problems(comparisons, expected, references, CD_FLOOR * q * wing.planform.area)
    if problems:
        raise AssertionError("; ".join(problems))
