"""cdadt-polar: the parabolic drag polar, registered as the ``parabolic_polar`` loads model."""

from cdadt_polar.polar import PolarLoads

__all__ = ["PolarLoads"]
