"""The trimmed-flight section: the lattice's aerodynamic centre, trimmed totals, missions and optima.

Part of ``docs/verification/generate.py``, which imports it with this directory on the path.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from verification_common import NUM_NODES, Context, b738_planform, relative, say, write_csv, write_text
from verification_missions import _bound, optimize_wing
from verification_wave import BUILDUP

from cdadt.cases import load_case, parse_case, read_case_table

CENTRE_LIFTS = (0.3, 0.5, 0.7)
CENTRE_MACHS = (0.0, 0.78)
"""Where the lattice's aerodynamic centre is compared with AVL's neutral point of the wing alone."""

TOTALS_NODES = 3
"""Nodes per phase of the mission whose block-fuel totals are differenced (every step is a new lattice)."""

TOTALS_INPUTS = (
    "ac|geom|wing|S_ref",
    "ac|geom|wing|AR",
    "ac|geom|wing|c4sweep",
    "ac|geom|wing|taper",
    "ac|trim|cg_mac",
)
"""The wing's planform and the CG: the inputs of the trimmed block-fuel totals table."""

CAMBERED_POLAR = {"name": "parabolic_polar", "cm0": -0.02, "x_ac": 0.34}
"""The polar given a moment: a nose-down zero-lift moment and its aerodynamic centre aft of the quarter chord."""

TRIM_CG = 0.30
"""The CG of the trimmed missions, mean aerodynamic chords aft of the chord's leading edge (b738_trim.toml's)."""


def _case_path(name: str) -> Path:
    return Path(str(resources.files("cdadt.cases").joinpath(name)))


# --------------------------------------------------------------------------- aerodynamic centre


def _avl_neutral_points(planform: Any, mach: float, lifts: Sequence[float], density: tuple[int, int]) -> np.ndarray:
    """Return AVL's own neutral point of the wing alone at each lift coefficient (optvl's stability derivatives).

    In metres aft of the root's leading edge, AVL's reference point, solved by a solver of its own
    so that each CL constraint stays on it.
    """
    from cdadt_openavl.lattice import HalfWing, neutral_points
    from cdadt_openavl.workspace import lattice_inputs

    wing = HalfWing(**lattice_inputs(planform.area, planform.aspect_ratio, planform.sweep, planform.taper))
    return neutral_points(wing, mach, lifts, *density)


def aerodynamic_centre_rows() -> tuple[list[tuple[str, ...]], float]:
    """Return the rows of the aerodynamic-centre table and the largest difference (MAC)."""
    from cdadt.models import FlightCondition, TrapezoidalPlanform
    from cdadt_openavl import OpenAVLLoads

    planform = b738_planform()
    geometry = TrapezoidalPlanform.geometry(planform.area, planform.aspect_ratio, planform.sweep, planform.taper)
    density = (OpenAVLLoads.options["chordwise_panels"], OpenAVLLoads.options["spanwise_panels"])
    workspace = OpenAVLLoads.new_workspace()
    rows, worst = [], 0.0
    try:
        built = OpenAVLLoads.build(planform=planform, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)
        for mach in CENTRE_MACHS:
            lifts = np.array(CENTRE_LIFTS)
            slope = built.moment_gradients(FlightCondition(CL=lifts, mach=mach), planform)["CL"]
            centre = 0.25 - np.asarray(slope)  # MAC aft of the MAC's leading edge
            avl = (_avl_neutral_points(planform, mach, lifts, density) - geometry["mac_leading_edge"]) / geometry[
                "mean_aerodynamic_chord"
            ]
            for cl, ours, theirs in zip(lifts, centre, avl, strict=True):
                worst = max(worst, abs(ours - theirs))
                rows.append((f"{mach:g}", f"{cl:g}", f"{ours:.6f}", f"{theirs:.6f}", f"{ours - theirs:+.1e}"))
    finally:
        workspace.close()
    return rows, worst


# --------------------------------------------------------------------------- totals


def trimmed_totals_rows() -> tuple[list[tuple[str, ...]], float]:
    """Return the rows of the trimmed block-fuel totals table and the largest error (noise allowed for)."""
    from cdadt.adapter import Study
    from cdadt.adapter.totals_check import block_fuel_totals

    say(f"flying b738_trim at {TOTALS_NODES} nodes and differencing its block fuel ...")
    study = Study(load_case(_case_path("b738_trim.toml"), settings=[f"mission.num_nodes={TOTALS_NODES}"]))
    result = study.run()
    if not result.converged:
        raise SystemExit(f"the trimmed mission did not converge: {result.message}")
    problem = study.problem
    data, errors = block_fuel_totals(problem, TOTALS_INPUTS)
    rows, worst = [], 0.0
    for (_, name), entry in data.items():
        analytic = float(np.ravel(entry["J_fwd"] if "J_fwd" in entry else entry["J_rev"])[0])
        difference = float(np.ravel(entry["J_fd"])[0])
        error = errors[name]
        worst = max(worst, error)
        # the units of the input's source, which check_totals differentiates in
        source = problem.model.get_io_metadata(iotypes=("output",), includes=[name], metadata_keys=["units"])
        unit = next((meta["units"] for meta in source.values() if meta.get("units")), None)
        rows.append(
            (
                f"{name} ({unit})" if unit else name,
                f"{analytic:.8g}",
                f"{difference:.8g}",
                f"{abs(analytic - difference) / abs(difference):.1e}",
                f"{error:.1e}",
            )
        )
    order = {name: number for number, name in enumerate(TOTALS_INPUTS)}
    rows.sort(key=lambda row: order[row[0].split(" ")[0]])
    if hasattr(study.workspace, "close"):
        study.workspace.close()  # type: ignore[union-attr]
    return rows, worst


