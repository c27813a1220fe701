"""The sections that fly missions: parity with OpenConcept, the buildup mission, the optimizations.

Part of ``docs/verification/generate.py``, which imports it with this directory on the path.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import numpy as np
from verification_common import (
    NUM_NODES,
    OPTIMIZED_MODELS,
    PARITY_QUANTITIES,
    Context,
    b738_planform,
    cruise_condition,
    fly_reference,
    fly_study,
    new_figure,
    relative,
    say,
    write_csv,
    write_text,
)
from verification_wave import BUILDUP, WAVE_COMPOSITE, drag_divergence_mach

from cdadt.cases import load_case
from cdadt.plugins import get_model, installed_models


def section_parity(context: Context) -> None:
    from cdadt.adapter.mission.analysis import BLOCK_FUEL, MTOW, OEW, TOFL, TOTAL_FUEL

    paths = {"MTOW": MTOW, "OEW": OEW, "Block fuel": BLOCK_FUEL, "Total fuel": TOTAL_FUEL, "TOFL": TOFL}
    reference = fly_reference()
    polar = fly_study("parabolic_polar")
    lattice = fly_study("vortex_lattice")

    parity_rows, lattice_rows, worst = [], [], (0.0, "")
    for label, attribute, units in PARITY_QUANTITIES:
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
        # An increment is not an aircraft's drag: a mission refuses it alone (its ROLE).
        if record.status == "ok" and record.role == "complete" and record.model_name not in flown:
            from cdadt.adapter import Study

            say(f"flying the B738 case with {record.model_name} at {NUM_NODES} nodes ...")
            case = load_case(model=record.model_name, settings=[f"mission.num_nodes={NUM_NODES}"])
            flown[record.model_name] = Study(case, progress=lambda line: say(f"  {line}")).run()
    names = sorted(flown)

    def cell(name: str, attribute: str) -> str:
        # A model that does not close the mission is reported, not fatal.
        return f"{getattr(flown[name], attribute):.1f}" if flown[name].converged else "not converged"

    write_csv(
        context.path("missions.csv"),
        ("Quantity", *names),
        [
            *(
                (f"{label} ({units})", *(cell(n, attribute) for n in names))
                for label, attribute, units in PARITY_QUANTITIES
            ),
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
    for label, attribute, units in PARITY_QUANTITIES:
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


# --------------------------------------------------------------------------- optimize


def optimize_wing(model_name: str, path: Path | None = None):
    """Run the optimization case ``path`` (default the shipped ``b738_wing``) with ``model_name``."""
    from cdadt.adapter.drivers.optimize import OptimizationStudy
    from cdadt.cases import optimize_case_path

    path = path or optimize_case_path()
    say(f"optimizing the {path.stem} with {model_name} ...")
    study = OptimizationStudy(
        load_case(path, model=model_name),
        progress=lambda line: say(f"  {line}"),
        on_evaluation=lambda evaluation: say(f"  evaluation {evaluation.number}: {evaluation.objective:,.3f}"),
    )
    with contextlib.redirect_stdout(io.StringIO()):
        result = study.optimize()
    if not result.success:
        raise SystemExit(f"the {path.stem} optimization with {model_name} did not converge: {result.message}")
    if hasattr(study.workspace, "close"):
        study.workspace.close()  # type: ignore[union-attr]
    return result


def section_optimize(context: Context) -> None:
    from cdadt.adapter.plots.optimization import plot_planforms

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

    figure, (ax,) = new_figure(1, width=9.0, height=4.4)
    styles = (
        {"color": "0.45", "linestyle": "--"},
        {"color": "tab:blue"},
        {"color": "tab:orange"},
        {"color": "tab:green"},
    )
    wings = [("start (B738)", first.planforms["initial"])]
    wings += [(f"{name} optimum", r.planforms["final"]) for name, r in results.items()]
    span = first.constraints.get("span")
    plot_planforms(ax, wings, span_limit=span.upper if span else None, styles=styles, legend_columns=3)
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
