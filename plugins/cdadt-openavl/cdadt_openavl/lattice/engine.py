# SPDX-License-Identifier: GPL-3.0-or-later
"""The engine: reusable optvl solvers (optvl's loading: :mod:`.loading`; one request's context: :mod:`.session`).

:class:`LatticeEngine` owns one ``OVLSolver`` per lattice density and turns a
:class:`~cdadt_openavl.lattice.inputs.HalfWing` into a
:class:`~cdadt_openavl.lattice.polar.Polar`, with optvl's adjoint derivatives on request.
"""

from __future__ import annotations

import os
import threading
import weakref
from collections import OrderedDict
from typing import Any

import numpy as np

from .._capture import FdCapture, gfortran_flushers
from .adjoint import sensitivities
from .errors import LatticeError, LatticeInputError
from .inputs import (
    _SECTION_KEYS,
    DEFAULT_ALPHAS_DEG,
    DEFAULT_NCHORD,
    DEFAULT_NSPAN,
    INPUT_NAMES,
    OPTVL_NSMAX,
    OPTVL_NVMAX,
    HalfWing,
    check_alpha,
    check_density,
    check_mach,
)
from .loading import (
    LIBS_LINK,
    cleanup,
    load_solver_class,
    remove_own_link,
    remove_stale_link,
    temp_dir_off_sys_path,
)
from .moment import MOMENT_TERMS, moment_term_partials, moment_terms
from .polar import Polar, _fit, _polar_partials, _split_partials
from .session import Session

__all__ = ["LatticeEngine"]

# Residual tolerance for the coefficients that must vanish in symmetric flight.
_SYMMETRY_TOL = 1e-9

# Spacing: cosine chordwise (clusters at leading and trailing edge, standard for VLM).
# Cosine spanwise too, not -sine (tip only): a swept wing's root on the symmetry plane
# is a planform kink with a steep loading gradient. Measured on the B738 wing, e at 6x20
# is 0.04 % off the 20x100 value with cosine and 0.07 % with -sine (M = 0).
_CSPACE = 1.0
_SSPACE = 1.0

_SURFACE = "Wing"
_REF_KEYS = ("Sref", "Cref", "Bref", "XYZref")
_CG_KEYS = ("X cg", "Y cg", "Z cg")
_FUNCS = ("CLff", "CDff", "Cm")

_N_IN = sum(INPUT_NAMES.values())

# --------------------------------------------------------------------------- engine


class _Slot:
    """One OVLSolver and the state it was last set to."""

    __slots__ = ("mach", "solver", "wing_key")

    def __init__(self, solver: Any, wing_key: bytes, mach: float) -> None:
        self.solver = solver
        self.wing_key = wing_key
        self.mach = mach


