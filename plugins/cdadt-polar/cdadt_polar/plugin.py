"""Entry point of cdadt-polar: contributes :class:`~cdadt_polar.polar.PolarLoads`."""

from cdadt import hookimpl
from cdadt_polar.polar import PolarLoads


@hookimpl
def cdadt_models() -> list[type[PolarLoads]]:
    """Return the models this distribution provides."""
    return [PolarLoads]
