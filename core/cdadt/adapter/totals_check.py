"""Block-fuel totals of a converged mission against central differences: a check, not a derivative.

What the mission tests and the verification report both measure: OpenMDAO's ``check_totals`` of
block fuel with respect to aircraft inputs, each analytic total judged against its central
difference with the difference's own noise allowed for (:func:`fd_relative_error`). The
framework's gradients are never computed this way; this module only checks them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.adapter.mission.analysis import BLOCK_FUEL

__all__ = ["FD_NOISE", "TOTALS_STEP", "block_fuel_totals", "fd_relative_error"]

TOTALS_STEP = 1e-5
"""The relative step of the block-fuel totals check."""

FD_NOISE = 1e-13
"""Relative noise of a converged mission's block fuel between neighbouring solves.

A central difference of step h carries an error of about ``FD_NOISE * |f| / h`` on top of its h²
truncation. Measured on the B738 (polar, 11 nodes): d(block fuel)/dS_ref = 0.0112 kg/m², a
near-zero derivative, converges as h² to the analytic value down to a floor of 3e-5 to 5e-5 of
itself at h/S = 1e-5 (h/S 1e-2: 0.45, 1e-3: 4.5e-3, 1e-4: 8.3e-5), i.e. 4e-14 to 9e-14 of block
fuel. A derivative is judged against that floor, not against a fixed fraction of itself.
"""


def fd_relative_error(
    analytic: Any, fd: Any, value: Any, step: float, rtol: float = 1e-5, scale: float | None = None
) -> float:
    """Return the error of ``analytic`` against ``fd`` relative to ``|fd|``, the difference's noise allowed for.

    ``value`` is the differenced function's value, ``step`` the absolute step and ``rtol`` the
    tolerance the result is compared with. The result is below ``rtol`` exactly when
    ``|analytic - fd| <= rtol |fd| + FD_NOISE |value| / step``: where the noise floor is negligible
    it is the plain relative error; a derivative near zero is judged against the accuracy its
    central difference can have. ``scale``, if given, replaces ``|fd|`` (an entry's largest
    derivative, for a vector whose other entries are near zero by nature).
    """
    floor = FD_NOISE * np.max(np.abs(value)) / step
    reference = np.abs(fd) if scale is None else scale
    return float(np.max(np.abs(np.asarray(analytic) - fd) / (reference + floor / rtol)))


def block_fuel_totals(
    problem: om.Problem, wrt: Sequence[str], step: float = TOTALS_STEP
) -> tuple[dict[Any, dict[str, Any]], dict[str, float]]:
    """Return ``check_totals``' data of block fuel with respect to ``wrt``, and each input's error.

    Central differences of relative step ``step`` of the converged ``problem`` (each one a new
    mission solve); errors by :func:`fd_relative_error`.
    """
    data = problem.check_totals(
        of=[BLOCK_FUEL], wrt=list(wrt), method="fd", form="central", step=step, step_calc="rel", out_stream=None
    )
    fuel = problem.get_val(BLOCK_FUEL)
    errors = {}
    for (_, name), entry in data.items():
        analytic = entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"]
        absolute_step = step * float(np.max(np.abs(problem.get_val(name))))
        errors[name] = fd_relative_error(analytic, entry["J_fd"], fuel, absolute_step)
    return data, errors
