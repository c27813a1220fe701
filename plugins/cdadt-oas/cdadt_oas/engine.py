"""OpenAeroStruct's aerodynamic analysis of one half-wing mesh, as a reusable nested problem.

:class:`AeroSolver` is one ``openmdao.api.Problem`` holding OpenAeroStruct's public
:class:`~openaerostruct.aerodynamics.aero_groups.AeroPoint` (aero only: no structure), set up
once for one mesh size and then solved again and again with new mesh coordinates, angle of
attack and Mach number. Its derivatives are OpenAeroStruct's own analytic partials, assembled by
``compute_totals`` (reverse mode: two outputs, CL and CD, against every mesh coordinate; with
moments a third, the pitching-moment coefficient about the moment reference, against the mesh
and that point). The moment is read from OpenAeroStruct's ``CM``, not its dimensional ``M``:
in OpenAeroStruct 2.12 ``MomentCoefficient.compute_partials`` adds the partials of ``M`` to the
previous linearization's instead of replacing them, so they are right only the first time.

:class:`AeroEngine` keeps one solver per mesh size and analysis kind; it is what a workspace
owns. Nothing here is module-level state.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["AeroEngine", "AeroSolver", "EngineError", "SampleSolution", "WaveSolver"]

# The coefficients do not depend on speed or density (OpenAeroStruct normalises its forces by
# the q it computes from them), so any positive pair serves.
_SPEED = 100.0
_DENSITY = 1.0

_SURFACE = "wing"
_MESH = "mesh"
_CL = "aero.CL"
_CD = "aero.CD"
_MOMENT = "aero.CM"  # OpenAeroStruct's moment coefficients about ``cg``: roll, pitch, yaw
_PITCH = "pitch.moment"
_REFERENCE = "cg"


class EngineError(Exception):
    """OpenAeroStruct returned something the model cannot use (a non-finite coefficient)."""


@dataclass(frozen=True)
class SampleSolution:
    """Lift and drag of one mesh at several angles of attack and one Mach number.

    Attributes
    ----------
    CL, CD : numpy.ndarray, shape (n,)
        OpenAeroStruct's wing coefficients (near-field forces) at each angle.
    dCL_dmesh, dCD_dmesh : numpy.ndarray or None
        Shape ``(n, mesh.size)``: their derivatives with respect to the flattened mesh, or
        ``None`` when solved for values only.
    CM : numpy.ndarray or None
        Shape ``(n,)``: OpenAeroStruct's pitching-moment coefficient of the whole wing about the
        moment reference, positive nose-up, made dimensionless by its own estimate of the mean
        aerodynamic chord (:func:`cdadt_oas.mesh.moment_reference` states it).
    dCM_dmesh, dCM_dreference : numpy.ndarray or None
        Shapes ``(n, mesh.size)`` and ``(n, 3)``: its derivatives, when solved with moments.
    """

    CL: np.ndarray
    CD: np.ndarray
    dCL_dmesh: np.ndarray | None = None
    dCD_dmesh: np.ndarray | None = None
    CM: np.ndarray | None = None
    dCM_dmesh: np.ndarray | None = None
    dCM_dreference: np.ndarray | None = None


def _surface(mesh: np.ndarray) -> dict:
    """Return the OpenAeroStruct surface: a symmetric, untwisted, inviscid lifting surface."""
    return {
        "name": _SURFACE,
        "mesh": mesh,  # its shape sizes the problem; its values are set on every solve
        "symmetry": True,
        "S_ref_type": "projected",
        "CL0": 0.0,
        "CD0": 0.0,
        "k_lam": 0.05,
        "t_over_c": np.array([0.12]),
        "c_max_t": 0.37,
        "with_viscous": False,
        "with_wave": False,
    }


def _pitch_component() -> object:
    """Return the component picking the pitch entry; made here, where OpenMDAO is imported lazily."""
    import openmdao.api as om

    class PitchingMoment(om.ExplicitComponent):
        """The pitch entry of OpenAeroStruct's moment coefficients, so that its adjoint is one solve, not three."""

        def setup(self) -> None:
            """Declare the moment vector in, its pitch entry out, and the one constant partial."""
            self.add_input("CM", np.zeros(3))
            self.add_output("moment", 0.0)
            self.declare_partials("moment", "CM", rows=[0], cols=[1], val=1.0)

        def compute(self, inputs: object, outputs: object) -> None:
            """Copy the pitch entry."""
            outputs["moment"] = inputs["CM"][1]

    return PitchingMoment()


