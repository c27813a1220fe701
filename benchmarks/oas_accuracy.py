"""Accuracy per cost of openaerostruct's default, against vortex_lattice, in one process.

    .venv/bin/python benchmarks/oas_accuracy.py [--repeat 1] [--no-reference] [--no-mission]

Three sources, each in a fresh study or workspace:

* ``vortex_lattice`` - AVL through optvl as shipped (6 x 20, nine Mach samples);
* ``openaerostruct`` - as shipped: the 4 x 12 mesh Richardson-extrapolated to the converged mesh
  from 2 x 6 and 3 x 9 (``mesh_extrapolation``), seven Mach samples;
* ``openaerostruct 4x12 alone`` - the same without the extrapolation (the default before it).

Printed, per geometry (the B738 wing): CPU time of the first geometry in a new workspace (nested
problems or solvers built, values and then derivatives at every Mach sample, as a mission's
first evaluation and its first linearization ask; after an untimed round that pays the
imports) and of a second geometry in the same workspace (what each further wing of an
optimization costs); the span efficiency at CL 0.5 and
Mach 0 and 0.78; and its error against the converged value: OpenAeroStruct's 12 x 36 and 16 x 48
meshes alone extrapolated in 1/panels (first order, ~30 s; ``--no-reference`` skips it). Then the
B738 sizing mission (setup and staged solves) with each source, ``--repeat`` times in rotating
order: median CPU and wall time, the ratio to ``vortex_lattice``, and block fuel.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import statistics
import sys
import time

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported

import numpy as np
from ratios import RatioLog

from cdadt.models import FlightCondition, TrapezoidalPlanform
from cdadt.plugins import get_model

SOURCES: dict[str, tuple[str, dict[str, object]]] = {
    "vortex_lattice": ("vortex_lattice", {}),
    "openaerostruct": ("openaerostruct", {}),
    "openaerostruct 4x12 alone": ("openaerostruct", {"mesh_extrapolation": False}),
}
B738 = TrapezoidalPlanform(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
OTHER_WING = TrapezoidalPlanform(area=124.6, aspect_ratio=10.0, sweep=27.0, taper=0.2)
LIFT = 0.5
MACHS = (0.0, 0.78)
TARGET = 0.01
"""openaerostruct's default span efficiency within 1 % of the converged value."""


def span_efficiency(built, wing: TrapezoidalPlanform) -> np.ndarray:
    cd = built.coefficients(FlightCondition(CL=[LIFT] * len(MACHS), mach=list(MACHS)), wing).CD
    return LIFT**2 / (np.pi * wing.aspect_ratio * np.asarray(cd, dtype=float))


def per_geometry(name: str) -> tuple[float, float, np.ndarray]:
    """CPU seconds of a first and a second geometry (values, then derivatives) and e at MACHS."""
    model_name, options = SOURCES[name]
    model = get_model(model_name).configured(**options)
    workspace = model.new_workspace()
    mission_like = FlightCondition(CL=np.linspace(0.2, 0.8, 11), mach=np.linspace(0.3, 0.8, 11))
    cpu = []
    for wing in (B738, OTHER_WING):
        start = time.process_time()
        built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.0, workspace=workspace)
        built.coefficients(mission_like, wing)
        built.drag_gradients(mission_like, wing)
        cpu.append(time.process_time() - start)
    built = model.build(planform=B738, span_efficiency=0.8, zero_lift_drag=0.0, workspace=workspace)
    efficiency = span_efficiency(built, B738)
    if hasattr(workspace, "close"):
        workspace.close()
    return cpu[0], cpu[1], efficiency


def converged_efficiency() -> np.ndarray:
    """OpenAeroStruct's e at MACHS on 12 x 36 and 16 x 48 alone, extrapolated in 1/panels."""
    model = get_model("openaerostruct")
    workspace = model.new_workspace()
    fine = {}
    for n in (12, 16):
        configured = model.configured(
            chordwise_panels=n, spanwise_panels=3 * n, mesh_extrapolation=False, mach_samples=MACHS
        )
        built = configured.build(planform=B738, span_efficiency=0.8, zero_lift_drag=0.0, workspace=workspace)
        fine[n] = span_efficiency(built, B738)
    return (16 * fine[16] - 12 * fine[12]) / 4


