# SPDX-License-Identifier: GPL-3.0-or-later
"""The study-owned store of ``vortex_lattice``: the lattice engine and the planforms solved on it.

:func:`lattice_inputs` turns a planform into the half wing the engine solves; a
:class:`LatticeWorkspace` holds the engine (one reusable optvl solver per lattice density) and,
per planform, the polars at every Mach sample with their planform gradients
(:class:`SolvedPlanform`), and the interpolation weights of the Mach numbers last asked for.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from cdadt.models import TrapezoidalPlanform
from cdadt.models.forward import FORWARD, jacobian
from cdadt.models.store import SolvedStore
from cdadt_openavl import lattice
from cdadt_openavl.lattice import HalfWing, LatticeEngine, Polar
from cdadt_openavl.lattice.moment import MOMENT_TERMS

__all__ = ["DRAG_TERMS", "PLANFORM_NAMES", "LatticeWorkspace", "SolvedPlanform", "lattice_inputs"]

DRAG_TERMS = ("CDmin", "k", "CLminD")
"""The terms of the drag polar, differentiated for ``drag_gradients``."""

PLANFORM_NAMES = ("area", "AR", "sweep", "taper")
"""The planform numbers, in the order of the planform gradients' last axis."""

_POLAR_TERMS = (*DRAG_TERMS, *MOMENT_TERMS)
# Engine inputs in the order of lattice.INPUT_NAMES, less Mach (a flight-condition input).
_GEOMETRY_INPUTS = tuple(name for name in lattice.INPUT_NAMES if name != "mach")
_WEIGHTS_KEPT = 16  # Mach-weight sets recalled: a trim asks at one set of Mach numbers several times


def lattice_inputs(area: Any, aspect_ratio: Any, sweep: Any, taper: Any, arrays: Any = np) -> dict[str, Any]:
    """Return the half wing's engine inputs from the four planform numbers, in ``arrays``.

    The one place the planform becomes a lattice: evaluated with numpy for the solve and with
    :data:`cdadt.models.forward.FORWARD` for its Jacobian. Reference area, span and mean aerodynamic chord are the
    planform's own; the moment reference is the quarter point of the mean aerodynamic chord.
    """
    g = TrapezoidalPlanform.geometry(area, aspect_ratio, sweep, taper, arrays=arrays)
    zero = 0.0 * g["span"]
    return {
        "xles": arrays.stack([zero, g["tip_leading_edge"]]),
        "yles": arrays.stack([zero, g["semi_span"]]),
        "zles": arrays.stack([zero, zero]),
        "chords": arrays.stack([g["root_chord"], g["tip_chord"]]),
        "Sref": area + zero,
        "Cref": g["mean_aerodynamic_chord"],
        "Bref": g["span"],
        "XYZref": arrays.stack([g["mac_leading_edge"] + 0.25 * g["mean_aerodynamic_chord"], zero, zero]),
    }


def _chained(polars: Sequence[Polar], terms: Sequence[str], geometry: np.ndarray) -> np.ndarray:
    """Return ``[sample, term, planform]``: each polar's adjoint partials of ``terms`` times the geometry Jacobian."""
    partials = np.array(
        [
            [np.concatenate([np.ravel(polar.partials[term][name]) for name in _GEOMETRY_INPUTS]) for term in terms]
            for polar in polars
        ]
    )
    chained = partials @ geometry
    chained.setflags(write=False)
    return chained


def _planform_inputs(planform_vector: Any) -> dict[str, Any]:
    return lattice_inputs(*(planform_vector[i] for i in range(len(PLANFORM_NAMES))), arrays=FORWARD)


@dataclass(frozen=True)
class SolvedPlanform:
    """The polars of one planform at every Mach sample of one lattice density.

    Attributes
    ----------
    polars : tuple of Polar
        One per Mach sample, in the order of the samples.
    terms : Mapping[str, numpy.ndarray]
        Each polar coefficient (``CDmin``, ``k``, ``CLminD`` and the moment polar's
        :data:`~cdadt_openavl.lattice.moment.MOMENT_TERMS`) at every sample.
    planform_gradients : numpy.ndarray or None
        ``[sample, term, planform]``: d(CDmin, k, CLminD) / d(area, AR, sweep, taper) at each
        sample, the engine's adjoint partials chained through the geometry Jacobian. ``None``
        when solved for values only.
    moment_gradients : numpy.ndarray or None
        ``[sample, term, planform]``: the same for the moment polar's terms; ``None`` unless
        solved with moments.
    """

    polars: tuple[Polar, ...]
    terms: Mapping[str, np.ndarray]
    planform_gradients: np.ndarray | None
    moment_gradients: np.ndarray | None = None


