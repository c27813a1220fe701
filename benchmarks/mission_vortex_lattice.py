"""Time the B738 sizing mission with three drag sources, in one process.

    .venv/bin/python benchmarks/mission_vortex_lattice.py [--repeat 3] [--num-nodes 11]

Needs ``openaerostruct`` (for OpenConcept's ``VLMDragPolar``); see ``benchmarks/README.md``.

The three missions fly the same aircraft, the same parasite-drag buildup and the same staged
start; only the lift-dependent drag differs:

* ``PolarDrag`` - the reference, OpenConcept's own ``run_738_sizing_analysis``.
* ``VLMDragPolar`` - OpenConcept's surrogate over OpenAeroStruct's vortex lattice at its default
  2 x 6 mesh (as in ``openconcept/examples/B738_VLM_drag.py``, with its ``num_twist=3``). Here
  the wing's viscous and wave drag are switched off and the parasite buildup's CD0 is passed as
  ``CD_nonwing``, so that, as for the other two, the drag is that buildup plus induced drag. It
  trains on 216 lattice points in a ``multiprocessing`` pool whenever the mesh changes.
* ``vortex_lattice`` - cdadt's AVL lattice through :class:`cdadt.adapter.Study`, with a cold
  workspace: a fresh study, hence fresh solvers and no solved polars, every repetition.

One untimed mission of each comes first, so the first timed repetition does not carry the
imports (optvl, OpenAeroStruct); that first call's cost is printed on its own. Repetitions
alternate the order of the three. Printed per repetition and as medians: wall time and CPU time
(this process plus its finished child processes, which is where ``VLMDragPolar`` trains), the
ratio to ``PolarDrag`` and the added cost over it, against the targets

* ``vortex_lattice`` <= 1.2 x the ``PolarDrag`` time,
* ``vortex_lattice``'s added cost >= 10 x smaller than ``VLMDragPolar``'s,
* at >= 10 x ``VLMDragPolar``'s panel count (half wing).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import io
import os
import resource
import statistics
import time

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported; the examples would write reports

import openmdao.api as om
from openconcept.examples.B738_sizing import run_738_sizing_analysis
from openconcept.mission import FullMissionWithReserve
from ratios import RatioLog

from cdadt.adapter import JetTransportAircraft, SizingMissionAnalysis, Study
from cdadt.adapter.mission.analysis import BLOCK_FUEL, MTOW
from cdadt.adapter.mission.engine_surrogate import install_engine_deck
from cdadt.adapter.solve.stages import convergence_stages, set_stage, set_takeoff_guesses
from cdadt.cases import load_case

# The mesh of OpenConcept's B738_VLM_drag example (also VLMDragPolar's defaults).
VLM_NUM_X, VLM_NUM_Y, VLM_NUM_TWIST = 2, 6, 3
VLM_SURFACE = {"with_viscous": False, "with_wave": False}

SOURCES = ("PolarDrag", "VLMDragPolar", "vortex_lattice")
TARGET_TIME_RATIO = 1.2
TARGET_ADDED_COST_RATIO = 10.0
TARGET_PANEL_RATIO = 10.0


class Stopwatch:
    """Wall time and CPU time (this process and its reaped children) of a block."""

    def __enter__(self) -> Stopwatch:
        self.wall, self.cpu = time.perf_counter(), self._cpu()
        return self

    def __exit__(self, *exc: object) -> None:
        self.wall, self.cpu = time.perf_counter() - self.wall, self._cpu() - self.cpu

    @staticmethod
    def _cpu() -> float:
        own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


# ------------------------------------------------------------------ VLMDragPolar mission


class VLMDragPolarAircraft(JetTransportAircraft):
    """cdadt's B738 sizing aircraft with OpenConcept's VLMDragPolar for the drag."""

    def _add_loads(self, nn: int) -> None:
        from openconcept.aerodynamics import VLMDragPolar

        self.add_subsystem(
            "drag",
            VLMDragPolar(
                num_nodes=nn,
                num_x=VLM_NUM_X,
                num_y=VLM_NUM_Y,
                num_twist=VLM_NUM_TWIST,
                vec_CD_nonwing=True,
                surf_options=dict(VLM_SURFACE),
            ),
            # toverc (tip, root) and twist stay at VLMDragPolar's defaults, the case's flat wing.
            promotes_inputs=[
                "fltcond|CL",
                "fltcond|M",
                "fltcond|h",
                "fltcond|q",
                "ac|geom|wing|S_ref",
                "ac|geom|wing|AR",
                "ac|geom|wing|taper",
                "ac|geom|wing|c4sweep",
            ],
            promotes_outputs=["drag"],
        )
        self.connect("zero_lift_drag.CD0", "drag.ac|aero|CD_nonwing")


class VLMDragPolarSizingAnalysis(SizingMissionAnalysis):
    """cdadt's sizing analysis whose mission flies :class:`VLMDragPolarAircraft`."""

    def setup(self) -> None:
        """The parent's setup, with the mission's aircraft replaced."""
        aircraft = self.options["aircraft"] or load_case().aircraft_inputs()
        data = self.add_subsystem("ac_vars", om.IndepVarComp(), promotes_outputs=["*"])
        for name, quantity in aircraft.items():
            data.add_output(name, val=quantity.value, units=quantity.units)
        self._add_geometry()
        self._add_weights_and_lift()
        self.add_subsystem(
            "mission",
            FullMissionWithReserve(
                num_nodes=self.options["num_nodes"], aircraft_model=functools.partial(VLMDragPolarAircraft)
            ),
            promotes_inputs=["ac|*"],
        )


