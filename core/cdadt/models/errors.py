"""The one exception a loads model raises when it cannot answer."""


class LoadsError(Exception):
    """Raised when an aerodynamic loads model cannot produce what it was asked for."""
