r"""Drag buildup: a base model plus increment models, itself a loads model.

In the field, drag is a sum of contributions estimated separately (induced, lift-dependent
profile, compressibility, ...). :func:`~cdadt.models.compose` makes that sum a model of its own, so the
adapter, the missions and the conformance suite treat it like any other:

.. math:: C_D = C_{D,\text{base}} + \sum_i \left(C_{D,i} - C_{D_0}\right)

Every increment is an ordinary model of the form :math:`C_{D_0}` plus its own term, so any
installed model can serve as one and its stand-alone conformance stays meaningful. Lift and
moments are the base's, and so are ``MOMENT_DEPENDS_ON`` and the moment gradients. Gradients
add, the :math:`C_{D_0}` entry being
:math:`\partial_{C_{D_0}} C_{D,\text{base}} + \sum_i (\partial_{C_{D_0}} C_{D,i} - 1)`;
``DRAG_DEPENDS_ON`` is the union of the parts' and ``ENVELOPE`` their intersection. Each part keeps its own
workspace.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from cdadt.models.coefficients import AeroCoefficients
from cdadt.models.errors import LoadsError
from cdadt.models.loads import AerodynamicLoads, FlightCondition
from cdadt.models.planform import Planform
from cdadt.models.validation import finite_vector, per_point

__all__ = ["SEPARATOR", "CompositeLoads", "CompositeWorkspace", "combine"]

SEPARATOR = "+"
"""Joins the parts' names into a composite's ``model_name``: ``vortex_lattice+korn_wave``.

