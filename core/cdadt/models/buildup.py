"""Composing models into a drag buildup: :func:`compose`, the parts held to the models contract first.

The composite itself (:class:`~cdadt.models.CompositeLoads`, what its drag and gradients are) is
:mod:`cdadt.models.composite`; this module adds the check that makes a buildup of a class that
is not a valid model fail by name, which the contract (:mod:`cdadt.models.contract`) states and
which itself must know what a composite is.
"""

from __future__ import annotations

from cdadt.models.composite import CompositeLoads, combine
from cdadt.models.contract import contract_problems
from cdadt.models.errors import LoadsError
from cdadt.models.loads import AerodynamicLoads

__all__ = ["compose"]


def compose(base: type[AerodynamicLoads], *increments: type[AerodynamicLoads]) -> type[AerodynamicLoads]:
    """Return the model whose drag is ``base``'s plus each increment's drag above CD0.

    Parameters
    ----------
    base : type[AerodynamicLoads]
        Lift, moments and the base drag; already ``configured()`` with its options.
    *increments : type[AerodynamicLoads]
        Models of the form CD0 + a term, each already configured. A composite among the parts
        is flattened into its own parts. With none, ``base`` itself is returned.

    Returns
    -------
    type[AerodynamicLoads]
        A :class:`CompositeLoads` subclass named ``base+increment+...``.

    Raises
    ------
    LoadsError
        If a part is not a valid model (its problems are named) or a model appears twice.

    Examples
    --------
    >>> from cdadt.models import AeroCoefficients, FlightCondition, TrapezoidalPlanform
    >>> class Parasite(AerodynamicLoads):
    ...     model_name = "parasite"
    ...     DRAG_DEPENDS_ON = ("CD0",)
    ...     def __init__(self, cd0):
    ...         self.cd0 = cd0
    ...     @classmethod
    ...     def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
    ...         return cls(zero_lift_drag)
    ...     def coefficients(self, condition, planform):
    ...         return AeroCoefficients(CL=condition.CL, CD=self.cd0 + 0 * condition.CL)
    ...     def drag_gradients(self, condition, planform):
    ...         zeros = {name: 0 * condition.CL for name in self.GRADIENT_NAMES}
    ...         return {**zeros, "CD0": 1 + 0 * condition.CL}
    >>> class Doubled(Parasite):
    ...     model_name = "doubled"
    ...     def coefficients(self, condition, planform):
    ...         return AeroCoefficients(CL=condition.CL, CD=2 * self.cd0 + 0 * condition.CL)
    ...     def drag_gradients(self, condition, planform):
    ...         return {**super().drag_gradients(condition, planform), "CD0": 2 + 0 * condition.CL}
    >>> model = compose(Parasite, Doubled)
    >>> model.model_name, model.DRAG_DEPENDS_ON
    ('parasite+doubled', ('CD0',))
    >>> wing = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45)
    >>> built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=model.new_workspace())
    >>> condition = FlightCondition(CL=0.5, mach=0.78)
    >>> float(built.coefficients(condition, wing).CD[0]), float(built.drag_gradients(condition, wing)["CD0"][0])
    (0.04, 2.0)
    """
    for part in (base, *increments):
        problems = contract_problems(part) if not (isinstance(part, type) and issubclass(part, CompositeLoads)) else []
        if problems:
            raise LoadsError(f"{getattr(part, 'model_name', part)!r} cannot be composed: {'; '.join(problems)}")
    return combine((base, *increments))
