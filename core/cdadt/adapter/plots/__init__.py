"""Figures of results: a mission profile, an optimization, a sweep (matplotlib, no OpenMDAO)."""
