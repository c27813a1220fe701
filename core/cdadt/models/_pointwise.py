"""The shape shared by flight conditions and coefficients: named, equal-length, read-only arrays."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from cdadt.models.validation import broadcast_lengths


class Pointwise:
    """Named 1-D float arrays, one value per flight point, broadcast to one length and frozen."""

    NAMES: ClassVar[tuple[str, ...]] = ()

    __slots__ = ("_values",)

    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        self._values = broadcast_lengths(type(self).__name__, arrays)
        for array in self._values.values():
            array.flags.writeable = False

    def __len__(self) -> int:
        return len(self._values[self.NAMES[0]])

    def __repr__(self) -> str:
        shown = ", ".join(f"{name}={self._values[name]!r}" for name in self.NAMES)
        return f"{type(self).__name__}({shown})"

    def as_dict(self) -> dict[str, np.ndarray]:
        """Return the components keyed by :attr:`NAMES`."""
        return dict(self._values)
