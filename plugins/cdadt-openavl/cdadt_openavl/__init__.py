# SPDX-License-Identifier: GPL-3.0-or-later
"""cdadt-openavl: AVL vortex-lattice loads (model ``vortex_lattice``), differentiable in the planform.

The engine layer (numpy and optvl only) is :mod:`cdadt_openavl.lattice`; the loads model is
:class:`cdadt_openavl.loads.OpenAVLLoads`.
"""

from cdadt_openavl.loads import LatticeWorkspace, OpenAVLLoads

__all__ = ["LatticeWorkspace", "OpenAVLLoads"]
