"""A bounded store of solved geometries for a model's workspace, that keeps what was costly.

A lattice model's workspace (see :meth:`~cdadt.models.AerodynamicLoads.new_workspace`) keeps
each geometry it has solved, so that the many evaluations of a study at one wing cost a lookup.
Two kinds of request reach it: values with derivatives, at the points a solver or an optimizer
linearizes at, and values alone, many more of them, at the wings a finite difference or a line
search only visits. One least-recently-used store for both would let a burst of values-only
wings (a gradient check perturbing every wing number, a line search) push out the design
points whose derivatives cost several times more to solve. :class:`SolvedStore` keeps the two
kinds apart, each bounded: an entry with derivatives also answers a values request, and
replaces a values-only entry of the same key when it is solved.

Examples
--------
>>> from cdadt.models.store import SolvedStore
>>> store = SolvedStore(kept=2)
>>> store.put("wing A", "values of A", derivatives=False)
>>> store.get("wing A", derivatives=True) is None  # values alone do not answer for derivatives
True
>>> store.put("wing A", "values and derivatives of A", derivatives=True)
>>> store.get("wing A", derivatives=False)
'values and derivatives of A'
>>> len(store)
1
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable
from typing import Any

__all__ = ["SolvedStore"]


class SolvedStore:
    """Solved entries by key: up to ``kept`` with derivatives and, apart, ``kept`` values-only ones.

    Parameters
    ----------
    kept : int
        How many entries of each kind are kept; the least recently used goes first.

    Raises
    ------
    ValueError
        If ``kept`` is not a positive integer.
    """

    def __init__(self, kept: int) -> None:
        if isinstance(kept, bool) or not isinstance(kept, int) or kept < 1:
            raise ValueError(f"kept must be a positive integer, got {kept!r}")
        self._kept = kept
        self._with_derivatives: OrderedDict[Hashable, Any] = OrderedDict()
        self._values_only: OrderedDict[Hashable, Any] = OrderedDict()

    @property
    def kept(self) -> int:
        """How many entries of each kind are kept."""
        return self._kept

    def __len__(self) -> int:
        return len(self._with_derivatives) + len(self._values_only)

    def get(self, key: Hashable, derivatives: bool) -> Any:
        """Return the entry that answers ``key`` (with derivatives if asked), or None."""
        for entries in (self._with_derivatives,) if derivatives else (self._with_derivatives, self._values_only):
            entry = entries.get(key)
            if entry is not None:
                entries.move_to_end(key)
                return entry
        return None

    def put(self, key: Hashable, entry: Any, derivatives: bool) -> None:
        """Store ``entry`` for ``key``; ``derivatives`` says whether it holds them."""
        entries = self._with_derivatives if derivatives else self._values_only
        if derivatives:
            self._values_only.pop(key, None)  # answered by the richer entry from now on
        entries[key] = entry
        entries.move_to_end(key)
        while len(entries) > self._kept:
            entries.popitem(last=False)

    def clear(self) -> None:
        """Drop every entry."""
        self._with_derivatives.clear()
        self._values_only.clear()
