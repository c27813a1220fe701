"""Generate the tables, figures and sentences of the verification report (docs/verification.rst).

    python docs/verification/generate.py            # everything, into docs/verification/_generated/
    python docs/verification/generate.py --quick    # no missions, coarse studies (CI smoke test)

Run it before ``sphinx-build``: the page includes what this writes. Every number on the page
comes from here; nothing is pasted. The sections:

parity
    OpenConcept's ``B738_sizing`` example and the cdadt study of the shipped B738 case with
    ``parabolic_polar``, flown in this process; then the same case with ``vortex_lattice``, and
    the mission results of every installed model in one table.
gradients
    Per shipped model and gradient name, the conformance suite's error measure against central
    finite differences at the best step, worst over the conformance panel.
step study
    The same error on the B738 wing at a cruise point, at each of a sweep of finite-difference steps.
mesh
    Span efficiency and induced drag at CL 0.5 of the B738 wing at four lattice densities.
lattices
    The same at four mesh densities for ``openaerostruct`` and ``vortex_lattice`` side by side.
polars
    CD against CL at cruise Mach for every installed model, on the B738 wing.
korn_oas
    korn_wave against OpenAeroStruct's WaveDrag on the same B738 wing over a grid of CL and Mach,
    and where the two definitions differ (symmetry, spanwise t/c, the sweep line).
drag_rise
    The drag rise CD(M) of the buildup vortex_lattice+korn_wave+viscous_lift and the
    drag-divergence Mach (dCD/dM = 0.1) of vortex_lattice+korn_wave on the B738 wing.
buildup_mission
    The B738 flown with the buildup, beside parabolic_polar and plain vortex_lattice.
optimize
    The shipped ``b738_wing`` optimization with ``parabolic_polar`` and with ``vortex_lattice``:
    optimum, constraints, counts and the planforms overlaid.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import functools
import io
import os
import platform
import sys
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

# Before matplotlib and OpenMDAO are imported: no display, and no report files from the example.
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["OPENMDAO_REPORTS"] = "0"

import numpy as np

from cdadt.cases import load_case
from cdadt.conformance import GRADIENT_RTOL
from cdadt.conformance.derivative_checks import GradientError, gradient_errors
from cdadt.conformance.differences import RELATIVE_STEPS
from cdadt.conformance.panel import PANEL_SPAN_EFFICIENCY, PANEL_ZERO_LIFT_DRAG, PanelWing, panel_wings
from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform
from cdadt.plugins import get_model, installed_models

OUTPUT_DIR = Path(__file__).resolve().parent / "_generated"

SHIPPED_MODELS = ("parabolic_polar", "vortex_lattice", "korn_wave", "viscous_lift")
"""The models this repository ships; each gets a gradient-accuracy table."""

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
    "provenance": ("provenance.inc",),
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
    "provenance",
)
"""The sections ``--quick`` runs: all but the missions, each on a reduced study."""

_QUANTITIES = (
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


# --------------------------------------------------------------------------- parity


def fly_reference():
    """OpenConcept's own B738_sizing example, at NUM_NODES, its solver output swallowed."""
    from openconcept.examples.B738_sizing import run_738_sizing_analysis

    with contextlib.redirect_stdout(io.StringIO()):
        return run_738_sizing_analysis(num_nodes=NUM_NODES)


@functools.cache  # the parity and buildup sections compare the same missions
def fly_study(model_name: str):
    from cdadt.adapter import Study

    result = Study(load_case(model=model_name, settings=[f"mission.num_nodes={NUM_NODES}"])).run()
    if not result.converged:
        raise SystemExit(f"the {model_name} mission did not converge: {result.message}")
    return result


def section_parity(context: Context) -> None:
    from cdadt.adapter.analysis import BLOCK_FUEL, MTOW, OEW, TOFL, TOTAL_FUEL

    paths = {"MTOW": MTOW, "OEW": OEW, "Block fuel": BLOCK_FUEL, "Total fuel": TOTAL_FUEL, "TOFL": TOFL}
    reference = fly_reference()
    polar = fly_study("parabolic_polar")
    lattice = fly_study("vortex_lattice")

    parity_rows, lattice_rows, worst = [], [], (0.0, "")
    for label, attribute, units in _QUANTITIES:
        expected = float(reference.get_val(paths[label], units=units).item())
        ours, lattice_value = getattr(polar, attribute), getattr(lattice, attribute)
        difference = relative(ours, expected)
        worst = max(worst, (abs(difference), label))
        parity_rows.append((f"{label} ({units})", f"{expected:.3f}", f"{ours:.3f}", f"{difference:.2e}"))
        change = relative(lattice_value, ours)
        lattice_rows.append((f"{label} ({units})", f"{ours:.1f}", f"{lattice_value:.1f}", f"{100.0 * change:+.2f} %"))
    write_csv(
        context.path("parity.csv"),
        ("Quantity", "OpenConcept B738_sizing", "cdadt parabolic_polar", "Relative difference"),
        parity_rows,
    )
    write_csv(
        context.path("lattice_mission.csv"),
        ("Quantity", "parabolic_polar", "vortex_lattice", "Change"),
        lattice_rows,
    )
    flown = {"parabolic_polar": polar, "vortex_lattice": lattice}
    for record in installed_models():
        if record.status == "ok" and record.model_name not in flown:
            from cdadt.adapter import Study

            case = load_case(model=record.model_name, settings=[f"mission.num_nodes={NUM_NODES}"])
            flown[record.model_name] = Study(case).run()
    names = sorted(flown)

    def cell(name: str, attribute: str) -> str:
        # A model that does not close the mission (an increment flown alone, say) is reported, not fatal.
        return f"{getattr(flown[name], attribute):.1f}" if flown[name].converged else "not converged"

    write_csv(
        context.path("missions.csv"),
        ("Quantity", *names),
        [
            *((f"{label} ({units})", *(cell(n, attribute) for n in names)) for label, attribute, units in _QUANTITIES),
            ("Wall time (s)", *(f"{flown[n].wall_time_s:.1f}" for n in names)),
        ],
    )
    write_text(
        context.path("parity.inc"),
        [
            f"Both missions are flown with {NUM_NODES} nodes per phase, in the same process. The largest "
            f"relative difference between cdadt and OpenConcept is {worst[0]:.1e} ({worst[1]}).",
            "",
            f"Wall time of the cdadt missions: {polar.wall_time_s:.1f} s with ``parabolic_polar``, "
            f"{lattice.wall_time_s:.1f} s with ``vortex_lattice`` (cold workspace, default lattice).",
        ],
    )


# --------------------------------------------------------------------------- gradients


