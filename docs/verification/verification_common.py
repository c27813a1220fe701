"""Constants, the output context and helpers every section of the verification report shares.

Part of ``docs/verification/generate.py``, which imports it with this directory on the path.
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cdadt.cases import load_case
from cdadt.models import FlightCondition, TrapezoidalPlanform

OUTPUT_DIR = Path(__file__).resolve().parent / "_generated"

SHIPPED_MODELS = ("parabolic_polar", "vortex_lattice", "korn_wave", "viscous_lift")
"""The models this repository ships that get a gradient-accuracy table."""

CONFORMANCE_MODELS = (*SHIPPED_MODELS, "openaerostruct")
"""Every model this repository ships, each run through the whole conformance suite.

openaerostruct's run alone is about 8 min of one core; ``--quick`` runs the polar's only.
"""

OPTIMIZED_MODELS = ("parabolic_polar", "vortex_lattice", "vortex_lattice+korn_wave+viscous_lift")
"""The models the b738_wing optimization is run with: the two wing models and the shipped buildup."""

NUM_NODES = 11
"""Nodes per mission phase, for OpenConcept's example and the cdadt studies alike."""

CRUISE_CL = 0.5
CRUISE_MACH = 0.78
CRUISE_ALTITUDE_M = 35000.0 * 0.3048
"""The cruise point of the step study, the mesh study and the polar figure."""

POLAR_ZERO_LIFT_DRAG = 0.02
"""CD0 every model of the polar figure is built with."""

STEP_STUDY_STEPS = tuple(10.0 ** -np.arange(1.0, 10.5, 0.5))
QUICK_STEPS = (1e-2, 1e-4, 1e-6, 1e-8)
"""Relative finite-difference steps of the step-study figure (half decades from 1e-1 to 1e-10)."""

MESH_DENSITIES = ((4, 12), (6, 20), (12, 40), (20, 100))
QUICK_DENSITIES = ((4, 12), (6, 20))
"""(chordwise, spanwise) vortices per half wing of the mesh-convergence study; the last is the reference."""

MESH_MACHS = (0.0, CRUISE_MACH)

LATTICE_MODELS = ("vortex_lattice", "openaerostruct")
LATTICE_DENSITIES = ((2, 6), (4, 12), (6, 18), (8, 24))
QUICK_LATTICE_DENSITIES = ((2, 6), (4, 12))
"""(chordwise, spanwise) panels per half wing of the side-by-side study: one family (three
spanwise per chordwise), from OpenConcept's VLMDragPolar mesh up."""

OUTPUTS: dict[str, tuple[str, ...]] = {
    "parity": ("parity.csv", "lattice_mission.csv", "parity.inc", "missions.csv"),
    "gradients": (*(f"gradients_{name}.csv" for name in SHIPPED_MODELS), "gradients.inc"),
    "step_study": ("step_study.png", "step_study.inc"),
    "mesh": ("mesh.csv", "mesh.png", "mesh.inc"),
    "lattices": ("lattices.csv", "lattices.png", "lattices.inc"),
    "polars": ("polars.png", "polars.csv"),
    "mach": ("mach.csv", "mach.inc"),
    "korn_oas": ("korn_oas.csv", "korn_oas_differences.csv", "korn_oas.inc"),
    "drag_rise": ("drag_rise.png", "drag_rise.csv", "drag_rise.inc"),
    "buildup_mission": ("buildup_mission.csv", "buildup_breakdown.csv", "buildup_mission.inc"),
    "optimize": ("optimize.csv", "optimize.png", "optimize.inc"),
    "trim": (
        "trim_centre.csv",
        "trim_totals.csv",
        "trim_missions.csv",
        "trim_optimize.csv",
        "trim.inc",
        "trim_optimize.inc",
    ),
    "performance": ("performance.csv", "performance.inc"),
    "provenance": ("provenance.inc",),
    "conformance": ("conformance_coverage.csv", "conformance_evaluations.csv", "conformance.inc"),
}
"""Every file each section writes into the output directory (the page may include any of them)."""

QUICK_SECTIONS = (
    "gradients",
    "step_study",
    "mesh",
    "lattices",
    "polars",
    "mach",
    "korn_oas",
    "drag_rise",
    "performance",
    "provenance",
    "conformance",
)
"""The sections ``--quick`` runs: all but the missions, each on a reduced study."""

PARITY_QUANTITIES = (
    ("MTOW", "mtow_kg", "kg"),
    ("OEW", "oew_kg", "kg"),
    ("Block fuel", "block_fuel_kg", "kg"),
    ("Total fuel", "total_fuel_kg", "kg"),
    ("TOFL", "tofl_m", "m"),
)
"""Row label, StudyResult attribute and units of the parity table."""


# --------------------------------------------------------------------------- helpers


