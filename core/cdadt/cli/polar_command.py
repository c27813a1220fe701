"""``cdadt polar``: the drag polars of installed models on one wing, side by side.

A model author's first question is how their model compares with the shipped ones. Each model
is built on one wing with ``CD0 = 0``, so the drag shown is the lift-dependent part, and the
span efficiency is ``e = CL^2 / (pi AR CD)``. With ``--json`` each model that offers moment
gradients also reports its aerodynamic centre at every CL, ``0.25 - dCm/dCL`` mean aerodynamic
chords aft of the chord's leading edge: the model's local derivative there, not a line through
its moments. Only :mod:`cdadt.models`, :mod:`cdadt.plugins` and :mod:`cdadt.cases` are used: no
OpenMDAO, no mission. Exit status: 0 when every model evaluated, 1 otherwise (the others are
still shown).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Any

from cdadt.cli._output import checked

CL_GRID = tuple(round(0.1 * i, 1) for i in range(11))
"""Lift coefficients the polars are evaluated at."""

MAX_MACH = 5.0
"""The highest Mach number offered to the models: beyond it the dynamic pressure of the ISA
cruise point is no flight condition of an aircraft (and 1e308 overflows it)."""

# ISA (troposphere and lower stratosphere), enough to turn the case's cruise EAS into Mach.
_GAS_CONSTANT = 287.053  # J/(kg K)
_GAMMA = 1.4
_SEA_LEVEL_DENSITY = 1.225  # kg/m^3
_KNOT = 0.514444  # m/s
_FOOT = 0.3048  # m


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``polar`` subcommand."""
    parser = subparsers.add_parser(
        "polar",
        help="compare the drag polars and span efficiency of installed models on one wing",
        description="Evaluate installed loads models on one wing at one Mach number (CD0 = 0) and show their "
        "lift-dependent drag and span efficiency side by side. Default: every installed complete model "
        "(an increment, such as korn_wave, only when named), the B738 case's wing and cruise point.",
    )
    parser.add_argument(
        "models", nargs="*", metavar="MODEL", help="model_name to compare (default: all installed complete models)"
    )
    parser.add_argument(
        "--wing",
        metavar="S,AR,SWEEP,TAPER",
        help="area [m^2], aspect ratio, quarter-chord sweep [deg] and taper ratio (default: the B738 case's wing)",
    )
    parser.add_argument(
        "--mach",
        type=checked("--mach", _number),
        metavar="M",
        help="Mach number (default: the B738 case's cruise Mach)",
    )
    parser.add_argument(
        "--e",
        dest="span_efficiency",
        type=checked("--e", _number),
        metavar="E",
        help="span efficiency offered to models that take it as an input (default: the B738 case's)",
    )
    parser.add_argument("--plot", metavar="FILE", help="also draw CD and e against CL to FILE (.png, .pdf, .svg)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.set_defaults(func=run, refusal=refusal)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None


def refusal(args: argparse.Namespace, error: str) -> dict[str, Any]:
    """Return the JSON document of a polar that could not be evaluated: no wing, no models, the error."""
    keys = ("wing", "mach", "altitude_m", "dynamic_pressure_pa", "span_efficiency_input", "CD0", "CL", "models")
    return {**dict.fromkeys(keys), "error": error}


def run(args: argparse.Namespace) -> int:
    """Evaluate the models and report; return the exit status."""
    from cdadt.models import FlightCondition, TrapezoidalPlanform
    from cdadt.plugins import get_model, installed_models

    if args.plot is not None:
        _check_plot_target(args.plot)
    defaults = _case_defaults()
    wing_numbers = _parse_wing(args.wing) if args.wing else defaults["wing"]
    planform = TrapezoidalPlanform(*wing_numbers)
    mach = defaults["mach"] if args.mach is None else args.mach
    if not (math.isfinite(mach) and mach >= 0.0):
        raise ValueError(f"--mach must be a finite number >= 0, got {mach}")
    if mach > MAX_MACH:
        raise ValueError(f"--mach must be at most {MAX_MACH:g}, got {mach:g} (no loads model here is hypersonic)")
    span_efficiency = defaults["span_efficiency"] if args.span_efficiency is None else args.span_efficiency
    if not (math.isfinite(span_efficiency) and span_efficiency > 0.0):
        raise ValueError(f"--e must be a finite number > 0, got {span_efficiency}")
    from cdadt.cases.limits import AIRCRAFT_LIMITS

    problem = AIRCRAFT_LIMITS["ac|aero|polar|e"].problem("--e", span_efficiency)
    if problem:
        raise ValueError(problem)
    altitude = defaults["altitude_m"]
    _, pressure = _atmosphere(altitude)
    condition = FlightCondition(
        CL=CL_GRID, mach=mach, altitude=altitude, dynamic_pressure=0.5 * _GAMMA * pressure * mach**2
    )

    # By default the complete models: an increment's drag is a term of a buildup, not a polar.
    names = list(dict.fromkeys(args.models)) or [
        r.model_name
        for r in installed_models()
        if r.status == "ok" and getattr(r.model_class, "ROLE", "complete") == "complete"
    ]
    if not names:
        raise ValueError("no loads models are installed (pip install cdadt-polar, for one)")
    results = {
        name: _evaluate(get_model(name), planform, condition, span_efficiency, centre=args.json) for name in names
    }

    if args.json:
        args.output.document({**_document(planform, condition, span_efficiency, results), "error": None}, indent=2)
    else:
        _print_table(planform, mach, altitude, span_efficiency, results)
    for name, result in results.items():
        if result["error"] is not None:
            print(f"cdadt: {name}: {result['error']}", file=sys.stderr)
    if args.plot is not None:
        _plot(args.plot, planform, mach, altitude, results)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0 if all(result["error"] is None for result in results.values()) else 1


def _parse_wing(text: str) -> tuple[float, float, float, float]:
    parts = text.split(",")
    try:
        numbers = tuple(float(part) for part in parts)
    except ValueError:
        numbers = ()
    if len(numbers) != 4 or not all(math.isfinite(x) for x in numbers):
        raise ValueError(
            f"--wing must be four numbers S,AR,SWEEP,TAPER (area m^2, aspect ratio, sweep deg, taper), got {text!r}"
        )
    return numbers  # type: ignore[return-value]


def _case_defaults() -> dict[str, Any]:
    """Return the shipped B738 case's wing, span efficiency, cruise altitude and cruise Mach."""
    from cdadt.cases import load_case

    case = load_case()
    inputs = case.aircraft_inputs()

    def value(key: str) -> float:
        # the shipped case states these in the analysis units (m^2, deg); bare numbers
        return float(inputs[key].value)

    wing = tuple(value(f"ac|geom|wing|{k}") for k in ("S_ref", "AR", "c4sweep", "taper"))
    altitude = case.mission.cruise_altitude_ft * _FOOT
    temperature, pressure = _atmosphere(altitude)
    density = pressure / (_GAS_CONSTANT * temperature)
    true_airspeed = case.mission.phases["cruise"].eas_kn[0] * _KNOT * math.sqrt(_SEA_LEVEL_DENSITY / density)
    mach = true_airspeed / math.sqrt(_GAMMA * _GAS_CONSTANT * temperature)
    return {
        "wing": wing,
        "span_efficiency": value("ac|aero|polar|e"),
        "altitude_m": altitude,
        "mach": round(mach, 3),
    }


def _atmosphere(altitude_m: float) -> tuple[float, float]:
    """ISA temperature [K] and pressure [Pa] up to 20 km."""
    if altitude_m <= 11000.0:
        temperature = 288.15 - 0.0065 * altitude_m
        return temperature, 101325.0 * (temperature / 288.15) ** 5.25588
    return 216.65, 22632.06 * math.exp(-9.80665 * (altitude_m - 11000.0) / (_GAS_CONSTANT * 216.65))


def _evaluate(
    model: Any, planform: Any, condition: Any, span_efficiency: float, centre: bool = False
) -> dict[str, Any]:
    """CD and e of one model at every CL of the grid (and, if ``centre``, its aerodynamic centre), or its error."""
    import numpy as np

    workspace = model.new_workspace()
    try:
        loads = model.build(planform=planform, span_efficiency=span_efficiency, zero_lift_drag=0.0, workspace=workspace)
        cd = np.asarray(loads.coefficients(condition, planform).CD, dtype=float)
        centres = _aerodynamic_centre(model, loads, condition, planform) if centre else None
    except Exception as exc:  # a model's failure is reported in its column, not fatal to the others
        failed: dict[str, Any] = {"CD": None, "e": None, "error": f"{type(exc).__name__}: {exc}"}
        return {**failed, "aerodynamic_center": None} if centre else failed
    finally:
        close = getattr(workspace, "close", None)
        if callable(close):
            close()
    cl = np.asarray(condition.CL, dtype=float)
    result: dict[str, Any]
    if getattr(model, "ROLE", "complete") != "complete":  # no induced drag: CL²/(π AR CD) is no span efficiency
        result = {"CD": [float(x) for x in cd], "e": [None] * len(cd), "error": None}
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            e = cl**2 / (math.pi * planform.aspect_ratio * cd)
        result = {
            "CD": [float(x) for x in cd],
            "e": [float(x) if c > 0.0 and math.isfinite(x) else None for c, x in zip(cl, e, strict=True)],
            "error": None,
        }
    if centre:
        result["aerodynamic_center"] = centres
    return result


def _aerodynamic_centre(model: Any, loads: Any, condition: Any, planform: Any) -> list[float] | None:
    """Return ``0.25 - dCm/dCL`` at every CL, or ``None`` for a model without moment gradients.

    Cm is about the quarter chord of the mean aerodynamic chord, so the point about which it does
    not change with lift lies ``dCm/dCL`` chords ahead of it. A model whose Cm does not depend on
    CL has its centre at the quarter chord.
    """
    import numpy as np

    from cdadt.models.contract import moment_support_problem

    if moment_support_problem(model):
        return None
    if "CL" not in model.MOMENT_DEPENDS_ON:
        return [0.25] * len(condition)
    slope = np.asarray(loads.moment_gradients(condition, planform)["CL"], dtype=float)
    return [float(0.25 - x) for x in np.broadcast_to(slope, (len(condition),))]


def _document(planform: Any, condition: Any, span_efficiency: float, results: dict[str, Any]) -> dict[str, Any]:
    return {
        "wing": {
            "area_m2": planform.area,
            "AR": planform.aspect_ratio,
            "sweep_deg": planform.sweep,
            "taper": planform.taper,
        },
        "mach": float(condition.mach[0]),
        "altitude_m": float(condition.altitude[0]),
        "dynamic_pressure_pa": float(condition.dynamic_pressure[0]),
        "span_efficiency_input": span_efficiency,
        "CD0": 0.0,
        "CL": list(CL_GRID),
        "models": results,
    }


def _print_table(planform: Any, mach: float, altitude: float, span_efficiency: float, results: dict) -> None:
    from cdadt.cli._table import format_table

    print(
        f"wing S {planform.area:g} m^2, AR {planform.aspect_ratio:g}, sweep {planform.sweep:g} deg, "
        f"taper {planform.taper:g}; Mach {mach:g} at {altitude:.0f} m; CD0 = 0; "
        f"e offered {span_efficiency:g} (e shown = CL^2 / (pi AR CD))"
    )
    good = [name for name, result in results.items() if result["error"] is None]
    headers = ["CL"] + [f"{h} {name}" for name in good for h in ("CD", "e")]
    rows = []
    for i, cl in enumerate(CL_GRID):
        row: list[object] = [f"{cl:.1f}"]
        for name in good:
            e = results[name]["e"][i]
            row += [f"{results[name]['CD'][i]:.6f}", "-" if e is None else f"{e:.4f}"]
        rows.append(row)
    if good:
        print(format_table(headers, rows))


def _check_plot_target(path: str) -> None:
    """Refuse an unwritable path or unknown format before any model runs."""
    suffix = os.path.splitext(path)[1].lower().lstrip(".")
    if suffix not in ("png", "pdf", "svg"):
        raise ValueError(f"--plot {path!r}: the file name must end in .png, .pdf or .svg")
    if os.path.exists(path) and not os.path.isfile(path):
        raise ValueError(f"--plot {path!r} exists and is not a regular file (a directory, device, FIFO or socket)")
    directory = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(directory) or not os.access(directory, os.W_OK):
        raise ValueError(f"--plot {path!r}: cannot write to {directory!r}")


def _plot(path: str, planform: Any, mach: float, altitude: float, results: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot

    figure, (drag_axes, efficiency_axes) = pyplot.subplots(1, 2, figsize=(10, 4), layout="constrained")
    for name, result in results.items():
        if result["error"] is not None:
            continue
        drag_axes.plot(result["CD"], CL_GRID, marker="o", markersize=3, label=name)
        points = [(cl, e) for cl, e in zip(CL_GRID, result["e"], strict=True) if e is not None]
        if points:
            efficiency_axes.plot(*zip(*points, strict=True), marker="o", markersize=3, label=name)
    drag_axes.set(xlabel="CD (CD0 = 0)", ylabel="CL", title="drag polar")
    efficiency_axes.set(xlabel="CL", ylabel="e = CL² / (π AR CD)", title="span efficiency")
    for axes in (drag_axes, efficiency_axes):
        axes.grid(True, linewidth=0.3)
        if axes.get_legend_handles_labels()[0]:
            axes.legend(fontsize="small")
    figure.suptitle(
        f"S {planform.area:g} m², AR {planform.aspect_ratio:g}, sweep {planform.sweep:g}°, "
        f"taper {planform.taper:g}; Mach {mach:g} at {altitude:,.0f} m"
    )
    figure.savefig(path, dpi=120)
    pyplot.close(figure)