def section_gradients(context: Context) -> None:
    # --quick: the panel's first wing (the B738) only, which still exercises every path.
    wings = list(panel_wings())[:1] if context.quick else None
    lines = [
        f"Each model is built with span efficiency {PANEL_SPAN_EFFICIENCY:g} and CD0 "
        f"{PANEL_ZERO_LIFT_DRAG:g}; relative steps {', '.join(f'{s:g}' for s in RELATIVE_STEPS)}; "
        f"tolerance {GRADIENT_RTOL:g}.",
        "",
    ]
    for name in SHIPPED_MODELS:
        errors = gradient_errors(get_model(name), wings=wings)
        write_csv(
            context.path(f"gradients_{name}.csv"),
            ("Gradient", "Worst error", "Best step", "Analytic", "Finite difference", "Where"),
            [
                (
                    f"dCD/d{e.name}",
                    f"{e.error:.1e}",
                    f"{e.step:g}",
                    f"{e.analytic:.6g}",
                    f"{e.estimate:.6g}",
                    e.where,
                )
                for e in errors.values()
            ],
        )
        worst = max(errors.values(), key=lambda e: e.error)
        lines.append(
            f"- ``{name}``: worst error {worst.error:.1e} (dCD/d{worst.name}), "
            f"a factor {GRADIENT_RTOL / max(worst.error, 1e-300):.2g} inside the tolerance."
        )
    write_text(context.path("gradients.inc"), lines)


# --------------------------------------------------------------------------- step study

_ERROR_FLOOR = 1e-16  # exact agreement cannot be drawn on a log axis; it is drawn here