Never part of an installed model's name (those are Python identifiers), so a composite name
can always be split back into its parts.
"""

_ORDER = AerodynamicLoads.GRADIENT_NAMES + AerodynamicLoads.OPTIONAL_GRADIENT_NAMES


@dataclass(frozen=True)
class CompositeWorkspace:
    """One store per part of a composite, in the parts' order.

    Attributes
    ----------
    model_names : tuple of str
        The parts it was made for; a composite refuses a store made for other parts.
    parts : tuple
        Each part's ``new_workspace()`` (``None`` for a part with nothing to keep).
    """

    model_names: tuple[str, ...]
    parts: tuple[object, ...]

    def close(self) -> None:
        """Close every part's store that can be closed (a lattice's frees its solver)."""
        for part in self.parts:
            close = getattr(part, "close", None)
            if callable(close):
                close()


class CompositeLoads(AerodynamicLoads):
    """A base model plus increments; concrete composites are made by :func:`~cdadt.models.compose`.

    Attributes
    ----------
    BASE : type[AerodynamicLoads]
        The part lift, moments and the base drag come from.
    INCREMENTS : tuple of type[AerodynamicLoads]
        The parts whose drag above CD0 is added.
    """

    BASE: ClassVar[type[AerodynamicLoads]]
    INCREMENTS: ClassVar[tuple[type[AerodynamicLoads], ...]] = ()

    def __init__(self, parts: tuple[AerodynamicLoads, ...], zero_lift_drag: object, workspace: object) -> None:
        self._parts = parts
        self._zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)
        self._workspace = workspace

    @classmethod
    def parts(cls) -> tuple[type[AerodynamicLoads], ...]:
        """Return the base and the increments, in order."""
        return (cls.BASE, *cls.INCREMENTS)

    @classmethod
    def configured(cls, **changes: Any) -> type[AerodynamicLoads]:
        """Return the composite with the *base's* options changed (the ``[model]`` table's keys).

        An increment's options are set on the increment before composing:
        ``compose(base, increment.configured(...))``.
        """
        if not changes:
            return cls
        return combine((cls.BASE.configured(**changes), *cls.INCREMENTS))

    @classmethod
    def new_workspace(cls) -> CompositeWorkspace:
        """Return a record of a fresh store of every part."""
        parts = cls.parts()
        return CompositeWorkspace(tuple(p.model_name for p in parts), tuple(p.new_workspace() for p in parts))

    @classmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> CompositeLoads:
        """Build every part with the same arguments and its own store from ``workspace``."""
        parts = cls.parts()
        if workspace is None:
            stores: tuple[object, ...] = (None,) * len(parts)
        elif isinstance(workspace, CompositeWorkspace) and workspace.model_names == tuple(p.model_name for p in parts):
            stores = workspace.parts
        else:
            made_for = getattr(workspace, "model_names", None)
            raise LoadsError(
                f"{cls.model_name} needs the workspace from its own new_workspace(), got {type(workspace).__name__}"
                + (f" made for {SEPARATOR.join(made_for)}" if made_for else "")
            )
        arguments = {"planform": planform, "span_efficiency": span_efficiency, "zero_lift_drag": zero_lift_drag}
        built = tuple(part.build(**arguments, workspace=store) for part, store in zip(parts, stores, strict=True))
        return cls(built, zero_lift_drag, workspace)

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self._zero_lift_drag, len(condition), LoadsError)

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return the base's coefficients with every increment's drag above CD0 added."""
        cd0 = self._cd0(condition)
        base, *increments = (part.coefficients(condition, planform) for part in self._parts)
        cd = np.array(base.CD, dtype=float)
        for increment in increments:
            cd = cd + (increment.CD - cd0)
        return AeroCoefficients(CL=base.CL, CD=cd, CY=base.CY, Cl=base.Cl, Cm=base.Cm, Cn=base.Cn)

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the base's moment gradients: the moment is the base's (see ``MOMENT_DEPENDS_ON``)."""
        self._cd0(condition)
        return self._parts[0].moment_gradients(condition, planform)

    def moment_slope_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the base's derivatives of its moment slope: the moment is the base's."""
        self._cd0(condition)
        return self._parts[0].moment_slope_gradients(condition, planform)

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the sum of the parts' gradients; an increment's CD0 entry enters less one.

        A part contributes to an optional name (Mach, altitude) only if it declares it, as the
        adapter would read it; the seven gradient names every part must answer.
        """
        self._cd0(condition)
        zeros = np.zeros(len(condition))
        totals = {name: zeros.copy() for name in self.GRADIENT_NAMES}
        totals.update({name: zeros.copy() for name in self.OPTIONAL_GRADIENT_NAMES if name in self.DRAG_DEPENDS_ON})
        for index, part in enumerate(self._parts):
            gradients = part.drag_gradients(condition, planform)
            declared = type(part).DRAG_DEPENDS_ON
            for name in totals:
                if name in self.GRADIENT_NAMES or name in declared:
                    totals[name] = totals[name] + np.asarray(gradients[name], dtype=float)
            if index > 0:
                totals["CD0"] = totals["CD0"] - 1.0
        return totals


def combine(parts: Sequence[type[AerodynamicLoads]]) -> type[AerodynamicLoads]:
    """Return the composite of ``parts`` (the base first), flattening any composite among them.

    The structural half of :func:`~cdadt.models.compose`, which first holds each part to the
    models contract: every part here is taken to be a valid model already. With one part, that
    part itself is returned.

    Raises
    ------
    LoadsError
        If a model appears twice, or the parts' envelopes have no common range.
    """
    flat: list[type[AerodynamicLoads]] = []
    for part in parts:
        flat.extend(part.parts() if issubclass(part, CompositeLoads) else (part,))
    parts = flat
    names = [part.model_name for part in parts]
    joined = SEPARATOR.join(names)
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise LoadsError(f"{repeated[0]!r} appears more than once in {joined!r}; each model may be added once")
    if len(parts) == 1:
        return parts[0]
    declared = {name for part in parts for name in part.DRAG_DEPENDS_ON}
    envelope = _common_envelope(parts, joined)
    attributes = {
        "model_name": joined,
        "BASE": parts[0],
        "INCREMENTS": tuple(parts[1:]),
        "DRAG_DEPENDS_ON": tuple(name for name in _ORDER if name in declared),
        "MOMENT_DEPENDS_ON": tuple(parts[0].MOMENT_DEPENDS_ON),
        # The [model] table's options are the base's: --set model.X=... reaches the base.
        "OPTIONS": MappingProxyType(dict(parts[0].OPTIONS)),
        "options": MappingProxyType(dict(parts[0].options)),
        "ENVELOPE": envelope,
        "__module__": __name__,
        "__doc__": f"Drag buildup {joined}: {names[0]} plus the drag above CD0 of {', '.join(names[1:])}.",
    }
    return type(f"Composite[{joined}]", (CompositeLoads,), attributes)


def _common_envelope(parts: list[type[AerodynamicLoads]], joined: str) -> MappingProxyType:
    """Return where every part is valid: for each bounded name, the highest lowest and lowest highest."""
    bounds: dict[str, tuple[float, float]] = {}
    for part in parts:
        for name, (low, high) in dict(getattr(part, "ENVELOPE", {}) or {}).items():
            old_low, old_high = bounds.get(name, (-np.inf, np.inf))
            bounds[name] = (max(old_low, float(low)), min(old_high, float(high)))
    empty = [name for name, (low, high) in bounds.items() if low > high]
    if empty:
        raise LoadsError(f"the parts of {joined!r} have no common {empty[0]} range in their ENVELOPEs")
    return MappingProxyType(bounds)
