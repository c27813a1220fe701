"""The sections on the drag buildup's wave drag: korn_wave against OpenAeroStruct, the drag rise.

Part of ``docs/verification/generate.py``, which imports it with this directory on the path.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from verification_common import (
    CRUISE_ALTITUDE_M,
    POLAR_ZERO_LIFT_DRAG,
    Context,
    b738_planform,
    cruise_condition,
    new_figure,
    wing_label,
    write_csv,
    write_text,
)

from cdadt.models import AerodynamicLoads, FlightCondition, TrapezoidalPlanform
from cdadt.plugins import get_model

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