class LatticeEngine:
    """Owner of reusable optvl solvers, one per lattice density ``(nchord, nspan)``.

    An ``OVLSolver`` never frees its memory (~3 MB at 6x20, ~37 MB at 12x40 after an
    adjoint), so a solver is created once per density and updated in place for every
    new geometry and Mach number. The caller owns the engine; there is no module-level
    state.

    Not thread-safe: optvl holds the GIL, shares Fortran state per solver, and the
    output capture redirects process-wide file descriptors. Concurrent calls on one
    engine raise :class:`LatticeError`; do not use two engines from two threads.

    Parameters
    ----------
    alphas_deg : sequence of 3 floats, optional
        Angles of attack [deg] of the three samples behind every polar.
    cache_size : int, optional
        Number of recent polars remembered per engine (0 disables). Repeated calls with
        identical inputs, as OpenMDAO makes, then cost a dictionary lookup.
    """

    def __init__(self, alphas_deg: tuple[float, ...] = DEFAULT_ALPHAS_DEG, cache_size: int = 64) -> None:
        alphas = tuple(check_alpha(a) for a in alphas_deg)
        if len(alphas) != 3 or len(set(alphas)) != 3:
            raise LatticeInputError(f"alphas_deg must be 3 distinct angles, got {alphas_deg!r}")
        if isinstance(cache_size, bool) or not isinstance(cache_size, int) or cache_size < 0:
            raise LatticeInputError(f"cache_size must be an integer >= 0, got {cache_size!r}")
        self._alphas = alphas
        self._cache_size = cache_size
        self._cache: OrderedDict[tuple, Polar] = OrderedDict()
        self._slots: dict[tuple[int, int], _Slot] = {}
        self._solver_cls: type | None = None
        self._busy = threading.Lock()
        self._capture = FdCapture()
        self._tmp_dirs: list[str] = []
        self._closed = False
        self._finalizer = weakref.finalize(self, cleanup, self._tmp_dirs, self._capture)

    # ----------------------------------------------------------------- public API

    @property
    def alphas_deg(self) -> tuple[float, ...]:
        """Angles of attack [deg] of the three samples."""
        return self._alphas

    @property
    def densities(self) -> tuple[tuple[int, int], ...]:
        """Lattice densities ``(nchord, nspan)`` that currently own a solver."""
        return tuple(self._slots)

    def solve(self, wing: HalfWing, mach: float, nchord: int = DEFAULT_NCHORD, nspan: int = DEFAULT_NSPAN) -> Polar:
        """Polar values only (three lattice solves, no adjoint).

        Parameters
        ----------
        wing : HalfWing
            Geometry and reference data.
        mach : float
            Freestream Mach number, ``0 <= mach <= MACH_MAX``.
        nchord, nspan : int
            Chordwise and spanwise vortex counts of the half wing.

        Returns
        -------
        Polar
            With ``partials = None``.

        Raises
        ------
        LatticeInputError
            Invalid inputs (before any Fortran call).
        LatticeError
            optvl printed a failure message or returned non-finite / asymmetric results.
        """
        return self._polar(wing, mach, nchord, nspan, derivatives=0)

    def solve_with_derivatives(
        self,
        wing: HalfWing,
        mach: float,
        nchord: int = DEFAULT_NCHORD,
        nspan: int = DEFAULT_NSPAN,
        moments: bool = True,
    ) -> Polar:
        """Polar values and their exact partials (optvl adjoint at each sample).

        Adjoint solves for CLff, CDff and (with ``moments``) Cm at each angle with non-zero
        circulation (two with the default angles), and the near-field CL at the largest angle,
        chained analytically through the fits.
        Parameters, return and exceptions as :meth:`solve`, with :attr:`Polar.partials`
        filled, including the Mach derivative. ``moments=False`` differentiates the drag
        terms (CDmin, k, CLminD) only: the adjoint's cost is linear in the number of
        functions, so a caller that differentiates drag alone saves a third.
        """
        return self._polar(wing, mach, nchord, nspan, derivatives=2 if moments else 1)

    def evaluate(
        self,
        wing: HalfWing,
        mach: float,
        alpha_deg: float,
        nchord: int = DEFAULT_NCHORD,
        nspan: int = DEFAULT_NSPAN,
    ) -> dict[str, float]:
        """Raw lattice coefficients at one angle of attack (for checks and diagnostics).

        Returns
        -------
        dict
            Keys ``CL CD CY Cl Cm Cn`` (near field, body-axis moments about ``XYZref``)
            and ``CLff CDff CYff`` (Trefftz plane).
        """
        alpha = check_alpha(alpha_deg)
        with self._session(wing, mach, nchord, nspan) as slot:
            forces = self._run(slot, alpha)
        keys = ("CL", "CD", "CY", "Cl", "Cm", "Cn", "CLff", "CDff", "CYff")
        return {key: float(forces[key]) for key in keys}

    def close(self) -> None:
        """Drop the solvers and remove optvl's temporary files now (else at exit).

        The Fortran memory itself cannot be returned to the OS.
        """
        self._closed = True
        self._slots.clear()
        self._cache.clear()
        self._finalizer()

    # ----------------------------------------------------------------- internals

    def _polar(self, wing: HalfWing, mach: float, nchord: int, nspan: int, derivatives: int) -> Polar:
        """Solve (or recall) one polar; ``derivatives`` 0 none, 1 drag terms, 2 drag and moment."""
        if not isinstance(wing, HalfWing):
            raise LatticeInputError(f"wing must be a HalfWing, got {type(wing).__name__}")
        mach = check_mach(mach)
        nchord, nspan = check_density(nchord, nspan)
        key = (wing._key, mach, nchord, nspan)
        for level in range(2, derivatives - 1, -1):  # a richer cached result serves a poorer request
            hit = self._cache.get((*key, level))
            if hit is not None:
                self._cache.move_to_end((*key, level))
                return hit
        funcs = _FUNCS if derivatives == 2 else _FUNCS[:2]
        # The near-field moment polar reads the near-field lift at the largest angle only.
        lift_sample = max(range(len(self._alphas)), key=lambda i: abs(self._alphas[i]))

        n = len(self._alphas)
        cl, cd, cm, cl_near = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        grads = {f: np.zeros((n, _N_IN)) for f in (*_FUNCS, "CL")}
        with self._session(wing, mach, nchord, nspan) as slot:
            for i, alpha in enumerate(self._alphas):
                if alpha == 0.0:
                    # Sections are flat plates at zero incidence and no input twists them, so the
                    # freestream lies in every panel: circulation, every coefficient and every
                    # gradient vanish for every geometry and Mach. Saves a solve and its adjoints.
                    cl[i] = cd[i] = cm[i] = cl_near[i] = 0.0
                    continue
                forces = self._run(slot, alpha)
                cl[i], cd[i], cm[i], cl_near[i] = forces["CLff"], forces["CDff"], forces["Cm"], forces["CL"]
                if derivatives:
                    asked = (*funcs, "CL") if derivatives == 2 and i == lift_sample else funcs
                    sens = sensitivities(slot.solver, asked)
                    for func in asked:
                        grads[func][i] = self._flatten(sens[func])
            # An adjoint call with iysym=1 leaves the solver's CL reading half until the next
            # solve; every read here (_run) solves first, so no re-solve is needed.
            if derivatives:
                for func in (*funcs, "CL") if derivatives == 2 else funcs:
                    self._require_finite(slot, f"d{func}", grads[func])

        coef, vinv, mline, amat, ninv = _fit(cl, cd, cm)
        a, b, c = coef
        near = moment_terms(self._alphas, cl_near, cl, cm)
        partials = None
        if derivatives:
            jac = _polar_partials(cl, coef, vinv, mline, amat, ninv, cm, grads["CLff"], grads["CDff"], grads["Cm"])
            if derivatives == 2:
                jac = np.vstack([jac, moment_term_partials(self._alphas, grads["CL"], grads["CLff"], grads["Cm"])])
            partials = _split_partials(jac if derivatives == 2 else jac[:3])
        for arr in (cl, cd, cm, cl_near):
            arr.setflags(write=False)
        polar = Polar(
            mach=mach,
            CDmin=float(a - b * b / (4.0 * c)),
            k=float(c),
            CLminD=float(-b / (2.0 * c)),
            Cm0=float(mline[0]),
            dCm_dCL=float(mline[1]),
            **{name: float(value) for name, value in zip(MOMENT_TERMS, near, strict=True)},
            alphas_deg=self._alphas,
            CL=cl,
            CD=cd,
            Cm=cm,
            CL_near=cl_near,
            nchord=nchord,
            nspan=nspan,
            partials=partials,
        )
        if self._cache_size:
            self._cache[(*key, derivatives)] = polar
            while len(self._cache) > self._cache_size:
                self._cache.popitem(last=False)
        return polar

    @staticmethod
    def _flatten(sens: dict[str, Any]) -> np.ndarray:
        geom = sens[_SURFACE]
        parts = [np.asarray(geom[k], dtype=float).reshape(-1) for k in _SECTION_KEYS]
        parts += [np.asarray(sens[k], dtype=float).reshape(-1) for k in _REF_KEYS[:3]]
        # optvl's XYZref seed is always 0; the moment reference acts through "X/Y/Z cg".
        parts.append(np.array([float(sens[k]) for k in _CG_KEYS]))
        parts.append(np.asarray(sens["Mach"], dtype=float).reshape(-1))
        return np.concatenate(parts)

    def _session(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> Session:
        if self._closed:
            raise LatticeError("LatticeEngine is closed")
        if not isinstance(wing, HalfWing):
            raise LatticeInputError(f"wing must be a HalfWing, got {type(wing).__name__}")
        return Session(self, wing, check_mach(mach), *check_density(nchord, nspan))

    def _slot_for(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> _Slot:
        """Solver for this density, set to ``wing`` and ``mach`` (inside the capture)."""
        slot = self._slots.get((nchord, nspan))
        if slot is None:
            solver = self._new_solver(wing, mach, nchord, nspan)
            slot = self._slots[(nchord, nspan)] = _Slot(solver, wing._key, mach)
            return slot
        solver = slot.solver
        if slot.wing_key != wing._key:
            slot.wing_key = b""  # mark unknown until the update completes
            solver.set_surface_params({_SURFACE: {k: getattr(wing, k).copy() for k in _SECTION_KEYS}})
            solver.set_reference_data({k: np.array(getattr(wing, k), dtype=float) for k in _REF_KEYS})
            # AVL's run case takes the moment reference from the "X/Y/Z cg" parameters
            # (copied from XYZref only at load time): XYZref alone does not move it.
            for name, value in zip(_CG_KEYS, wing.XYZref, strict=True):
                solver.set_parameter(name, float(value))
            slot.wing_key = wing._key
        if slot.mach != mach:
            slot.mach = float("nan")
            solver.set_parameter("Mach", mach)
            slot.mach = mach
        return slot

    def _new_solver(self, wing: HalfWing, mach: float, nchord: int, nspan: int) -> Any:
        if self._solver_cls is None:
            self._solver_cls = load_solver_class()
        config = {
            "title": "cdadt half wing",
            "mach": mach,
            "iysym": 1,
            "izsym": 0,
            "zsym": 0.0,
            "Sref": wing.Sref,
            "Cref": wing.Cref,
            "Bref": wing.Bref,
            "XYZref": wing.XYZref.copy(),
            "surfaces": {
                _SURFACE: {
                    "num_sections": 2,
                    "nchordwise": nchord,
                    "cspace": _CSPACE,
                    "nspan": nspan,
                    "sspace": _SSPACE,
                    # without it optvl builds 0 strips and LAPACK ends the process
                    "use surface spacing": True,
                    **{k: getattr(wing, k).copy() for k in _SECTION_KEYS},
                }
            },
        }
        link_existed = os.path.lexists(LIBS_LINK)
        try:
            with temp_dir_off_sys_path():
                try:
                    solver = self._solver_cls(input_dict=config)
                except (ImportError, FileExistsError):
                    # Another process removed the shared libgfortran link between MExt's check
                    # and its dlopen, or created it between MExt's check and its symlink call;
                    # a second attempt finds the link in a settled state.
                    remove_stale_link(LIBS_LINK)
                    link_existed = os.path.lexists(LIBS_LINK)
                    solver = self._solver_cls(input_dict=config)
        except (ImportError, OSError, ValueError, TypeError, KeyError) as exc:
            raise LatticeError(f"could not build the optvl solver: {exc}") from exc
        finally:
            if not link_existed:
                remove_own_link(LIBS_LINK)
        # A new library copy may have brought its own libgfortran: refresh the flushers.
        self._capture.flushers = gfortran_flushers()
        lib_file = getattr(solver.avl, "__file__", None)
        if lib_file:
            self._tmp_dirs.append(os.path.dirname(lib_file))
        if solver.NVMAX < OPTVL_NVMAX or solver.NSMAX < OPTVL_NSMAX:
            raise LatticeError(f"optvl limits changed (NVMAX={solver.NVMAX}, NSMAX={solver.NSMAX})")
        return solver

    def _run(self, slot: _Slot, alpha: float) -> dict[str, float]:
        solver = slot.solver
        solver.set_variable("alpha", alpha)
        solver.execute_run()
        forces = solver.get_total_forces()
        values = np.array([forces[k] for k in ("CL", "CD", "Cm", "CLff", "CDff")], dtype=float)
        self._require_finite(slot, f"coefficients at alpha = {alpha} deg", values)
        side = max(abs(float(forces[k])) for k in ("CY", "Cl", "Cn", "CYff"))
        if side > _SYMMETRY_TOL:
            raise LatticeError(f"asymmetric result in symmetric flight (max |CY, Cl, Cn, CYff| = {side:.3g})")
        return forces

    def _require_finite(self, slot: _Slot, what: str, values: np.ndarray) -> None:
        if not np.all(np.isfinite(values)):
            # optvl stays NaN after a NaN solve; retire the solver (its memory is lost).
            self._slots = {d: s for d, s in self._slots.items() if s is not slot}
            raise LatticeError(f"optvl returned non-finite {what}")