@dataclass
class Context:
    """What every section needs: where to write, how thorough to be, what was written."""

    output: Path
    quick: bool
    written: list[Path]
    timings: dict[str, float]
    section: str = ""

    def path(self, name: str) -> Path:
        """Return where ``name`` goes; only the files OUTPUTS declares for the section are allowed."""
        if name not in OUTPUTS[self.section]:
            raise RuntimeError(f"section {self.section!r} writes {name!r}, which OUTPUTS does not declare")
        path = self.output / name
        self.written.append(path)
        return path


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence[object]]) -> None:
    with path.open("w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)


def write_text(path: Path, lines: Iterable[str]) -> None:
    path.write_text("\n".join(lines) + "\n")


def relative(value: float, reference: float) -> float:
    return (value - reference) / reference


def b738_planform() -> TrapezoidalPlanform:
    """The wing of the shipped B738 case, read from the case file in the analysis units."""
    from openmdao.utils.units import convert_units

    aircraft = load_case().aircraft_inputs()

    def value(name: str, units: str | None) -> float:
        quantity = aircraft[name]
        if quantity.units is None or units is None:
            return float(quantity.value)
        return float(convert_units(quantity.value, quantity.units, units))

    return TrapezoidalPlanform(
        area=value("ac|geom|wing|S_ref", "m**2"),
        aspect_ratio=value("ac|geom|wing|AR", None),
        sweep=value("ac|geom|wing|c4sweep", "deg"),
        taper=value("ac|geom|wing|taper", None),
    )


def cruise_condition(cl: object = CRUISE_CL, mach: object = CRUISE_MACH) -> FlightCondition:
    """A flight condition at the cruise altitude; q = 0.7 p M^2 with the troposphere's pressure."""
    pressure = 101325.0 * (1.0 - 2.25577e-5 * CRUISE_ALTITUDE_M) ** 5.25588
    mach_array = np.asarray(mach, dtype=float)
    return FlightCondition(
        CL=cl, mach=mach, altitude=CRUISE_ALTITUDE_M, dynamic_pressure=0.7 * pressure * mach_array**2
    )


def wing_label(planform: TrapezoidalPlanform) -> str:
    return (
        f"S {planform.area:g} m², AR {planform.aspect_ratio:g}, "
        f"quarter-chord sweep {planform.sweep:g}°, taper {planform.taper:g}"
    )


def new_figure(columns: int, width: float = 11.0, height: float = 4.2, rows: int = 1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height * rows), layout="constrained")
    FigureCanvasAgg(figure)
    return figure, figure.subplots(rows, columns, squeeze=False).ravel()


def write_placeholders(context: Context) -> None:
    """Write every file of ``context.section`` as a note that ``--quick`` did not run it.

    So that the page builds (Sphinx with ``-W``) from a quick run: a table of one cell, a
    sentence, a figure of one line, each saying where the numbers come from instead.
    """
    note = "Not generated: generate.py --quick skips the missions; the full run writes this."
    for name in OUTPUTS[context.section]:
        path = context.path(name)
        if name.endswith(".csv"):
            write_csv(path, ("Not generated",), [(note,)])
        elif name.endswith(".inc"):
            write_text(path, [note.replace("generate.py --quick", "``generate.py --quick``"), ""])
        elif name.endswith(".png"):
            figure, (axes,) = new_figure(1, width=6.0, height=0.8)
            axes.axis("off")
            axes.text(0.5, 0.5, note, ha="center", va="center")
            figure.savefig(path, dpi=80)
        else:
            raise RuntimeError(f"no placeholder for {name!r}")


# --------------------------------------------------------------------------- parity


def say(line: str) -> None:
    """Report progress on standard error (standard output lists the files written)."""
    print(f"generate: {line}", file=sys.stderr, flush=True)


def fly_reference():
    """OpenConcept's own B738_sizing example, at NUM_NODES, its solver output swallowed."""
    from openconcept.examples.B738_sizing import run_738_sizing_analysis

    from cdadt.adapter.mission.engine_surrogate import install_engine_deck

    install_engine_deck()  # OpenConcept flies cdadt's shipped CFM56 deck too: the same engine
    say(f"flying OpenConcept's own B738_sizing at {NUM_NODES} nodes ...")
    with contextlib.redirect_stdout(io.StringIO()):
        return run_738_sizing_analysis(num_nodes=NUM_NODES)


@functools.cache  # the parity and buildup sections compare the same missions
def fly_study(model_name: str):
    from cdadt.adapter import Study

    say(f"flying the B738 case with {model_name} at {NUM_NODES} nodes ...")
    case = load_case(model=model_name, settings=[f"mission.num_nodes={NUM_NODES}"])
    result = Study(case, progress=lambda line: say(f"  {line}")).run()
    if not result.converged:
        raise SystemExit(f"the {model_name} mission did not converge: {result.message}")
    return result
