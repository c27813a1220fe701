"""The sections on the models themselves: gradients, the step study, mesh and lattice convergence, polars, Mach.

Part of ``docs/verification/generate.py``, which imports it with this directory on the path.
"""

from __future__ import annotations

import numpy as np
from verification_common import (
    CRUISE_ALTITUDE_M,
    CRUISE_CL,
    CRUISE_MACH,
    LATTICE_DENSITIES,
    LATTICE_MODELS,
    MESH_DENSITIES,
    MESH_MACHS,
    POLAR_ZERO_LIFT_DRAG,
    QUICK_DENSITIES,
    QUICK_LATTICE_DENSITIES,
    QUICK_STEPS,
    SHIPPED_MODELS,
    STEP_STUDY_STEPS,
    Context,
    b738_planform,
    cruise_condition,
    new_figure,
    relative,
    say,
    wing_label,
    write_csv,
    write_text,
)
from verification_wave import BUILDUP

from cdadt.cases import load_case
from cdadt.conformance import GRADIENT_RTOL
from cdadt.conformance.derivative_checks import GradientError, gradient_errors
from cdadt.conformance.differences import RELATIVE_STEPS
from cdadt.conformance.panel import PANEL_SPAN_EFFICIENCY, PANEL_ZERO_LIFT_DRAG, PanelWing, panel_wings
from cdadt.models import FlightCondition
from cdadt.plugins import get_model, installed_models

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
        say(f"  gradients of {name} over the conformance panel ...")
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
        say(f"  step study of {name} ...")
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
    from cdadt_openavl.workspace import lattice_inputs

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