class AeroSolver:
    """One nested OpenAeroStruct problem for meshes of one size.

    Parameters
    ----------
    shape : tuple of int
        ``(chordwise + 1, spanwise + 1, 3)``: the mesh this problem solves.
    compressible : bool
        Use OpenAeroStruct's Prandtl-Glauert transformation (``AeroPoint(compressible=True)``)
        or its incompressible lattice, in which the Mach number plays no part.
    """

    def __init__(self, shape: tuple[int, int, int], compressible: bool) -> None:
        import openmdao.api as om
        from openaerostruct.aerodynamics.aero_groups import AeroPoint
        from openmdao.utils.mpi import MPI

        self.shape = shape
        self.compressible = compressible
        placeholder = np.zeros(shape)
        placeholder[:, :, 0] = np.linspace(0.0, 1.0, shape[0])[:, None]
        placeholder[:, :, 1] = np.linspace(-1.0, 0.0, shape[1])[None, :]
        # The nested problem is this process's alone, even when the outer one runs under MPI.
        problem = om.Problem(comm=MPI.COMM_SELF if MPI else None, reports=False)
        inputs = problem.model.add_subsystem("inputs", om.IndepVarComp(), promotes=["*"])
        inputs.add_output(_MESH, placeholder, units="m")
        inputs.add_output("alpha", 0.0, units="deg")
        inputs.add_output("Mach_number", 0.0)
        inputs.add_output("v", _SPEED, units="m/s")
        inputs.add_output("rho", _DENSITY, units="kg/m**3")
        inputs.add_output("re", 1.0e6, units="1/m")
        inputs.add_output("cg", np.zeros(3), units="m")
        problem.model.add_subsystem(
            "aero",
            AeroPoint(surfaces=[_surface(placeholder)], compressible=compressible),
            promotes_inputs=["alpha", "Mach_number", "v", "rho", "re", "cg"],
        )
        problem.model.add_subsystem("pitch", _pitch_component())
        problem.model.connect(_MOMENT, "pitch.CM")
        # The mesh is the analysis's input twice: its geometry and the lattice it solves on.
        problem.model.connect(_MESH, [f"aero.{_SURFACE}.def_mesh", f"aero.aero_states.{_SURFACE}_def_mesh"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # OpenMDAO's notices about unused promoted defaults
            problem.setup(mode="rev", check=False)
            problem.final_setup()
        self._problem = problem

    def solve(
        self,
        mesh: np.ndarray,
        mach: float,
        alphas_deg: tuple[float, ...],
        derivatives: bool,
        reference: np.ndarray | None = None,
        moments: bool = False,
    ) -> SampleSolution:
        """Return CL, CD and CM of ``mesh`` at each angle (and derivatives if asked).

        ``reference`` is the moment reference point (default the origin, the root's leading
        edge); ``moments`` (with ``derivatives``) also differentiates the moment, one adjoint
        more per angle. CL and CD and their derivatives do not depend on either.

        Raises
        ------
        EngineError
            If OpenAeroStruct returns a non-finite coefficient or derivative.
        """
        problem = self._problem
        moments = moments and derivatives
        problem.set_val(_MESH, mesh, units="m")
        problem.set_val("Mach_number", mach)
        problem.set_val(_REFERENCE, np.zeros(3) if reference is None else reference, units="m")
        count = len(alphas_deg)
        cl, cd, moment = np.empty(count), np.empty(count), np.empty(count)
        dcl = np.empty((count, mesh.size)) if derivatives else None
        dcd = np.empty((count, mesh.size)) if derivatives else None
        dmoment = np.empty((count, mesh.size)) if moments else None
        dreference = np.empty((count, 3)) if moments else None
        outputs = [_CL, _CD, _PITCH] if moments else [_CL, _CD]
        inputs = [_MESH, _REFERENCE] if moments else [_MESH]
        for i, alpha in enumerate(alphas_deg):
            problem.set_val("alpha", alpha, units="deg")
            problem.run_model()
            cl[i] = problem.get_val(_CL).item()
            cd[i] = problem.get_val(_CD).item()
            moment[i] = problem.get_val(_PITCH).item()
            if derivatives:
                totals = problem.compute_totals(of=outputs, wrt=inputs, return_format="flat_dict")
                dcl[i] = np.ravel(totals[_CL, _MESH])
                dcd[i] = np.ravel(totals[_CD, _MESH])
                if moments:
                    dmoment[i] = np.ravel(totals[_PITCH, _MESH])
                    dreference[i] = np.ravel(totals[_PITCH, _REFERENCE])
        for name, values in (
            ("CL", cl),
            ("CD", cd),
            ("CM", moment),
            ("dCL/dmesh", dcl),
            ("dCD/dmesh", dcd),
            ("dCM/dmesh", dmoment),
            ("dCM/dreference", dreference),
        ):
            if values is not None and not np.all(np.isfinite(values)):
                raise EngineError(f"OpenAeroStruct returned a non-finite {name} at Mach {mach:g}")
        return SampleSolution(cl, cd, dcl, dcd, moment, dmoment, dreference)


class WaveSolver:
    """OpenAeroStruct's wave drag of one mesh size, at one flight point at a time.

    A nested problem of OpenAeroStruct's ``VLMGeometry`` (the panel widths, chords and swept
    lengths of the mesh) and ``WaveDrag`` (Korn's equation: ``2 x 20 (M - Mcrit)^4`` above the
    critical Mach number, which falls with the wing's CL, its thickness and its sweep), with
    ``with_wave`` on. It depends on the flight CL and Mach of each point, so it is evaluated per
    point rather than fitted per geometry.
    """

    def __init__(self, shape: tuple[int, int, int]) -> None:
        import openmdao.api as om
        from openaerostruct.aerodynamics.geometry import VLMGeometry
        from openaerostruct.aerodynamics.wave_drag import WaveDrag
        from openmdao.utils.mpi import MPI

        placeholder = np.zeros(shape)
        placeholder[:, :, 0] = np.linspace(0.0, 1.0, shape[0])[:, None]
        placeholder[:, :, 1] = np.linspace(-1.0, 0.0, shape[1])[None, :]
        surface = {**_surface(placeholder), "with_wave": True}
        problem = om.Problem(comm=MPI.COMM_SELF if MPI else None, reports=False)
        inputs = problem.model.add_subsystem("inputs", om.IndepVarComp(), promotes=["*"])
        inputs.add_output(_MESH, placeholder, units="m")
        inputs.add_output("Mach_number", 0.0)
        inputs.add_output("CL", 0.0)
        inputs.add_output("t_over_c", np.full(shape[1] - 1, 0.12))
        problem.model.add_subsystem("geometry", VLMGeometry(surface=surface))
        problem.model.add_subsystem(
            "wave", WaveDrag(surface=surface), promotes_inputs=["Mach_number", "CL", "t_over_c"]
        )
        problem.model.connect(_MESH, "geometry.def_mesh")
        for name in ("widths", "lengths_spanwise", "chords"):
            problem.model.connect(f"geometry.{name}", f"wave.{name}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            problem.setup(mode="rev", check=False)
            problem.final_setup()
        self._problem = problem

    def solve(
        self, mesh: np.ndarray, thickness: float, mach: np.ndarray, cl: np.ndarray, derivatives: bool
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None, np.ndarray | None]:
        """Return CDw at every point and, if asked, its derivatives in CL, Mach and the flattened mesh."""
        problem = self._problem
        problem.set_val(_MESH, mesh, units="m")
        problem.set_val("t_over_c", np.full(mesh.shape[1] - 1, thickness))
        points = len(mach)
        cdw = np.empty(points)
        d_cl = np.empty(points) if derivatives else None
        d_mach = np.empty(points) if derivatives else None
        d_mesh = np.empty((points, mesh.size)) if derivatives else None
        for i in range(points):
            problem.set_val("Mach_number", mach[i])
            problem.set_val("CL", cl[i])
            problem.run_model()
            cdw[i] = problem.get_val("wave.CDw").item()
            if derivatives:
                totals = problem.compute_totals(
                    of=["wave.CDw"], wrt=["CL", "Mach_number", _MESH], return_format="flat_dict"
                )
                d_cl[i] = totals["wave.CDw", "CL"].item()
                d_mach[i] = totals["wave.CDw", "Mach_number"].item()
                d_mesh[i] = np.ravel(totals["wave.CDw", _MESH])
        for name, values in (("CDw", cdw), ("dCDw/dCL", d_cl), ("dCDw/dMach", d_mach), ("dCDw/dmesh", d_mesh)):
            if values is not None and not np.all(np.isfinite(values)):
                raise EngineError(f"OpenAeroStruct returned a non-finite {name}")
        return cdw, d_cl, d_mach, d_mesh


class AeroEngine:
    """The nested problems of one study: one :class:`AeroSolver` per mesh size and kind, built once."""

    def __init__(self) -> None:
        self._solvers: dict[tuple[tuple[int, int, int], bool], AeroSolver] = {}
        self._wave: dict[tuple[int, int, int], WaveSolver] = {}

    def wave_solver(self, shape: tuple[int, int, int]) -> WaveSolver:
        """Return the wave-drag problem for meshes of ``shape``, building it on first use."""
        solver = self._wave.get(tuple(shape))
        if solver is None:
            solver = self._wave[tuple(shape)] = WaveSolver(tuple(shape))
        return solver

    @property
    def sizes(self) -> tuple[tuple[int, int, bool], ...]:
        """``(chordwise, spanwise, compressible)`` of every problem built so far."""
        return tuple((shape[0] - 1, shape[1] - 1, compressible) for shape, compressible in self._solvers)

    def close(self) -> None:
        """Drop every nested problem (a later solve builds them again)."""
        self._solvers.clear()
        self._wave.clear()

    def solver(self, shape: tuple[int, int, int], compressible: bool) -> AeroSolver:
        """Return the problem for meshes of ``shape``, building it on first use."""
        key = (tuple(shape), bool(compressible))
        solver = self._solvers.get(key)
        if solver is None:
            solver = self._solvers[key] = AeroSolver(key[0], key[1])
        return solver
