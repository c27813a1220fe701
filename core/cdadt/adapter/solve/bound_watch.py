"""Which variables a solve's line search keeps pulling back to a bound: :class:`BoundWatch`.

That is what separates a bound that blocks the solution from a variable that simply sits on one
(every fuel-burn integral starts at its lower bound, zero);
:func:`~cdadt.adapter.solve.diagnosis.diagnose` reads what the watch recorded.
"""

from __future__ import annotations

import warnings

import openmdao.api as om
from openmdao.utils.om_warnings import SolverWarning

from cdadt.adapter.openmdao_internals import BOUND_WARNING

__all__ = ["BoundWatch"]


class BoundWatch:
    """Record which variables a solve's line search keeps pulling back to their bounds.

    Use as ``with BoundWatch(problem) as watch: problem.run_model()``; then ``watch.pushed`` is
    the set of ``(variable, side)`` pairs pushed past a bound in each of the solve's last
    :attr:`PERSISTENCE` line searches: a wall the solver keeps running into, not a bound an
    early, rough Newton step crossed once. It switches on the line search's
    ``print_bound_enforce`` for the duration and records the warnings of the solve
    (``warnings.catch_warnings``); those that option issues (and the line search's "stalled"
    notes) it reads, every other warning is shown as usual when the block ends.

    The line searches are told apart by the ``searches`` counter and ``on_search`` observers of
    :class:`~cdadt.adapter.solve.linesearch.BacktrackOnAnalysisError`; with another line
    search, every variable pushed at any time counts.
    """

    PERSISTENCE = 3
    """In how many of the last line searches a variable must have been pushed."""

    def __init__(self, problem: om.Problem) -> None:
        self._linesearch = getattr(problem.model.nonlinear_solver, "linesearch", None)
        self.pushed: set[tuple[str, str]] = set()

    def __enter__(self) -> BoundWatch:
        self._start = getattr(self._linesearch, "searches", None)
        self._marks: list[tuple[int, int]] = []  # (line search number, warnings recorded before it)
        if self._linesearch is not None:
            self._previous = self._linesearch.options["print_bound_enforce"]
            self._linesearch.options["print_bound_enforce"] = True
        self._observers = getattr(self._linesearch, "on_search", None)
        if self._observers is not None:
            self._observers.append(self._mark)
        self._catcher = warnings.catch_warnings(record=True)
        self._log = self._catcher.__enter__()
        warnings.simplefilter("always", SolverWarning)
        return self

    def _mark(self, search: int) -> None:
        self._marks.append((search, len(self._log)))

    def __exit__(self, *exc: object) -> None:
        self._catcher.__exit__(*exc)
        if self._observers is not None:
            self._observers.remove(self._mark)
        if self._linesearch is not None:
            self._linesearch.options["print_bound_enforce"] = self._previous
        by_search: dict[int, set[tuple[str, str]]] = {}
        for index, caught in enumerate(self._log):
            text, category = str(caught.message), caught.category
            match = BOUND_WARNING.match(text) if issubclass(category, SolverWarning) else None
            if match:
                by_search.setdefault(self._search_at(index), set()).add((match["name"], match["side"]))
            elif not (issubclass(category, SolverWarning) and "stalled" in text):
                warnings.showwarning(
                    caught.message, caught.category, caught.filename, caught.lineno, caught.file, caught.line
                )
        if self._start is None:
            self.pushed = set().union(*by_search.values())
            return
        last = self._linesearch.searches
        recent = range(max(self._start + 1, last - self.PERSISTENCE + 1), last + 1)
        if len(recent) == self.PERSISTENCE:
            self.pushed = set.intersection(*(by_search.get(search, set()) for search in recent))

    def _search_at(self, index: int) -> int:
        """Return the line search the ``index``-th recorded warning was issued in."""
        search = self._start or 0
        for number, position in self._marks:
            if position > index:
                break
            search = number
        return search
