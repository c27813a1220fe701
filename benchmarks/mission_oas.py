"""Time the B738 sizing mission with OpenConcept's VLMDragPolar and cdadt's openaerostruct, in one process.

    .venv/bin/python benchmarks/mission_oas.py [--repeat 3] [--num-nodes 11]

Needs the ``cdadt-oas`` plugin (OpenAeroStruct) and, for the reused ``VLMDragPolar`` mission of
``mission_vortex_lattice.py``, nothing more. Every mission flies the same aircraft, the same
parasite-drag buildup (its CD0 is ``VLMDragPolar``'s ``CD_nonwing``, OpenAeroStruct's viscous and
wave drag are off) and the same staged start; only the lift-dependent drag differs:

* ``VLMDragPolar`` - OpenConcept's surrogate (cubic in Mach, angle of attack and altitude over
  216 OpenAeroStruct solutions with derivatives, retrained whenever the mesh changes) on its
  default 2 x 6 mesh, uniform spanwise, incompressible (``AeroPoint``'s default).
* ``oas 2x6 like VLMDragPolar`` - cdadt's ``openaerostruct`` on the same lattice: 2 x 6 alone (no
  extrapolation), uniform, incompressible. The two solve the same OpenAeroStruct problem, so the difference between them
  is the surrogate's error.
* ``oas default`` - ``openaerostruct`` as shipped (default mesh extrapolated to the converged
  mesh, spacing and Mach samples; ``benchmarks/oas_accuracy.py`` weighs its accuracy and cost).

Each cdadt mission is a fresh study (cold workspace: a new nested OpenAeroStruct problem and no
solved polars). One untimed mission of each comes first (imports, JAX's first Jacobian); then
``--repeat`` timed repetitions in rotating order. Printed: wall and CPU time (CPU includes the
finished child processes ``VLMDragPolar`` trains in), block fuel, MTOW, the ratio to
``VLMDragPolar``, and the surrogate's error: block fuel and, at every node of the cruise, the
drag coefficient ``VLMDragPolar`` computed against ``openaerostruct``'s at the same CL and Mach.
Target: ``oas 2x6 like VLMDragPolar`` no slower than ``VLMDragPolar``. All missions use
``VLMDragPolar``'s Newton settings (stop after three stalled iterations, no error), and print
the final relative residual reached.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import sys
from pathlib import Path

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mission_vortex_lattice import Stopwatch, fly_vlm_drag_polar, relative_residual
from ratios import RatioLog

from cdadt.adapter import Study
from cdadt.adapter.mission.analysis import BLOCK_FUEL, MTOW
from cdadt.adapter.solve.stages import convergence_stages, set_stage, set_takeoff_guesses
from cdadt.cases import load_case
from cdadt.models import FlightCondition, TrapezoidalPlanform

LIKE_VLM = (
    "model.chordwise_panels=2",
    "model.spanwise_panels=6",
    "model.mesh_extrapolation=false",
    "model.spacing=uniform",
    "model.compressible=false",
)
CDADT = {
    "oas 2x6 like VLMDragPolar": LIKE_VLM,
    "oas default": (),
}
SOURCES = ("VLMDragPolar", *CDADT)


def fly_openaerostruct(name: str, num_nodes: int):
    """A fresh cdadt study, flown with exactly VLMDragPolar's Newton settings (stall stop, no raise).

    On the 2 x 6 lattice, whose span efficiency is 1.12, both missions stall short of the case's
    1e-9 tolerances in the full-mission stages (the descent asks for less thrust than idle), so
    the comparison must not hold one of them to a stricter solver than the other; how far each
    got is printed.
    """
    with Stopwatch() as watch, contextlib.redirect_stdout(io.StringIO()):
        case = load_case(model="openaerostruct", settings=[f"mission.num_nodes={num_nodes}", *CDADT[name]])
        study = Study(case, iprint=2)  # iprint=2 as VLMDragPolar's mission sets it
        problem = study.setup()
        newton = problem.model.nonlinear_solver
        newton.options["stall_limit"] = 3
        newton.options["stall_tol"] = 1e-3
        newton.options["err_on_non_converge"] = False
        set_takeoff_guesses(problem, case.mission)
        for stage in convergence_stages(case.mission):
            set_stage(problem, case.mission, stage)
            problem.run_model()
    problem.relative_residual = relative_residual(newton)
    return watch, problem, study


def fly(name: str, num_nodes: int):
    if name == "VLMDragPolar":
        watch, problem = fly_vlm_drag_polar(num_nodes)
        return watch, problem, None
    return fly_openaerostruct(name, num_nodes)


def surrogate_error(vlm_problem, study, num_nodes: int) -> tuple[float, float]:
    """Largest relative and absolute error of VLMDragPolar's cruise CD against the direct model's."""
    get = vlm_problem.get_val
    cl, mach = get("mission.cruise.fltcond|CL"), get("mission.cruise.fltcond|M")
    q = get("mission.cruise.fltcond|q", units="Pa")
    area = get("ac|geom|wing|S_ref", units="m**2").item()
    cd_surrogate = get("mission.cruise.drag", units="N") / (q * area) - get("mission.cruise.zero_lift_drag.CD0")
    wing = TrapezoidalPlanform(
        area,
        get("ac|geom|wing|AR").item(),
        get("ac|geom|wing|c4sweep", units="deg").item(),
        get("ac|geom|wing|taper").item(),
    )
    model = study.model
    built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.0, workspace=study.workspace)
    cd_direct = built.coefficients(FlightCondition(CL=cl, mach=mach), wing).CD
    difference = cd_surrogate - cd_direct
    return float(np.max(np.abs(difference / cd_direct))), float(np.max(np.abs(difference)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed missions of each (default 3)")
    parser.add_argument("--num-nodes", type=int, default=11, help="nodes per phase (default 11)")
    args = parser.parse_args()
    nn = args.num_nodes

    print(f"B738 sizing mission, {nn} nodes per phase (setup + staged solves)")
    print("untimed first missions:")
    first = {}
    for name in SOURCES:
        watch, problem, study = fly(name, nn)
        first[name] = (problem, study)
        fuel, mtow = problem.get_val(BLOCK_FUEL, units="kg").item(), problem.get_val(MTOW, units="kg").item()
        timing = f"wall {watch.wall:7.2f} s  cpu {watch.cpu:7.2f} s"
        residual = f"final relative residual {problem.relative_residual:.1e}"
        print(f"  {name:27s} {timing}   block fuel {fuel:9.1f} kg  MTOW {mtow:9.1f} kg  {residual}")

    vlm_problem = first["VLMDragPolar"][0]
    like_problem, like_study = first["oas 2x6 like VLMDragPolar"]
    fuel_vlm = vlm_problem.get_val(BLOCK_FUEL, units="kg").item()
    fuel_direct = like_problem.get_val(BLOCK_FUEL, units="kg").item()
    relative_cd, absolute_cd = surrogate_error(vlm_problem, like_study, nn)
    print("\nsurrogate error (VLMDragPolar against openaerostruct on the same 2 x 6 incompressible lattice):")
    print(f"  block fuel {fuel_vlm - fuel_direct:+.2f} kg ({100.0 * (fuel_vlm / fuel_direct - 1.0):+.4f} %)")
    print(f"  cruise induced CD: largest error {absolute_cd:.2e} ({100.0 * relative_cd:.3f} % of it)")

    times: dict[str, list[Stopwatch]] = {name: [] for name in SOURCES}
    for repetition in range(args.repeat):
        shift = repetition % len(SOURCES)
        for name in SOURCES[shift:] + SOURCES[:shift]:
            times[name].append(fly(name, nn)[0])
        line = ", ".join(f"{n} {times[n][-1].wall:.2f} s" for n in SOURCES)
        print(f"repetition {repetition + 1}/{args.repeat} (wall): {line}")

    log = RatioLog(__file__)
    for clock in ("wall", "cpu"):
        median = {name: statistics.median(getattr(w, clock) for w in times[name]) for name in SOURCES}
        print(f"\n{clock} time, median of {args.repeat}:")
        for name in SOURCES:
            if name == "VLMDragPolar":
                print(f"  {name:27s} {median[name]:8.2f} s")
                continue
            # The direct lattice at VLMDragPolar's own mesh is held to costing no more than its surrogate.
            target = ("<=", 1.0) if name == "oas 2x6 like VLMDragPolar" else ()
            ratio = log.add(
                f"mission, {clock}: {name} / VLMDragPolar (median)", median[name] / median["VLMDragPolar"], *target
            )
            print(f"  {name:27s} {median[name]:8.2f} s  ratio to VLMDragPolar {ratio.value:6.3f}  {ratio.verdict()}")
    log.save()


if __name__ == "__main__":
    main()