def fly(name: str) -> tuple[float, float, float]:
    """CPU and wall seconds of a fresh study flown to the case's mission, and its block fuel."""
    from cdadt.adapter import Study
    from cdadt.cases import load_case

    model_name, options = SOURCES[name]
    settings = [f"model.{key}={str(value).lower()}" for key, value in options.items()]
    start_cpu, start_wall = time.process_time(), time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        study = Study(load_case(model=model_name, settings=settings))
        result = study.run()
    cpu, wall = time.process_time() - start_cpu, time.perf_counter() - start_wall
    if hasattr(study.workspace, "close"):
        study.workspace.close()
    if not result.converged:
        raise SystemExit(f"{name}: the mission did not converge: {result.message}")
    return cpu, wall, result.block_fuel_kg


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=1, help="timed missions of each source (default 1)")
    parser.add_argument("--no-reference", action="store_true", help="skip the converged value (~30 s)")
    parser.add_argument("--no-mission", action="store_true", help="skip the missions")
    args = parser.parse_args()
    names = list(SOURCES)

    reference = None if args.no_reference else converged_efficiency()
    print(f"per geometry, B738 wing; e at CL {LIFT} and Mach {', '.join(f'{m:g}' for m in MACHS)}")
    if reference is not None:
        print(f"converged e (openaerostruct 12x36 and 16x48 alone, extrapolated): {np.round(reference, 4).tolist()}")
    print(f"  {'source':<28} {'first CPU s':>11} {'next CPU s':>10}  {'e':<16} error against converged")
    for name in names:
        per_geometry(name)  # untimed: the engines' imports and first library loads
    geometry = {}
    for name in names:
        first, second, efficiency = geometry[name] = per_geometry(name)
        error = "" if reference is None else ", ".join(f"{100 * v:+.2f} %" for v in efficiency / reference - 1)
        print(f"  {name:<28} {first:11.2f} {second:10.2f}  {np.round(efficiency, 4).tolist()!s:<16} {error}")
    log = RatioLog(__file__)
    base = geometry["vortex_lattice"]
    for name in names[1:]:
        first = log.add(f"first geometry, CPU: {name} / vortex_lattice", geometry[name][0] / base[0])
        second = log.add(f"next geometry, CPU: {name} / vortex_lattice", geometry[name][1] / base[1])
        print(f"  {name} / vortex_lattice: first {first.value:.2f}x, next {second.value:.2f}x")
    if reference is not None:
        worst = log.add(
            "openaerostruct's default e / converged e - 1 (largest magnitude)",
            float(np.max(np.abs(geometry["openaerostruct"][2] / reference - 1))),
            "<=",
            TARGET,
        )
        print(
            f"  openaerostruct's default e within {100 * TARGET:g} % of converged: "
            f"{worst.verdict()} ({100 * worst.value:.2f} %)"
        )

    if args.no_mission:
        log.save()
        return 0
    print(f"\nB738 sizing mission (setup + staged solves), {args.repeat} of each:")
    runs: dict[str, list[tuple[float, float, float]]] = {name: [] for name in names}
    for repetition in range(args.repeat):
        shift = repetition % len(names)
        for name in names[shift:] + names[:shift]:
            runs[name].append(fly(name))
    medians = {name: [statistics.median(run[i] for run in runs[name]) for i in range(3)] for name in names}
    print(f"  {'source':<28} {'CPU s':>7} {'wall s':>7}  {'CPU ratio':>9}  {'block fuel kg':>13}")
    for name in names:
        cpu, wall, fuel = medians[name]
        ratio = cpu / medians["vortex_lattice"][0]
        if name != "vortex_lattice":
            log.add(f"mission, CPU: {name} / vortex_lattice (median)", ratio)
        print(f"  {name:<28} {cpu:7.2f} {wall:7.2f}  {ratio:9.3f}  {fuel:13.1f}")
    log.save()
    return 0


if __name__ == "__main__":
    sys.exit(main())
