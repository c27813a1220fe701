"""The one error a case raises: :class:`CaseError`, naming the dotted key and what is allowed."""

from __future__ import annotations

__all__ = ["CaseError"]


class CaseError(ValueError):
    """Raised when a case file is unreadable or a key in it is unknown, mistyped or out of range."""
