"""The mission's Newton line search: the full bounded step, backed off only when an evaluation fails.

OpenMDAO's ``BoundsEnforceLS`` takes the full Newton step, clipped to the variables' bounds, and
lets an :class:`~openmdao.api.AnalysisError` (a loads model refusing an iterate) end the solve.
Its ``ArmijoGoldsteinLS`` retries such a step at half the length, but it also backtracks any step
that does not reduce the residual norm enough, which on the B738 mission multiplies the solve
time (measured: 14 s -> 52 s for the shipped case) for no gain in what converges.
:class:`BacktrackOnAnalysisError` is the one in between: the accepted steps are exactly
``BoundsEnforceLS``'s (same results), and a step whose evaluation raises is halved, up to
``maxiter`` times. It evaluates the model once per step, at the step; both of OpenMDAO's first
evaluate it again where Newton just has (see :class:`~cdadt.adapter.openmdao_internals.AcceptEveryStep`).
"""

from __future__ import annotations

from collections.abc import Callable

from cdadt.adapter.openmdao_internals import AcceptEveryStep

__all__ = ["BacktrackOnAnalysisError"]


class BacktrackOnAnalysisError(AcceptEveryStep):
    """Full bounded Newton steps; halve a step while evaluating it raises ``AnalysisError``.

    Options are ``ArmijoGoldsteinLS``'s: ``maxiter`` (default 5) retries, contraction ``rho``
    (default 0.5), ``bound_enforcement`` (default ``"scalar"``, as ``BoundsEnforceLS``) and
    ``print_bound_enforce``. ``c`` and ``method`` have no effect: every step that evaluates is
    accepted.

    Notes
    -----
    The first retry re-evaluates the failed step once before halving it (the way
    ``ArmijoGoldsteinLS`` counts its iterations); that costs one evaluation per failure only.
    If every retry fails, the last error propagates from the Newton solver as before.
    """

    SOLVER = "LS: BKAE"

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        self.searches = 0
        """How many line searches (one per Newton iteration) this solver has run."""
        self.on_search: list[Callable[[int], None]] = []
        """Called with the search's number as each line search starts (a watch of the solve)."""

    def solve(self) -> None:
        """Run one line search along the Newton step, counting it in :attr:`searches`."""
        self.searches += 1
        for observer in self.on_search:
            observer(self.searches)
        super().solve()