# --------------------------------------------------------------------------- missions

MISSION_MODELS: dict[str, tuple[str | None, Mapping[str, Any] | None]] = {
    "parabolic_polar (cm0 -0.02, x_ac 0.34)": (None, CAMBERED_POLAR),
    "vortex_lattice": (None, {"name": "vortex_lattice"}),
    BUILDUP: ("b738_buildup.toml", None),
}
"""Column label: the case file (default b738.toml) and the model table replacing its own, if any."""


def fly(label: str, case_file: str | None, model: Mapping[str, Any] | None, trimmed: bool):
    """Fly the B738 at NUM_NODES with ``model`` (named ``label``), trimmed at TRIM_CG or not; return the StudyResult."""
    from cdadt.adapter import Study

    table = read_case_table(_case_path(case_file) if case_file else None)
    if model is not None:
        table["model"] = dict(model)
    table.setdefault("mission", {})["num_nodes"] = NUM_NODES
    if trimmed:
        table["trim"] = {"cg": TRIM_CG}
    name = label
    say(f"flying the B738 with {name}{' trimmed' if trimmed else ''} at {NUM_NODES} nodes ...")
    result = Study(parse_case(table, f"{'trimmed' if trimmed else 'untrimmed'}.toml")).run()
    if not result.converged:
        raise SystemExit(f"the {name} mission{' trimmed' if trimmed else ''} did not converge: {result.message}")
    return result


def mission_rows() -> tuple[list[tuple[str, ...]], dict[str, tuple[Any, Any]]]:
    """Return the rows of the trimmed-against-untrimmed table and the results, by column label."""
    flown = {label: (fly(label, *spec, False), fly(label, *spec, True)) for label, spec in MISSION_MODELS.items()}
    rows: list[tuple[str, ...]] = []
    for label, attribute, units in (("Block fuel", "block_fuel_kg", "kg"), ("TOFL", "tofl_m", "m")):
        rows.append((f"{label}, untrimmed ({units})", *(f"{getattr(u, attribute):.1f}" for u, _ in flown.values())))
        rows.append((f"{label}, trimmed ({units})", *(f"{getattr(t, attribute):.1f}" for _, t in flown.values())))
        rows.append(
            (
                f"{label}, change",
                *(
                    f"{100.0 * relative(getattr(t, attribute), getattr(u, attribute)):+.2f} %"
                    for u, t in flown.values()
                ),
            )
        )
    trims = [trimmed.trim for _, trimmed in flown.values()]
    rows.append(("Trim drag at mid-cruise (counts)", *(f"{trim['trim_drag_counts']:.2f}" for trim in trims)))
    rows.append(("Static margin, minimum (MAC)", *(f"{trim['static_margin']:.4f}" for trim in trims)))
    rows.append(("Neutral point there (MAC)", *(f"{trim['neutral_point_mac']:.4f}" for trim in trims)))
    rows.append(
        ("Tail CL, flight phases", *(f"{trim['tail_CL'][0]:.4f} to {trim['tail_CL'][1]:.4f}" for trim in trims))
    )
    return rows, flown


# --------------------------------------------------------------------------- optima


def _active_constraints(result: Any) -> list[str]:
    return [name for name, report in result.constraints.items() if report.active]


