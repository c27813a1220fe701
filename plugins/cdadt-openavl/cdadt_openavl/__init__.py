# SPDX-License-Identifier: GPL-3.0-or-later
"""cdadt plugin: vortex-lattice loads via optvl (engine layer in :mod:`cdadt_openavl.lattice`)."""