def section_step_study(context: Context) -> None:
    steps = QUICK_STEPS if context.quick else STEP_STUDY_STEPS
    wing = [PanelWing("B738", b738_planform())]
    condition = cruise_condition()
    columns = min(len(SHIPPED_MODELS), 2)  # two per row: four models side by side would not read
    figure, axes = new_figure(columns, height=5.0, rows=-(-len(SHIPPED_MODELS) // columns))
    for ax, name in zip(axes, SHIPPED_MODELS, strict=True):
        errors: dict[str, GradientError] = gradient_errors(
            get_model(name), wings=wing, condition=condition, steps=steps
        )
        for found in errors.values():
            ax.loglog(steps, np.maximum(found.by_step, _ERROR_FLOOR), marker="o", markersize=3, label=found.name)
        ax.axhline(GRADIENT_RTOL, color="black", linestyle="--", linewidth=0.8, label="tolerance")
        ax.set_title(name)
        ax.set_xlabel("relative finite-difference step")
        ax.invert_xaxis()
        ax.grid(True, which="major", linewidth=0.3)
        ax.legend(fontsize="small", ncols=4, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    axes[0].set_ylabel("relative error of dCD/dx vs central FD")
    figure.suptitle(f"B738 wing ({wing_label(wing[0].planform)}), CL {CRUISE_CL:g}, Mach {CRUISE_MACH:g}")
    figure.savefig(context.path("step_study.png"), dpi=120)
    write_text(
        context.path("step_study.inc"),
        [
            f"B738 wing ({wing_label(wing[0].planform)}) at CL {CRUISE_CL:g}, Mach {CRUISE_MACH:g}, "
            f"altitude {CRUISE_ALTITUDE_M:.0f} m; span efficiency {PANEL_SPAN_EFFICIENCY:g} and CD0 "
            f"{PANEL_ZERO_LIFT_DRAG:g} as on the panel; {len(steps)} relative steps from {steps[0]:g} to "
            f"{steps[-1]:g}. Errors below {_ERROR_FLOOR:g} (exact agreement) are drawn at {_ERROR_FLOOR:g}; "
            f"the dashed line is the conformance tolerance.",
        ],
    )


# --------------------------------------------------------------------------- mesh


def section_mesh(context: Context) -> None:
    densities = QUICK_DENSITIES if context.quick else MESH_DENSITIES
    planform = b738_planform()
    lattice = get_model("vortex_lattice")
    workspace = lattice.new_workspace()  # one store, hence one solver per density, for the whole study
    condition = FlightCondition(CL=CRUISE_CL, mach=MESH_MACHS)
    induced = {}
    for chordwise, spanwise in densities:
        # Mach samples at exactly the two Machs, so no interpolation enters the numbers.
        model = lattice.configured(chordwise_panels=chordwise, spanwise_panels=spanwise, mach_samples=MESH_MACHS)
        built = model.build(planform=planform, span_efficiency=1.0, zero_lift_drag=0.0, workspace=workspace)
        induced[chordwise, spanwise] = np.asarray(built.coefficients(condition, planform).CD, dtype=float)
    efficiency = {key: CRUISE_CL**2 / (np.pi * planform.aspect_ratio * cdi) for key, cdi in induced.items()}
    finest = densities[-1]

    rows = []
    for column, mach in enumerate(MESH_MACHS):
        for key in densities:
            e, cdi = efficiency[key][column], induced[key][column]
            rows.append(
                (
                    f"{mach:g}",
                    f"{key[0]}x{key[1]}",
                    key[0] * key[1],
                    f"{e:.5f}",
                    f"{cdi:.7f}",
                    f"{100.0 * relative(e, efficiency[finest][column]):+.3f} %",
                )
            )
    write_csv(
        context.path("mesh.csv"),
        ("Mach", "Lattice", "Vortices", "e", "CDi", f"e vs {finest[0]}x{finest[1]}"),
        rows,
    )

    default = (lattice.OPTIONS["chordwise_panels"], lattice.OPTIONS["spanwise_panels"])
    lines = [f"Lift coefficient {CRUISE_CL:g}; e = CL² / (π AR CDi). Reference: the {finest[0]}x{finest[1]} lattice."]
    if default in induced and default != finest:
        spread = max(abs(relative(efficiency[default][c], efficiency[finest][c])) for c in range(len(MESH_MACHS)))
        lines += [
            "",
            f"At the model's default lattice, {default[0]}x{default[1]}, e is within {100.0 * spread:.2f} % "
            f"of the {finest[0]}x{finest[1]} value at both Mach numbers.",
        ]
    write_text(context.path("mesh.inc"), lines)

    figure, (ax_e, ax_cdi) = new_figure(2, height=3.8)
    counts = [chordwise * spanwise for chordwise, spanwise in densities]
    for column, mach in enumerate(MESH_MACHS):
        ax_e.semilogx(counts, [efficiency[key][column] for key in densities], marker="o", label=f"Mach {mach:g}")
        ax_cdi.semilogx(counts, [induced[key][column] for key in densities], marker="o", label=f"Mach {mach:g}")
    for ax, label in ((ax_e, "span efficiency e"), (ax_cdi, f"induced drag CDi at CL {CRUISE_CL:g}")):
        ax.set_xlabel("vortices per half wing")
        ax.set_ylabel(label)
        ax.grid(True, which="both", linewidth=0.3)
        ax.legend()
    figure.suptitle(f"vortex_lattice mesh convergence, B738 wing ({wing_label(planform)})")
    figure.savefig(context.path("mesh.png"), dpi=120)


# --------------------------------------------------------------------------- lattices


def section_lattices(context: Context) -> None:
    densities = QUICK_LATTICE_DENSITIES if context.quick else LATTICE_DENSITIES
    planform = b738_planform()
    condition = FlightCondition(CL=CRUISE_CL, mach=MESH_MACHS)
    efficiency: dict[str, dict[tuple[int, int], np.ndarray]] = {}
    induced: dict[str, dict[tuple[int, int], np.ndarray]] = {}
    for name in LATTICE_MODELS:
        model = get_model(name)
        workspace = model.new_workspace()  # one store per model: one solver or problem per density
        induced[name] = {}
        for chordwise, spanwise in densities:
            # Mach samples at exactly the two Machs, so no interpolation enters the numbers; each
            # mesh alone (no extrapolation to the converged mesh), to show how each lattice converges.
            alone = {"mesh_extrapolation": False} if "mesh_extrapolation" in model.OPTIONS else {}
            configured = model.configured(
                chordwise_panels=chordwise, spanwise_panels=spanwise, mach_samples=MESH_MACHS, **alone
            )
            built = configured.build(planform=planform, span_efficiency=1.0, zero_lift_drag=0.0, workspace=workspace)
            induced[name][chordwise, spanwise] = np.asarray(built.coefficients(condition, planform).CD, dtype=float)
        efficiency[name] = {k: CRUISE_CL**2 / (np.pi * planform.aspect_ratio * v) for k, v in induced[name].items()}
        if name == "openaerostruct":  # as shipped: its default mesh, extrapolated to the converged mesh
            shipped = model.configured(mach_samples=MESH_MACHS)
            built = shipped.build(planform=planform, span_efficiency=1.0, zero_lift_drag=0.0, workspace=workspace)
            shipped_cdi = np.asarray(built.coefficients(condition, planform).CD, dtype=float)
            shipped_e = CRUISE_CL**2 / (np.pi * planform.aspect_ratio * shipped_cdi)
        if hasattr(workspace, "close"):
            workspace.close()

    rows = []
    for column, mach in enumerate(MESH_MACHS):
        for key in densities:
            e = {name: efficiency[name][key][column] for name in LATTICE_MODELS}
            cdi = {name: induced[name][key][column] for name in LATTICE_MODELS}
            rows.append(
                (
                    f"{mach:g}",
                    f"{key[0]}x{key[1]}",
                    *(f"{e[name]:.4f}" for name in LATTICE_MODELS),
                    *(f"{cdi[name]:.6f}" for name in LATTICE_MODELS),
                    f"{100.0 * relative(e['openaerostruct'], e['vortex_lattice']):+.2f} %",
                )
            )
    write_csv(
        context.path("lattices.csv"),
        (
            "Mach",
            "Panels",
            *(f"e {name}" for name in LATTICE_MODELS),
            *(f"CDi {name}" for name in LATTICE_MODELS),
            "e openaerostruct vs vortex_lattice",
        ),
        rows,
    )

    # OpenAeroStruct's near-field drag converges as 1/chordwise panels: extrapolate the two finest.
    (n1, _), (n2, _) = densities[-2], densities[-1]
    oas = efficiency["openaerostruct"]
    extrapolated = [
        (n2 * oas[densities[-1]][c] - n1 * oas[densities[-2]][c]) / (n2 - n1) for c in range(len(MESH_MACHS))
    ]
    oas_model = get_model("openaerostruct")
    default = (oas_model.OPTIONS["chordwise_panels"], oas_model.OPTIONS["spanwise_panels"])
    lines = [
        f"Lift coefficient {CRUISE_CL:g}; e = CL² / (π AR CDi); each model at its own spacing "
        f"(``vortex_lattice`` cosine both ways, ``openaerostruct`` {oas_model.OPTIONS['spacing']} spanwise and "
        "uniform chordwise, as shipped).",
        "",
        "Extrapolating ``openaerostruct``'s two finest meshes in 1/chordwise panels (first order) gives "
        + ", ".join(f"e = {value:.4f} at Mach {mach:g}" for value, mach in zip(extrapolated, MESH_MACHS, strict=True))
        + f"; ``vortex_lattice`` at {densities[-1][0]}x{densities[-1][1]} gives "
        + ", ".join(f"{efficiency['vortex_lattice'][densities[-1]][c]:.4f}" for c in range(len(MESH_MACHS)))
        + ".",
    ]
    if default in oas:
        spread = [relative(oas[default][c], extrapolated[c]) for c in range(len(MESH_MACHS))]
        lines += [
            "",
            f"At ``openaerostruct``'s default mesh alone, {default[0]}x{default[1]}, e is "
            + ", ".join(f"{100.0 * value:+.1f} %" for value in spread)
            + " from that extrapolated value (at the two Mach numbers).",
        ]
    if oas_model.OPTIONS.get("mesh_extrapolation"):
        shipped_spread = [relative(shipped_e[c], extrapolated[c]) for c in range(len(MESH_MACHS))]
        lines += [
            "",
            f"As shipped, ``openaerostruct`` extrapolates its {default[0]}x{default[1]} mesh to the converged mesh "
            "(option ``mesh_extrapolation``: Richardson, from it and the meshes with half and three quarters of "
            "its panels): e = "
            + ", ".join(f"{value:.4f}" for value in shipped_e)
            + ", "
            + ", ".join(f"{100.0 * value:+.2f} %" for value in shipped_spread)
            + " from the extrapolated value of the finest meshes above.",
        ]
    write_text(context.path("lattices.inc"), lines)

    figure, (ax_e, ax_cdi) = new_figure(2, height=3.8)
    counts = [chordwise * spanwise for chordwise, spanwise in densities]
    for name, style in zip(LATTICE_MODELS, ("-", "--"), strict=True):
        for column, mach in enumerate(MESH_MACHS):
            label = f"{name}, Mach {mach:g}"
            ax_e.semilogx(counts, [efficiency[name][k][column] for k in densities], style, marker="o", label=label)
            ax_cdi.semilogx(counts, [induced[name][k][column] for k in densities], style, marker="o", label=label)
    for value in extrapolated:
        ax_e.axhline(value, color="grey", linestyle=":", linewidth=0.8)
    ax_e.text(counts[0], extrapolated[0], " openaerostruct extrapolated", fontsize="x-small", va="bottom")
    for ax, label in ((ax_e, "span efficiency e"), (ax_cdi, f"induced drag CDi at CL {CRUISE_CL:g}")):
        ax.set_xlabel("panels per half wing (chordwise x spanwise)")
        ax.set_ylabel(label)
        ax.set_xticks(counts, [f"{c}x{s}" for c, s in densities])
        ax.minorticks_off()
        ax.grid(True, which="major", linewidth=0.3)
        ax.legend(fontsize="small")
    figure.suptitle(f"openaerostruct and vortex_lattice, B738 wing ({wing_label(planform)})")
    figure.savefig(context.path("lattices.png"), dpi=120)


# --------------------------------------------------------------------------- polars


def section_polars(context: Context) -> None:
    planform = b738_planform()
    span_efficiency = float(load_case().aircraft_inputs()["ac|aero|polar|e"].value)
    lift = np.linspace(0.0, 0.8, 33)
    tabulated = (0.3, 0.5, 0.7)
    condition = cruise_condition(cl=np.concatenate([lift, tabulated]), mach=CRUISE_MACH)
    models = [
        (r.model_class, f"{r.model_name} ({r.distribution} {r.version})")
        for r in installed_models()
        if r.status == "ok"
    ]
    models.append((get_model(BUILDUP), f"{BUILDUP} (drag buildup)"))
    figure, (ax,) = new_figure(1, width=7.0, height=4.8)
    rows = []
    for model, label in models:
        built = model.build(
            planform=planform,
            span_efficiency=span_efficiency,
            zero_lift_drag=POLAR_ZERO_LIFT_DRAG,
            workspace=model.new_workspace(),
        )
        drag = np.asarray(built.coefficients(condition, planform).CD, dtype=float)
        ax.plot(drag[: len(lift)], lift, label=label)
        rows.append((model.model_name, *(f"{cd:.5f}" for cd in drag[len(lift) :])))
    ax.set_xlabel("CD")
    ax.set_ylabel("CL")
    ax.set_title(
        f"B738 wing, Mach {CRUISE_MACH:g}, CD0 {POLAR_ZERO_LIFT_DRAG:g} (e {span_efficiency:g} where a model reads it)",
        fontsize="medium",
    )
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize="small")
    figure.savefig(context.path("polars.png"), dpi=120)
    write_csv(context.path("polars.csv"), ("Model", *(f"CD at CL {cl:g}" for cl in tabulated)), rows)


# --------------------------------------------------------------------------- Mach


MACH_POINTS = (0.05, 0.15, 0.3, 0.45, 0.6, 0.7, 0.78, 0.82, 0.86, 0.89)
QUICK_MACH_POINTS = (0.3, 0.78, 0.89)
"""Flight Mach numbers, between the lattice's samples, of the Mach-interpolation table."""


def section_mach(context: Context) -> None:
    from cdadt_openavl.lattice import HalfWing
    from cdadt_openavl.loads import lattice_inputs

    planform = b738_planform()
    machs = QUICK_MACH_POINTS if context.quick else MACH_POINTS
    condition = cruise_condition(cl=np.full(len(machs), CRUISE_CL), mach=machs)
    lattice = get_model("vortex_lattice")
    workspace = lattice.new_workspace()
    built = lattice.build(planform=planform, span_efficiency=1.0, zero_lift_drag=0.0, workspace=workspace)
    drag = np.asarray(built.coefficients(condition, planform).CD, dtype=float)
    slope = np.asarray(built.drag_gradients(condition, planform)["mach"], dtype=float)
    # Direct solves at each flight Mach, with the adjoint's exact Mach derivative.
    half = HalfWing(**lattice_inputs(*planform.key))
    rows, worst = [], [0.0, 0.0]
    for i, mach in enumerate(machs):
        polar = workspace.engine.solve_with_derivatives(half, mach, moments=False)
        d_mach = {term: polar.partials[term]["mach"] for term in ("CDmin", "k", "CLminD")}
        offset = CRUISE_CL - polar.CLminD
        exact = float(polar.drag(CRUISE_CL))
        exact_slope = d_mach["CDmin"] + d_mach["k"] * offset**2 - 2.0 * polar.k * offset * d_mach["CLminD"]
        worst = [max(worst[0], abs(drag[i] - exact)), max(worst[1], abs(slope[i] / exact_slope - 1.0))]
        rows.append(
            (
                f"{mach:g}",
                f"{drag[i]:.9f}",
                f"{abs(drag[i] - exact):.1e}",
                f"{slope[i]:.6e}",
                f"{exact_slope:.6e}",
                f"{abs(slope[i] / exact_slope - 1.0):.1e}",
            )
        )
    workspace.close()
    write_csv(
        context.path("mach.csv"),
        ("Mach", "CDi interpolated", "vs direct solve", "dCD/dM interpolated", "dCD/dM adjoint", "relative error"),
        rows,
    )
    samples = ", ".join(f"{m:.3f}" for m in lattice.options["mach_samples"])
    write_text(
        context.path("mach.inc"),
        [
            f"B738 wing, CL {CRUISE_CL:g}, default lattice and Mach samples ({samples}). Largest "
            f"difference from a direct solve: {worst[0]:.1e} in CDi, {worst[1]:.1e} relative in dCD/dM.",
        ],
    )


# --------------------------------------------------------------------------- drag buildup

BUILDUP = "vortex_lattice+korn_wave+viscous_lift"
"""The drag buildup of the shipped ``b738_buildup.toml``: lattice, profile drag due to lift, wave drag."""

WAVE_COMPOSITE = "vortex_lattice+korn_wave"
"""The composite whose drag-divergence Mach the page reports."""

KORN_CL = tuple(round(0.1 * i, 1) for i in range(9))
KORN_MACH = tuple(round(0.60 + 0.01 * i, 2) for i in range(31))
QUICK_KORN_MACH = (0.70, 0.78, 0.85, 0.90)
"""The CL x Mach grid of the OpenAeroStruct comparison (CL 0 to 0.8, Mach 0.60 to 0.90)."""

KORN_POINT = (0.5, 0.80)
"""(CL, Mach) at which the differences table compares single values: above M_crit on the B738."""

OAS_SPANWISE_POINTS = 41
"""Mesh points across the full span (odd, so one sits on the centreline kink of the trapezoid)."""

ROOT_TIP_THICKNESS = (0.15, 0.10)
"""A spanwise-varying t/c (root, tip; linear in span, per panel) for the averaging comparison."""

DRAG_RISE_CL = (0.4, 0.5, 0.6)
DRAG_DIVERGENCE_CL = (0.3, 0.4, 0.5, 0.6, 0.7)
DRAG_DIVERGENCE_SLOPE = 0.1
"""dCD/dM defining drag divergence."""


def korn_wave_drag(planform: TrapezoidalPlanform, cl, mach, thickness: float | None = None) -> np.ndarray:
    """korn_wave's increment (CD - CD0) at every (cl, mach) pair, with its t/c option if given."""
    model = get_model("korn_wave")
    if thickness is not None:
        model = model.configured(thickness_to_chord=float(thickness))
    built = model.build(planform=planform, span_efficiency=1.0, zero_lift_drag=0.0)
    return np.asarray(built.coefficients(FlightCondition(CL=cl, mach=mach), planform).CD, dtype=float)


def oas_mesh(planform: TrapezoidalPlanform, points: int, symmetry: bool) -> np.ndarray:
    """cdadt's trapezoid as an OpenAeroStruct mesh: leading and trailing edge at each station.

    Full span from -b/2 to b/2, or the left half (-b/2 to 0) for OpenAeroStruct's symmetry.
    """
    g = TrapezoidalPlanform.geometry(planform.area, planform.aspect_ratio, planform.sweep, planform.taper)
    y = np.linspace(-g["semi_span"], 0.0 if symmetry else g["semi_span"], points)
    fraction = np.abs(y) / g["semi_span"]
    leading = g["tip_leading_edge"] * fraction
    chord = g["root_chord"] + (g["tip_chord"] - g["root_chord"]) * fraction
    mesh = np.zeros((2, points, 3))
    mesh[0, :, 0], mesh[1, :, 0] = leading, leading + chord
    mesh[:, :, 1] = y
    return mesh


def oas_wave_drag(
    planform: TrapezoidalPlanform, cl: Sequence[float], mach: Sequence[float], *, symmetry: bool = False, thickness=None
) -> tuple[np.ndarray, float]:
    """OpenAeroStruct's WaveDrag on the mesh of ``planform``: CDw on the grid, and the mean t/c it used.

    ``VLMGeometry`` computes the panel widths, quarter-chord lengths and chords from the mesh,
    as in an OpenAeroStruct analysis; ``thickness`` is one t/c or one per panel (default the
    korn_wave default).
    """
    import openmdao.api as om
    from openaerostruct.aerodynamics.geometry import VLMGeometry
    from openaerostruct.aerodynamics.wave_drag import WaveDrag

    points = OAS_SPANWISE_POINTS if not symmetry else OAS_SPANWISE_POINTS // 2 + 1
    mesh = oas_mesh(planform, points, symmetry)
    surface = {"name": "wing", "mesh": mesh, "symmetry": symmetry, "S_ref_type": "projected", "with_wave": True}
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("geometry", VLMGeometry(surface=surface), promotes=["*"])
    problem.model.add_subsystem("wave", WaveDrag(surface=surface), promotes=["*"])
    problem.setup()
    default = get_model("korn_wave").options["thickness_to_chord"]
    t_over_c = np.broadcast_to(np.asarray(default if thickness is None else thickness, dtype=float), (points - 1,))
    problem.set_val("def_mesh", mesh, units="m")
    problem.set_val("t_over_c", t_over_c)
    values = np.empty((len(cl), len(mach)))
    for i, lift in enumerate(cl):
        for j, number in enumerate(mach):
            problem.set_val("CL", lift)
            problem.set_val("Mach_number", number)
            problem.run_model()
            values[i, j] = float(problem.get_val("CDw").item())
    widths, chords = problem.get_val("widths"), problem.get_val("chords")
    areas = 0.5 * (chords[:-1] + chords[1:]) * widths
    return values, float(np.sum(t_over_c * areas) / np.sum(areas))


def panel_thickness(points: int, root: float, tip: float) -> np.ndarray:
    """t/c per panel of a full-span mesh of ``points`` stations, linear in |y| from root to tip."""
    y = np.linspace(-1.0, 1.0, points)
    middle = np.abs(0.5 * (y[:-1] + y[1:]))
    return root + (tip - root) * middle


def mid_chord_sweep(planform: TrapezoidalPlanform) -> float:
    """The half-chord sweep of the trapezoid, degrees: tan L/2 = tan L/4 - (1 - t) / (AR (1 + t))."""
    tangent = np.tan(np.radians(planform.sweep)) - (1.0 - planform.taper) / (
        planform.aspect_ratio * (1.0 + planform.taper)
    )
    return float(np.degrees(np.arctan(tangent)))


def section_korn_oas(context: Context) -> None:
    planform = b738_planform()
    mach = QUICK_KORN_MACH if context.quick else KORN_MACH
    grid_cl, grid_mach = (a.ravel() for a in np.meshgrid(KORN_CL, mach, indexing="ij"))
    ours = korn_wave_drag(planform, grid_cl, grid_mach).reshape(len(KORN_CL), len(mach))
    theirs, _ = oas_wave_drag(planform, KORN_CL, mach)
    difference = np.abs(ours - theirs)
    rising = ours > 0.0
    rows = []
    for i, cl in enumerate(KORN_CL):
        column = difference[i]
        onset = [m for m, w in zip(mach, ours[i], strict=True) if w > 0.0]
        rows.append(
            (
                f"{cl:g}",
                f"{onset[0]:g}" if onset else "none",
                f"{1e4 * ours[i].max():.3f}",
                f"{1e4 * theirs[i].max():.3f}",
                f"{column.max():.1e}",
                f"{(column[ours[i] > 0] / ours[i][ours[i] > 0]).max() if onset else 0.0:.1e}",
            )
        )
    write_csv(
        context.path("korn_oas.csv"),
        (
            "CL",
            "First grid Mach with wave drag",
            "Largest CDw korn_wave (counts)",
            "Largest CDw OpenAeroStruct (counts)",
            "Largest absolute difference",
            "Largest relative difference",
        ),
        rows,
    )

    # Where the definitions differ, at one point above M_crit.
    cl, number = KORN_POINT
    point = ([cl], [number])
    reference = float(korn_wave_drag(planform, *point)[0])
    full = float(oas_wave_drag(planform, *point)[0][0, 0])
    half = float(oas_wave_drag(planform, *point, symmetry=True)[0][0, 0])
    varying = panel_thickness(OAS_SPANWISE_POINTS, *ROOT_TIP_THICKNESS)
    tapered, mean_thickness = oas_wave_drag(planform, *point, thickness=varying)
    tapered = float(tapered[0, 0])
    matched = float(korn_wave_drag(planform, *point, thickness=mean_thickness)[0])
    mid_sweep = mid_chord_sweep(planform)
    mid = TrapezoidalPlanform(planform.area, planform.aspect_ratio, mid_sweep, planform.taper)
    mid_value = float(korn_wave_drag(mid, *point)[0])
    mdd = {
        label: float(
            get_model("korn_wave")
            .build(planform=wing, span_efficiency=1.0, zero_lift_drag=0.0)
            .drag_divergence_mach(FlightCondition(CL=cl, mach=number), wing)[0]
        )
        for label, wing in (("quarter", planform), ("mid", mid))
    }
    default_thickness = get_model("korn_wave").options["thickness_to_chord"]
    differences = [
        ("full-span mesh, uniform t/c", f"t/c {default_thickness:g}", reference, full),
        ("half-span mesh (symmetry=True)", f"t/c {default_thickness:g}", reference, half),
        (
            "spanwise t/c, area-weighted by OpenAeroStruct",
            f"t/c {ROOT_TIP_THICKNESS[0]:g} root to {ROOT_TIP_THICKNESS[1]:g} tip; korn_wave at {default_thickness:g}",
            reference,
            tapered,
        ),
        (
            "korn_wave at OpenAeroStruct's mean t/c",
            f"thickness_to_chord = {mean_thickness:.6f}",
            matched,
            tapered,
        ),
        (
            "mid-chord sweep in place of quarter-chord",
            f"{mid_sweep:.2f} deg instead of {planform.sweep:g} deg (korn_wave both; OpenAeroStruct uses c/4)",
            mid_value,
            full,
        ),
    ]
    write_csv(
        context.path("korn_oas_differences.csv"),
        ("Case", "Inputs", "korn_wave CDw (counts)", "OpenAeroStruct CDw (counts)", "OpenAeroStruct / korn_wave"),
        [(case, inputs, f"{1e4 * a:.4f}", f"{1e4 * b:.4f}", f"{b / a:.6f}") for case, inputs, a, b in differences],
    )
    write_text(
        context.path("korn_oas.inc"),
        [
            f"B738 wing ({wing_label(planform)}) as an OpenAeroStruct mesh of {OAS_SPANWISE_POINTS} stations "
            f"across the full span, uniform t/c {default_thickness:g}, Korn factor 0.95 in both codes; "
            f"{len(KORN_CL)} lift coefficients from {KORN_CL[0]:g} to {KORN_CL[-1]:g} and {len(mach)} Mach numbers "
            f"from {mach[0]:g} to {mach[-1]:g} ({int(rising.sum())} of the {rising.size} points above M_crit). "
            f"The largest difference in CDw over the grid is {difference.max():.1e} "
            f"(largest relative difference where there is wave drag: "
            f"{(difference[rising] / ours[rising]).max() if rising.any() else 0.0:.1e}); "
            "below M_crit both are exactly zero "
            f"at {int(np.sum((~rising) & (theirs == 0.0)))} of {int((~rising).sum())} points.",
            "",
            f"At CL {cl:g}, Mach {number:g}: the quarter-chord M_dd is {mdd['quarter']:.4f}, the mid-chord one "
            f"{mdd['mid']:.4f} (sweep {mid_sweep:.2f}°), so reading the equation with the mid-chord sweep would "
            f"raise the wave drag by a factor {mid_value / reference:.2f} here. OpenAeroStruct's area-weighted mean "
            f"of the spanwise t/c is {mean_thickness:.6f}; with that value korn_wave agrees with it again to "
            f"{abs(matched - tapered):.1e}.",
        ],
    )


def drag_divergence_mach(built: AerodynamicLoads, planform: TrapezoidalPlanform, cl: float) -> float:
    """The Mach number where dCD/dM = DRAG_DIVERGENCE_SLOPE, by bisection on the exact derivative."""
    low, high = 0.6, 0.9

    def slope(mach: float) -> float:
        return float(built.drag_gradients(cruise_condition(cl=cl, mach=mach), planform)["mach"][0])

    if not slope(low) < DRAG_DIVERGENCE_SLOPE < slope(high):
        raise SystemExit(f"dCD/dM = {DRAG_DIVERGENCE_SLOPE} is not bracketed by Mach {low}-{high} at CL {cl}")
    for _ in range(48):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if slope(middle) < DRAG_DIVERGENCE_SLOPE else (low, middle)
    return 0.5 * (low + high)


def section_drag_rise(context: Context) -> None:
    planform = b738_planform()
    lift = DRAG_RISE_CL[1:2] if context.quick else DRAG_RISE_CL
    divergence_cl = DRAG_DIVERGENCE_CL[2:3] if context.quick else DRAG_DIVERGENCE_CL
    mach = np.linspace(0.5, 0.88, 11 if context.quick else 77)
    arguments = {"planform": planform, "span_efficiency": 1.0, "zero_lift_drag": POLAR_ZERO_LIFT_DRAG}
    buildup, wave = get_model(BUILDUP), get_model(WAVE_COMPOSITE)
    built_buildup = buildup.build(**arguments, workspace=buildup.new_workspace())
    built_wave = wave.build(**arguments, workspace=wave.new_workspace())
    korn = get_model("korn_wave").build(**arguments)

    rows = []
    for cl in divergence_cl:
        korn_mdd = float(korn.drag_divergence_mach(FlightCondition(CL=cl, mach=0.0), planform)[0])
        composite_mdd = drag_divergence_mach(built_wave, planform, cl)
        cd = float(built_buildup.coefficients(cruise_condition(cl=cl, mach=composite_mdd), planform).CD[0])
        rows.append(
            (f"{cl:g}", f"{korn_mdd:.4f}", f"{composite_mdd:.4f}", f"{composite_mdd - korn_mdd:+.1e}", f"{cd:.5f}")
        )
    write_csv(
        context.path("drag_rise.csv"),
        (
            "CL",
            "M_dd, Korn equation",
            f"M_dd, {WAVE_COMPOSITE} (dCD/dM = 0.1)",
            "Difference",
            f"CD of {BUILDUP} at M_dd",
        ),
        rows,
    )

    figure, (ax_cd, ax_slope) = new_figure(2, height=4.2)
    for cl in lift:
        condition = cruise_condition(cl=np.full(len(mach), cl), mach=mach)
        cd = np.asarray(built_buildup.coefficients(condition, planform).CD, dtype=float)
        slope = np.asarray(built_buildup.drag_gradients(condition, planform)["mach"], dtype=float)
        (line,) = ax_cd.plot(mach, cd, label=f"CL {cl:g}")
        ax_slope.plot(mach, slope, color=line.get_color(), label=f"CL {cl:g}")
        mdd = drag_divergence_mach(built_wave, planform, cl)
        ax_cd.axvline(mdd, color=line.get_color(), linestyle=":", linewidth=0.8)
    ax_slope.axhline(DRAG_DIVERGENCE_SLOPE, color="black", linestyle="--", linewidth=0.8, label="dCD/dM = 0.1")
    for ax, label in ((ax_cd, "CD"), (ax_slope, "dCD/dM (exact)")):
        ax.set_xlabel("Mach")
        ax.set_ylabel(label)
        ax.grid(True, linewidth=0.3)
        ax.legend(fontsize="small")
    figure.suptitle(f"{BUILDUP}, B738 wing, CD0 {POLAR_ZERO_LIFT_DRAG:g}; dotted: M_dd of {WAVE_COMPOSITE}")
    figure.savefig(context.path("drag_rise.png"), dpi=120)
    write_text(
        context.path("drag_rise.inc"),
        [
            f"B738 wing ({wing_label(planform)}), CD0 {POLAR_ZERO_LIFT_DRAG:g}, altitude {CRUISE_ALTITUDE_M:.0f} m. "
            f"M_dd is where the exact dCD/dM of {WAVE_COMPOSITE} reaches {DRAG_DIVERGENCE_SLOPE:g} (bisection); "
            "the Korn column is the equation's own M_dd, where the wave drag alone has that slope. "
            "They differ by the slope the lattice's induced drag has of its own (Prandtl-Glauert), "
            f"at most {max(abs(float(row[3])) for row in rows):.1e} in Mach here.",
        ],
    )


def fly_buildup():
    """The b738_buildup case at NUM_NODES, kept as a Study to read CD0 and CL at cruise."""
    from importlib import resources

    from cdadt.adapter import Study

    path = str(resources.files("cdadt.cases").joinpath("b738_buildup.toml"))
    study = Study(load_case(path, settings=[f"mission.num_nodes={NUM_NODES}"]))
    result = study.run()
    if not result.converged:
        raise SystemExit(f"the {BUILDUP} mission did not converge: {result.message}")
    return study, result


def section_buildup_mission(context: Context) -> None:
    polar, lattice = fly_study("parabolic_polar"), fly_study("vortex_lattice")
    study, buildup = fly_buildup()
    rows = []
    for label, attribute, units in _QUANTITIES:
        values = [getattr(result, attribute) for result in (polar, lattice, buildup)]
        rows.append(
            (
                f"{label} ({units})",
                *(f"{value:.1f}" for value in values),
                f"{100.0 * relative(values[2], values[0]):+.2f} %",
                f"{100.0 * relative(values[2], values[1]):+.2f} %",
            )
        )
    write_csv(
        context.path("buildup_mission.csv"),
        ("Quantity", "parabolic_polar", "vortex_lattice", BUILDUP, "vs parabolic_polar", "vs vortex_lattice"),
        rows,
    )

    # The drag of each contribution at the middle cruise node of the buildup's own mission.
    problem, node = study.problem, NUM_NODES // 2
    cl = float(problem.get_val("mission.cruise.fltcond|CL")[node])
    mach = float(problem.get_val("mission.cruise.fltcond|M")[node])
    cd0 = float(problem.get_val("mission.cruise.zero_lift_drag.CD0")[node])
    planform = b738_planform()
    span_efficiency = float(load_case().aircraft_inputs()["ac|aero|polar|e"].value)
    condition = cruise_condition(cl=cl, mach=mach)
    model = study.model
    workspace = model.new_workspace()
    parts = {}
    for part, store in zip(model.parts(), workspace.parts, strict=True):
        built = part.build(planform=planform, span_efficiency=span_efficiency, zero_lift_drag=cd0, workspace=store)
        parts[part.model_name] = float(built.coefficients(condition, planform).CD[0]) - cd0
    workspace.close()
    polar_lift = cl**2 / (np.pi * span_efficiency * planform.aspect_ratio)
    breakdown = [
        ("CD0 (OpenConcept's parasite buildup, both)", cd0, cd0),
        (f"induced: CL²/(π e AR), e = {span_efficiency:g} | vortex lattice", polar_lift, parts["vortex_lattice"]),
        ("lift-dependent profile drag K CD0 CL²", 0.0, parts["viscous_lift"]),
        ("wave drag (Korn)", 0.0, parts["korn_wave"]),
    ]
    totals = (sum(row[1] for row in breakdown), sum(row[2] for row in breakdown))
    write_csv(
        context.path("buildup_breakdown.csv"),
        ("Contribution (counts)", "parabolic_polar", BUILDUP),
        [(label, f"{1e4 * a:.2f}", f"{1e4 * b:.2f}") for label, a, b in breakdown]
        + [("total", f"{1e4 * totals[0]:.2f}", f"{1e4 * totals[1]:.2f}")],
    )
    mdd = drag_divergence_mach(
        get_model(WAVE_COMPOSITE).build(
            planform=planform,
            span_efficiency=1.0,
            zero_lift_drag=cd0,
            workspace=get_model(WAVE_COMPOSITE).new_workspace(),
        ),
        planform,
        cl,
    )
    lattice_efficiency = cl**2 / (np.pi * planform.aspect_ratio * parts["vortex_lattice"])
    write_text(
        context.path("buildup_mission.inc"),
        [
            f"All three flown with {NUM_NODES} nodes per phase. The breakdown is at the middle cruise node of the "
            f"buildup's mission: CL {cl:.4f}, Mach {mach:.4f}, CD0 {cd0:.5f}. There the lattice's induced drag "
            f"corresponds to e = {lattice_efficiency:.3f} against the case's {span_efficiency:g}; the profile drag due "
            f"to lift recovers {100.0 * parts['viscous_lift'] / (polar_lift - parts['vortex_lattice']):.0f} % of the "
            f"gap, and the wave drag adds {1e4 * parts['korn_wave']:.2f} counts, the cruise Mach being "
            f"{mdd - mach:.3f} below the drag-divergence Mach of {WAVE_COMPOSITE} at this CL ({mdd:.4f}).",
            "",
            f"Wall time of the buildup mission: {buildup.wall_time_s:.1f} s.",
        ],
    )


# --------------------------------------------------------------------------- provenance


def section_provenance(context: Context) -> None:
    versions = []
    for distribution in (
        "cdadt",
        "cdadt-polar",
        "cdadt-openavl",
        "cdadt-buildup",
        "cdadt-oas",
        "openconcept",
        "openmdao",
        "optvl",
        "openaerostruct",
        "numpy",
    ):
        try:
            versions.append(f"{distribution} {metadata.version(distribution)}")
        except metadata.PackageNotFoundError:
            versions.append(f"{distribution} (not installed)")
    timings = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in context.timings.items())
    write_text(
        context.path("provenance.inc"),
        [
            f"Generated by ``docs/verification/generate.py{' --quick' if context.quick else ''}`` with "
            f"Python {platform.python_version()}, {', '.join(versions)}.",
            "",
            f"Time per section: {timings}; total {sum(context.timings.values()):.1f} s.",
        ],
    )


# --------------------------------------------------------------------------- optimize


def optimize_wing(model_name: str):
    from cdadt.adapter.optimize import OptimizationStudy
    from cdadt.cases import optimize_case_path

    study = OptimizationStudy(load_case(optimize_case_path(), model=model_name))
    with contextlib.redirect_stdout(io.StringIO()):
        result = study.optimize()
    if not result.success:
        raise SystemExit(f"the b738_wing optimization with {model_name} did not converge: {result.message}")
    if hasattr(study.workspace, "close"):
        study.workspace.close()  # type: ignore[union-attr]
    return result


def section_optimize(context: Context) -> None:
    from cdadt.adapter.optimize_plot import plot_planforms

    results = {name: optimize_wing(name) for name in OPTIMIZED_MODELS}
    first = results[OPTIMIZED_MODELS[0]]
    rows = []
    for name, report in first.design.items():
        units = f" ({report.units})" if report.units else ""
        rows.append(
            (
                f"{name}{units}",
                f"[{report.lower:g}, {report.upper:g}]",
                f"{report.initial:.4g}",
                *(f"{r.design[name].final:.4g}{_bound(r.design[name].active)}" for r in results.values()),
            )
        )
    rows.append(
        (
            f"{first.objective_name} ({first.objective_units})",
            "minimized",
            "",
            *(
                f"{r.objective_initial:,.1f} → {r.objective_final:,.1f} ({100.0 * r.objective_change:+.2f} %)"
                for r in results.values()
            ),
        )
    )
    for name, report in first.constraints.items():
        limits = [
            f"≥ {report.lower:g}" if report.lower is not None else "",
            f"≤ {report.upper:g}" if report.upper is not None else "",
        ]
        units = f" ({report.units})" if report.units else ""
        rows.append(
            (
                f"{name}{units}",
                ", ".join(text for text in limits if text),
                "",
                *(
                    f"{r.constraints[name].initial:.4g} → {r.constraints[name].final:.4g}"
                    f"{' (active)' if r.constraints[name].active else ''}"
                    for r in results.values()
                ),
            )
        )
    for label, attribute in (("MTOW (kg)", "mtow_kg"), ("OEW (kg)", "oew_kg")):
        rows.append(
            (
                label,
                "",
                "",
                *(
                    f"{getattr(r.baseline, attribute):,.1f} → {getattr(r.optimum, attribute):,.1f}"
                    for r in results.values()
                ),
            )
        )
    rows.append(
        (
            "iterations / mission evaluations / gradients",
            "",
            "",
            *(f"{r.iterations} / {r.mission_evaluations} / {r.gradient_evaluations}" for r in results.values()),
        )
    )
    rows.append(("KKT residual (relative)", "", "", *(f"{r.kkt_relative:.1e}" for r in results.values())))
    rows.append(("wall time (s)", "", "", *(f"{r.wall_time_s:.1f}" for r in results.values())))
    write_csv(context.path("optimize.csv"), ("Quantity", "Band or limit", "Start", *OPTIMIZED_MODELS), rows)

    figure, (ax,) = new_figure(1, width=9.0, height=5.0)
    styles = (
        {"color": "0.45", "linestyle": "--"},
        {"color": "tab:blue"},
        {"color": "tab:orange"},
        {"color": "tab:green"},
    )
    wings = [("start (B738)", first.planforms["initial"])]
    wings += [(f"{name} optimum", r.planforms["final"]) for name, r in results.items()]
    span = first.constraints.get("span")
    plot_planforms(ax, wings, span_limit=span.upper if span else None, styles=styles)
    ax.set_title("b738_wing: the start and the optima, top view to scale", fontsize="medium")
    figure.savefig(context.path("optimize.png"), dpi=120)

    polar, lattice, buildup = (results[name] for name in OPTIMIZED_MODELS)
    sweep = "ac|geom|wing|c4sweep"
    write_text(
        context.path("optimize.inc"),
        [
            f"All three runs start from the B738 wing and stop with SciPy's SLSQP reporting convergence: "
            f"``parabolic_polar`` after {polar.iterations} iterations ({polar.mission_evaluations} mission "
            f"evaluations, {polar.wall_time_s:.0f} s), ``vortex_lattice`` after {lattice.iterations} "
            f"({lattice.mission_evaluations}, {lattice.wall_time_s:.0f} s). Block fuel falls by "
            f"{-100.0 * polar.objective_change:.2f} % with the polar and by {-100.0 * lattice.objective_change:.2f} % "
            f"with the lattice, whose baseline already burns "
            f"{polar.objective_initial - lattice.objective_initial:,.0f} kg less. "
            f"The relative KKT residuals at the optima are {polar.kkt_relative:.1e} and {lattice.kkt_relative:.1e}.",
            "",
            f"With the drag buildup ``{OPTIMIZED_MODELS[2]}`` ({buildup.iterations} iterations), the wave drag "
            f"of ``korn_wave`` makes low sweep costly at Mach 0.78: the optimum sweep is "
            f"{buildup.design[sweep].final:.1f}° against {lattice.design[sweep].final:.1f}° for the inviscid "
            f"lattice alone, and block fuel falls by {-100.0 * buildup.objective_change:.2f} % "
            f"(KKT residual {buildup.kkt_relative:.1e}).",
        ],
    )


def _bound(active: str | None) -> str:
    return f" ({active} bound)" if active else ""


SECTIONS: dict[str, Callable[[Context], None]] = {
    "parity": section_parity,
    "gradients": section_gradients,
    "step_study": section_step_study,
    "mesh": section_mesh,
    "lattices": section_lattices,
    "polars": section_polars,
    "mach": section_mach,
    "korn_oas": section_korn_oas,
    "drag_rise": section_drag_rise,
    "buildup_mission": section_buildup_mission,
    "optimize": section_optimize,
    "provenance": section_provenance,
}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the missions, reduce every study (smoke test)")
    parser.add_argument("--output", type=Path, default=OUTPUT_DIR, help=f"output directory (default {OUTPUT_DIR})")
    args = parser.parse_args(argv)
    args.output.mkdir(parents=True, exist_ok=True)
    context = Context(output=args.output, quick=args.quick, written=[], timings={})
    for name, section in SECTIONS.items():
        if args.quick and name not in QUICK_SECTIONS:
            continue
        start = time.perf_counter()
        context.section = name
        with warnings.catch_warnings():
            # scipy's sparse-matrix deprecation notices from inside OpenConcept; not ours to fix.
            warnings.simplefilter("ignore", FutureWarning)
            section(context)
        context.timings[name] = time.perf_counter() - start
        print(f"{name}: {context.timings[name]:.1f} s", file=sys.stderr)
    for path in context.written:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