class LatticeWorkspace:
    """The study-owned store of the vortex-lattice model.

    Holds one :class:`~cdadt_openavl.lattice.LatticeEngine` — one reusable optvl solver per
    lattice density, updated in place, and the solved polars keyed by geometry, Mach sample and
    density — and the planforms solved at all samples (a :class:`~cdadt.models.store.SolvedStore`:
    the last ``planforms`` solved with their planform gradients and, apart, the last
    ``planforms`` solved for values only), so that the many evaluations of a study at one
    geometry cost a lookup, and the wings a finite difference or a line search visits never push
    out the ones whose derivatives were solved. Create one per study with
    :meth:`OpenAVLLoads.new_workspace` and hand it to every build; one store handed to several
    studies or checks serves each wing it holds to all of them.
    """

    def __init__(self, cache_size: int = 256, planforms: int = 64) -> None:
        self.engine = LatticeEngine(cache_size=cache_size)
        self._planforms = SolvedStore(planforms)
        self._weights: OrderedDict[tuple[Any, ...], tuple[np.ndarray, np.ndarray]] = OrderedDict()

    def __len__(self) -> int:
        return len(self._planforms)

    def solved(
        self, planform: TrapezoidalPlanform, options: Mapping[str, Any], derivatives: bool, moments: bool = False
    ) -> SolvedPlanform:
        """Return (solving if needed) the planform's polars at every Mach sample of ``options``.

        ``moments`` (with ``derivatives``) also differentiates the moment polar, which costs
        three more adjoints per Mach sample than the drag's four.

        Raises
        ------
        LatticeError
            From the engine: an input it refuses, or a failed solve.
        """
        density = (options["chordwise_panels"], options["spanwise_panels"])
        key = (planform.key, density, tuple(options["mach_samples"]))
        moments = moments and derivatives
        hit = self._planforms.get(key, derivatives)
        if hit is not None and (hit.moment_gradients is not None or not moments):
            return hit
        wing = HalfWing(**lattice_inputs(*planform.key))
        if derivatives:
            polars = tuple(
                self.engine.solve_with_derivatives(wing, mach, *density, moments=moments)
                for mach in options["mach_samples"]
            )
        else:
            polars = tuple(self.engine.solve(wing, mach, *density) for mach in options["mach_samples"])
        gradients = moment_gradients = None
        if derivatives:
            inputs_jacobian = self.geometry_jacobian(planform)
            # Rows of the flattened engine inputs, in the order their partials are flattened.
            geometry = np.concatenate(
                [np.reshape(inputs_jacobian[name], (-1, len(PLANFORM_NAMES))) for name in _GEOMETRY_INPUTS]
            )
            gradients = _chained(polars, DRAG_TERMS, geometry)
            if moments:
                moment_gradients = _chained(polars, MOMENT_TERMS, geometry)
        terms = {term: np.array([getattr(polar, term) for polar in polars]) for term in _POLAR_TERMS}
        entry = SolvedPlanform(polars, MappingProxyType(terms), gradients, moment_gradients)
        self._planforms.put(key, entry, derivatives)
        return entry

    def mach_weights(self, samples: Sequence[float], mach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return :func:`~cdadt_openavl.lattice.mach_weights` of ``samples`` at ``mach``, recalled if asked before.

        A trimmed mission's trim asks the moment at one set of Mach numbers for every iterate;
        the weights, read-only, are the same arrays each time.
        """
        mach = np.asarray(mach, dtype=float)
        key = (tuple(samples), mach.shape, mach.tobytes())
        hit = self._weights.get(key)
        if hit is not None:
            self._weights.move_to_end(key)
            return hit
        weights, slopes = lattice.mach_weights(samples, mach)
        weights.setflags(write=False)
        slopes.setflags(write=False)
        self._weights[key] = (weights, slopes)
        if len(self._weights) > _WEIGHTS_KEPT:
            self._weights.popitem(last=False)
        return weights, slopes

    def geometry_jacobian(self, planform: TrapezoidalPlanform) -> dict[str, np.ndarray]:
        """Return d(engine input)/d(area, AR, sweep, taper), each of shape ``input.shape + (4,)``.

        Forward mode through the same statement the solve uses (:func:`lattice_inputs`), exact
        and far cheaper than the lattice solve beside it.
        """
        return jacobian(_planform_inputs, np.asarray(planform.key, dtype=np.float64))

    def close(self) -> None:
        """Release the solvers' temporary files now rather than at exit."""
        self._planforms.clear()
        self._weights.clear()
        self.engine.close()