def optimum_rows(untrimmed: Any, trimmed: Any) -> list[tuple[str, ...]]:
    """Return the rows of the side-by-side table of the untrimmed and the trimmed optimum."""
    results = (untrimmed, trimmed)
    rows: list[tuple[str, ...]] = []
    for name, report in trimmed.design.items():
        units = f" ({report.units})" if report.units else ""
        cells = []
        for result in results:
            if name in result.design:
                design = result.design[name]
                cells.append(f"{design.initial:.4g} → {design.final:.4g}{_bound(design.active)}")
            else:
                cells.append("not a design variable")
        rows.append((f"{name}{units}", f"[{report.lower:g}, {report.upper:g}]", *cells))
    rows.append(
        (
            f"{trimmed.objective_name} ({trimmed.objective_units})",
            "minimized",
            *(
                f"{r.objective_initial:,.1f} → {r.objective_final:,.1f} ({100.0 * r.objective_change:+.2f} %)"
                for r in results
            ),
        )
    )
    for name, report in trimmed.constraints.items():
        limits = [
            f"≥ {report.lower:g}" if report.lower is not None else "",
            f"≤ {report.upper:g}" if report.upper is not None else "",
        ]
        units = f" ({report.units})" if report.units else ""
        cells = []
        for result in results:
            if name in result.constraints:
                constraint = result.constraints[name]
                cells.append(
                    f"{constraint.initial:.4g} → {constraint.final:.4g}{' (active)' if constraint.active else ''}"
                )
            else:
                cells.append("not constrained")
        rows.append((f"{name}{units}", ", ".join(text for text in limits if text), *cells))
    trim = trimmed.optimum.trim
    rows.append(("trim drag at mid-cruise (counts)", "", "untrimmed", f"{trim['trim_drag_counts']:.2f}"))
    rows.append(("tail CL, flight phases", "", "untrimmed", f"{trim['tail_CL'][0]:.4f} to {trim['tail_CL'][1]:.4f}"))
    rows.append(
        (
            "iterations / mission evaluations / gradients",
            "",
            *(f"{r.iterations} / {r.mission_evaluations} / {r.gradient_evaluations}" for r in results),
        )
    )
    rows.append(("KKT residual (relative)", "", *(f"{r.kkt_relative:.1e}" for r in results)))
    rows.append(("wall time (s)", "", *(f"{r.wall_time_s:.1f}" for r in results)))
    return rows


def optimum_sentences(untrimmed: Any, trimmed: Any) -> list[str]:
    """Return what the two optima show, in words built from their numbers."""
    sweep, cg = "ac|geom|wing|c4sweep", "ac|trim|cg_mac"

    def moved(result: Any) -> str:
        design = result.design[sweep]
        where = f"its {design.active} bound" if design.active else "inside its band"
        return f"from {design.initial:.1f}° to {design.final:.1f}° ({where})"

    def listed(names: list[str]) -> str:
        return ", ".join(f"``{name}``" for name in names) if names else "none"

    margin = trimmed.constraints.get("static_margin")
    return [
        f"Untrimmed, the sweep goes {moved(untrimmed)}; trimmed, {moved(trimmed)}. "
        f"The CG goes from {trimmed.design[cg].initial:.3f} to {trimmed.design[cg].final:.3f} MAC"
        f"{_bound(trimmed.design[cg].active)}, where the static margin is {margin.final:.4f} MAC against its "
        f"lower limit {margin.lower:g}{' (active)' if margin.active else ''}.",
        "",
        f"Active constraints untrimmed: {listed(_active_constraints(untrimmed))}; trimmed: "
        f"{listed(_active_constraints(trimmed))}. Block fuel at the optimum: {untrimmed.objective_final:,.1f} kg "
        f"untrimmed, {trimmed.objective_final:,.1f} kg trimmed (from {trimmed.objective_initial:,.1f} kg trimmed "
        f"at the B738 wing and CG {trimmed.design[cg].initial:.2f}).",
    ]


# --------------------------------------------------------------------------- the section


def section_trim(context: Context) -> None:
    """Write the trimmed-flight section's tables and sentences."""
    say("the lattice's aerodynamic centre against AVL's neutral point ...")
    centre, centre_worst = aerodynamic_centre_rows()
    write_csv(
        context.path("trim_centre.csv"),
        ("Mach", "CL", "vortex_lattice (MAC)", "AVL neutral point (MAC)", "Difference (MAC)"),
        centre,
    )
    totals, totals_worst = trimmed_totals_rows()
    write_csv(
        context.path("trim_totals.csv"),
        ("Input", "Analytic (kg per unit)", "Central difference", "Relative difference", "Error, noise allowed"),
        totals,
    )
    missions, _ = mission_rows()
    write_csv(context.path("trim_missions.csv"), ("Quantity", *MISSION_MODELS), missions)

    from cdadt.cases import optimize_case_path

    untrimmed = optimize_wing("vortex_lattice")
    trimmed = optimize_wing("vortex_lattice", _case_path("b738_trim_wing.toml"))
    write_csv(
        context.path("trim_optimize.csv"),
        ("Quantity", "Band or limit", optimize_case_path().stem, "b738_trim_wing"),
        optimum_rows(untrimmed, trimmed),
    )
    from cdadt.adapter.totals_check import TOTALS_STEP

    write_text(
        context.path("trim.inc"),
        [
            f"The aerodynamic centre and AVL's neutral point differ by at most {centre_worst:.1e} MAC "
            f"over the {len(centre)} points. The block-fuel totals of the trimmed mission are differenced at "
            f"{TOTALS_NODES} nodes per phase with a relative step of {TOTALS_STEP:g}; the largest error, the "
            f"difference's noise allowed for, is {totals_worst:.1e}. The missions of the trimmed-against-untrimmed "
            f"table are flown at {NUM_NODES} nodes per phase with the CG at {TRIM_CG:g} MAC.",
        ],
    )
    write_text(context.path("trim_optimize.inc"), optimum_sentences(untrimmed, trimmed))