def fly_vlm_drag_polar(num_nodes: int) -> tuple[Stopwatch, om.Problem]:
    """The staged B738 sizing mission with VLMDragPolar; Newton set as in the case (and the reference).

    Its Newton solver stalls short of the case's 1e-9 tolerances (the residual stops falling
    near 1e-8 relative), so it stops after three stalled iterations rather than spending its
    remaining ones for nothing; how far it got is kept in ``problem.relative_residual``.
    """
    case = load_case(settings=[f"mission.num_nodes={num_nodes}"])
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        problem = om.Problem(
            VLMDragPolarSizingAnalysis(num_nodes=num_nodes, loads_model=None, aircraft=case.aircraft_inputs()),
            reports=False,
        )
        newton = problem.model.nonlinear_solver = om.NewtonSolver(iprint=2, solve_subsystems=True)
        for option in ("maxiter", "atol", "rtol"):
            newton.options[option] = getattr(case.solver, option)
        newton.options["stall_limit"] = 3
        newton.options["stall_tol"] = 1e-3
        newton.linesearch = om.BoundsEnforceLS(print_bound_enforce=False)
        problem.model.linear_solver = om.DirectSolver()
        problem.setup()
        set_takeoff_guesses(problem, case.mission)
        for stage in convergence_stages(case.mission):
            set_stage(problem, case.mission, stage)
            problem.run_model()
    problem.relative_residual = relative_residual(newton)
    return watch, problem


def relative_residual(newton: om.NewtonSolver) -> float:
    """Final residual norm of the last solve over its first."""
    norm0, norm = newton._norm0, newton._iter_get_norm()
    return float(norm / norm0) if norm0 else float(norm)


# ------------------------------------------------------------------ the other two


def fly_polar_drag(num_nodes: int) -> tuple[Stopwatch, om.Problem]:
    """OpenConcept's own B738_sizing example: the reference."""
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        problem = run_738_sizing_analysis(num_nodes=num_nodes)
    return watch, problem


def fly_vortex_lattice(num_nodes: int) -> tuple[Stopwatch, om.Problem]:
    """A fresh cdadt study with vortex_lattice: new workspace, so new solvers and no solved polars."""
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        # iprint=2 as the reference sets it, so the Newton solvers print (and pay for) the same.
        study = Study(load_case(model="vortex_lattice", settings=[f"mission.num_nodes={num_nodes}"]), iprint=2)
        result = study.run()
    if not result.converged:
        raise SystemExit(f"vortex_lattice mission did not converge: {result.message}")
    study.workspace.close()  # type: ignore[union-attr]
    return watch, study.problem


