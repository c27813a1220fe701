# SPDX-License-Identifier: GPL-3.0-or-later
"""optvl's adjoint, with its right-hand side from the force routines' reverse pass alone.

``OVLSolver.execute_run_sensitivities`` solves, for each function f, the adjoint
A^T lambda = -df/dGamma and then reverse-differentiates f + lambda^T R with respect to the
inputs. Its right-hand side df/dGamma comes from a whole reverse pass whose residual part
(``get_res_b``, nine tenths of the pass at 6x20) is seeded with zeros: it adds nothing to
df/dGamma, and its geometry seeds are thrown away. :func:`sensitivities` takes df/dGamma from
the force and velocity routines' reverse passes (``aero_b``, ``velsum_b``) instead, then
proceeds exactly as optvl does. The result is bit-identical (a test compares every entry),
and a function's derivatives cost one whole reverse pass instead of two.

It reads optvl below its documented surface: the Fortran module's ``aero_b``, ``velsum_b``
and ``solve_adjoint`` (which optvl's own OpenMDAO wrapper calls) and the solver's
``_execute_jac_vec_prod_rev``. :data:`OPTVL_NAMES_USED` lists them, with one test each; a
solver that lacks one is differentiated by ``execute_run_sensitivities`` instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["OPTVL_NAMES_USED", "has_fast_adjoint", "sensitivities"]

OPTVL_NAMES_USED = (
    "avl.aero_b",
    "avl.velsum_b",
    "avl.solve_adjoint",
    "_execute_jac_vec_prod_rev",
    "set_function_ad_seeds",
    "get_gamma_ad_seeds",
    "set_gamma_ad_seeds",
    "get_residual_ad_seeds",
)
"""Attributes of an ``OVLSolver`` (dotted: of its Fortran module) that :func:`sensitivities` calls."""


def has_fast_adjoint(solver: Any) -> bool:
    """Say whether ``solver`` has every attribute in :data:`OPTVL_NAMES_USED`."""
    for dotted in OPTVL_NAMES_USED:
        owner: Any = solver
        for part in dotted.split("."):
            owner = getattr(owner, part, None)
            if owner is None:
                return False
    return True


def _force_gradient_in_circulation(solver: Any, func: str) -> Any:
    """Return d(func)/d(circulation) at the solver's current solution, its seeds cleared after."""
    solver.set_function_ad_seeds({func: 1.0})
    solver.avl.aero_b()
    solver.avl.velsum_b()
    gradient = solver.get_gamma_ad_seeds()
    solver.set_function_ad_seeds({func: 1.0}, scale=0.0)
    return gradient


def sensitivities(solver: Any, funcs: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Return ``solver.execute_run_sensitivities(funcs)``'s result, computed with one reverse pass fewer per function.

    ``solver`` must have just solved (its circulation is the current solution).
    """
    if not has_fast_adjoint(solver):
        return solver.execute_run_sensitivities(list(funcs))
    result: dict[str, dict[str, Any]] = {}
    for func in funcs:
        solver.set_gamma_ad_seeds(-1.0 * _force_gradient_in_circulation(solver, func))
        solver.avl.solve_adjoint(False, False)  # no control-surface or stability-derivative adjoints
        adjoint = solver.get_residual_ad_seeds()
        constraints, geometry, mesh, _, _, _, parameters, references = solver._execute_jac_vec_prod_rev(
            func_seeds={func: 1.0}, res_seeds=adjoint
        )
        entry: dict[str, Any] = dict(constraints)
        for surface in geometry:
            entry[surface] = geometry[surface] | mesh[surface]
        entry.update(parameters)
        entry.update(references)
        result[func] = entry
    return result
