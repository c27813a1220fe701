"""cdadt-oas: OpenAeroStruct's vortex lattice as a cdadt loads model (``openaerostruct``).

The mesh is :mod:`cdadt_oas.mesh`, the nested OpenAeroStruct problems :mod:`cdadt_oas.engine`,
the polar fits and the Mach spline :mod:`cdadt_oas.polar`, the study's store of solved planforms
:mod:`cdadt_oas.workspace`; the loads model is :class:`cdadt_oas.loads.OpenAeroStructLoads`.
"""

from cdadt_oas.loads import OASWorkspace, OpenAeroStructLoads

__all__ = ["OASWorkspace", "OpenAeroStructLoads"]