FLY = {"PolarDrag": fly_polar_drag, "VLMDragPolar": fly_vlm_drag_polar, "vortex_lattice": fly_vortex_lattice}


def panel_counts() -> dict[str, int]:
    """Half-wing panels (vortices) of the two lattices."""
    options = Study(load_case(model="vortex_lattice")).model.options
    return {
        "VLMDragPolar": VLM_NUM_X * VLM_NUM_Y,
        "vortex_lattice": options["chordwise_panels"] * options["spanwise_panels"],
    }


def summary(problem: om.Problem) -> str:
    mtow, fuel = problem.get_val(MTOW, units="kg").item(), problem.get_val(BLOCK_FUEL, units="kg").item()
    return f"MTOW {mtow:9.1f} kg, block fuel {fuel:8.1f} kg"


def main() -> None:
    install_engine_deck()  # OpenConcept's reference flies cdadt's shipped CFM56 deck too
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed missions of each (default 3)")
    parser.add_argument("--num-nodes", type=int, default=11, help="nodes per phase (default 11)")
    args = parser.parse_args()

    print(f"B738 sizing mission, {args.num_nodes} nodes per phase (setup + staged solves)")
    print("untimed first missions (imports, first solver):")
    for name in SOURCES:
        watch, problem = FLY[name](args.num_nodes)
        print(f"  {name:15s} wall {watch.wall:7.2f} s  cpu {watch.cpu:7.2f} s   {summary(problem)}")

    times: dict[str, list[Stopwatch]] = {name: [] for name in SOURCES}
    for repetition in range(args.repeat):
        order = SOURCES[repetition % 3 :] + SOURCES[: repetition % 3]
        for name in order:
            times[name].append(FLY[name](args.num_nodes)[0])
        line = ", ".join(f"{n} {times[n][-1].wall:.2f} s wall / {times[n][-1].cpu:.2f} s cpu" for n in SOURCES)
        print(f"repetition {repetition + 1}/{args.repeat}: {line}")

    log = RatioLog(__file__)
    panels = panel_counts()
    ratio = log.add(
        "panels per half wing: vortex_lattice / VLMDragPolar",
        panels["vortex_lattice"] / panels["VLMDragPolar"],
        ">=",
        TARGET_PANEL_RATIO,
    )
    print(f"\npanels per half wing: VLMDragPolar {panels['VLMDragPolar']} ({VLM_NUM_X} x {VLM_NUM_Y}), ", end="")
    print(f"vortex_lattice {panels['vortex_lattice']}: ratio {ratio.value:.1f}")
    print(f"  {ratio.verdict()}")
    for clock in ("wall", "cpu"):
        median = {name: statistics.median(getattr(w, clock) for w in times[name]) for name in SOURCES}
        reference = median["PolarDrag"]
        print(f"\n{clock} time, median of {args.repeat}:")
        for name in SOURCES:
            print(f"  {name:15s} {median[name]:8.2f} s  ratio to PolarDrag {median[name] / reference:6.3f}")
        added_vlm = median["VLMDragPolar"] - reference
        added_lattice = median["vortex_lattice"] - reference
        ratio = log.add(
            f"mission, {clock}: vortex_lattice / PolarDrag (median)",
            median["vortex_lattice"] / reference,
            "<=",
            TARGET_TIME_RATIO,
        )
        print(f"  vortex_lattice / PolarDrag       {ratio.value:8.3f}  {ratio.verdict()}")
        print(f"  added cost over PolarDrag: VLMDragPolar {added_vlm:.2f} s, vortex_lattice {added_lattice:.2f} s")
        if added_lattice > 0.0:
            ratio = log.add(
                f"mission, {clock}: cost added over PolarDrag, VLMDragPolar / vortex_lattice",
                added_vlm / added_lattice,
                ">=",
                TARGET_ADDED_COST_RATIO,
            )
            print(f"  VLMDragPolar added / vortex_lattice added {ratio.value:8.1f}  {ratio.verdict()}")
        else:
            print("  vortex_lattice adds nothing measurable over PolarDrag (ratio unbounded)")
    log.save()


if __name__ == "__main__":
    main()
