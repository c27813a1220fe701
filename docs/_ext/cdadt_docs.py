"""Reference tables generated from the code at build time, so the docs cannot drift from it.

``.. cdadt-cli::``
    Every ``cdadt`` subcommand, argument and option, read from :func:`cdadt.cli.build_parser`.
``.. cdadt-models::``
    The installed models, their ``DRAG_DEPENDS_ON`` and their options with defaults.
``.. cdadt-scaffold:: FILE``
    One file exactly as ``cdadt new-model my_polar`` writes it.
``.. cdadt-case-keys:: SECTION``
    Every case-file key with its units and default, read from :mod:`cdadt.cases` (the
    dataclass defaults, the aircraft inputs and the shipped ``b738.toml``). The descriptions
    live here; a key the code has and this file does not describe (or the reverse) stops the
    build, so a new key cannot ship undocumented.
"""

from __future__ import annotations

import argparse
from dataclasses import fields
from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.directives.code import container_wrapper
from sphinx.errors import ExtensionError
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles

# ---------------------------------------------------------------------------------------------
# CLI


def _option_label(action: argparse.Action) -> str:
    if not action.option_strings:
        name = action.metavar or action.dest
        return f"``{name}``"
    takes_value = action.nargs != 0
    metavar = action.metavar or action.dest.upper()
    return ", ".join(f"``{flag} {metavar}``" if takes_value else f"``{flag}``" for flag in action.option_strings)


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, [], argparse.SUPPRESS):
        return ""
    return f"``{action.default!r}``" if isinstance(action.default, str) else f"``{action.default}``"


def _arguments_table(parser: argparse.ArgumentParser) -> list[str]:
    skipped = (argparse._SubParsersAction, argparse._HelpAction)
    actions = [a for a in parser._actions if not isinstance(a, skipped)]
    rows = []
    for action in actions:
        meaning = (action.help or "").replace("`", "``").replace("````", "``")
        if isinstance(action, argparse._AppendAction) and "repeatable" not in meaning:
            meaning += " (repeatable)"
        rows.append((_option_label(action), meaning, _default(action)))
    return _table(("argument", "meaning", "default"), rows, "30 50 20") if rows else []


def cli_reference() -> list[str]:
    """Return reStructuredText for the ``cdadt`` parser and each subcommand."""
    from cdadt.cli import build_parser

    parser = build_parser()
    (subparsers,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    helps = {choice.dest: choice.help for choice in subparsers._choices_actions}
    lines = [".. code-block:: text", ""]
    lines += [f"   {line}" for line in parser.format_usage().strip().splitlines()]
    lines += ["", parser.description or "", "", *_arguments_table(parser), ""]
    for name, sub in subparsers.choices.items():
        title = f"cdadt {name}"
        lines += [f".. _cli-{name}:", "", title, "-" * len(title), ""]
        lines += [sub.description or (helps.get(name) or "").capitalize() + ".", ""]
        lines += [".. code-block:: text", ""]
        lines += [f"   {line}" for line in sub.format_usage().strip().splitlines()]
        lines += ["", *_arguments_table(sub), ""]
    return lines


# ---------------------------------------------------------------------------------------------
# Case files

TOP_LEVEL = {
    "title": "Free text shown in the ``--plot`` figure's title. Default empty.",
    "model": "Which loads model to fly, and its options (see :ref:`case-model`).",
    "mission": "The mission profile (see :ref:`case-mission`).",
    "solver": "The mission's Newton solver (see :ref:`case-solver`).",
    "aircraft": "Every aircraft input (see :ref:`case-aircraft`). Default: the shipped B738 data.",
    "overrides": "Aircraft inputs replacing some of ``[aircraft]`` (see :ref:`case-overrides`).",
    "optimize": "Objective, design bands, constraints and driver of ``cdadt optimize`` (see :ref:`case-optimize`).",
    "sweep": "What ``cdadt sweep`` varies and how (see :ref:`case-sweep`); ignored by ``cdadt run``.",
}

OPTIMIZE_CONSTRAINTS = {
    "tofl": "Balanced field length.",
    "span": "Wing span, √(S_ref·AR).",
    "block_fuel": "Fuel from brake release to the end of the descent (when not the objective).",
    "total_fuel": "Fuel including reserves and loiter (when not the objective).",
    "mtow": "Maximum takeoff weight (when not the objective).",
    "oew": "Operating empty weight (when not the objective).",
    "static_margin": (
        "A trimmed case's static margin (mean aerodynamic chords) at every node of every flight phase, "
        "at the aft CG of a range."
    ),
    "tail_CL": "A trimmed case's tail lift coefficient (on the tail's own area) at every node: its authority.",
}

OPTIMIZE_DRIVER = {
    "optimizer": "``SLSQP`` or ``trust-constr``, SciPy's, through OpenMDAO's ``ScipyOptimizeDriver``.",
    "maxiter": "Optimizer iterations; a positive integer.",
    "tol": "The optimizer's convergence tolerance (on the scaled problem); positive.",
    "design_scaling": "``band``: each design variable runs over [0, 1] across its band; ``none``: its own units.",
    "objective_ref": "The objective's reference (kg): the optimizer sees objective / objective_ref.",
}

SWEEP = {
    "design": "``full_factorial`` (every combination of the levels), ``lhs`` (a Latin hypercube of "
    "``samples`` points in the bands' boxes) or ``list`` (the i-th value of every variable together).",
    "bands": "``[sweep.vary]``: one band per swept aircraft input, keyed by its name (see below).",
    "samples": "Points of a Latin hypercube (``lhs`` only; ``--samples lhs:N``).",
    "seed": "Random seed of a Latin hypercube (``lhs`` only); without one the drawn points are still recorded.",
    "result": "What ``--plot`` shows: ``mtow_kg``, ``oew_kg``, ``block_fuel_kg``, ``total_fuel_kg``, "
    "``tofl_m`` or ``span_m``.",
    "record": "The OpenMDAO record written (``--record``); its run segments go to ``RECORD.parts/``.",
    "limits": "``[sweep.limits]``: ``tofl_m`` and ``span_m``, the largest feasible balanced field length and span.",
    "warm_start": "Start each point from the converged state of the nearest point its rank has flown (cold if "
    "that fails); ``false`` (or ``--cold``) flies every point from the cold start.",
}

SWEEP_BAND = {
    "lower": "Lowest value (with ``upper``; the Latin hypercube's box, or the first of ``n`` levels).",
    "upper": "Highest value.",
    "n": "Number of evenly spaced levels from ``lower`` to ``upper`` (full factorial).",
    "values": "Explicit levels instead of ``lower``/``upper``/``n`` (full factorial or list).",
    "units": "Units of every number of the band; default the input's analysis units (``[aircraft]`` table).",
}

MODEL = {
    "name": (
        "The ``model_name`` of an installed model (``cdadt models``), or several joined by ``+`` "
        "(``vortex_lattice+korn_wave``): a drag buildup of the first and the increments after it, "
        "with their default options."
    ),
    "add": (
        "Increments of a drag buildup, one ``[[model.add]]`` table each, after those in ``name``: see the table below."
    ),
    "options": "Every other key: an option of the (base) model, given to its ``configured()``.",
}
"""The [model] keys, one per field of :class:`cdadt.cases.ModelChoice` (``options`` is *any other key*)."""

MODEL_ADD = {
    "name": "The ``model_name`` of one installed model: the increment.",
    "options": "Every other key: an option of that increment, given to its ``configured()``.",
}

MISSION = {
    "num_nodes": "Analysis points per phase; odd and at least 3 (Simpson's rule integrates the fuel burn).",
    "range_nmi": "Design range, brake release to the end of the descent.",
    "reserve_range_nmi": "Range of the reserve (diversion) climb, cruise and descent.",
    "cruise_altitude_ft": "Cruise altitude.",
    "reserve_altitude_ft": "Reserve cruise altitude.",
    "loiter_altitude_ft": "Loiter (hold) altitude; may be 0.",
    "loiter_duration_min": "Loiter duration; may be 0.",
    "takeoff_speed_guess_kn": "Starting guess of the takeoff ground-roll speeds, which the solver moves.",
}

UNITS_BY_SUFFIX = {"_nmi": "nmi", "_ft": "ft", "_min": "min", "_kn": "kn", "_ft_min": "ft/min"}

PHASE_KEYS = {
    "vertical_speed_ft_min": "Vertical speed at the phase's first and last node (linear in between).",
    "eas_kn": "Equivalent airspeed at the phase's first and last node; positive.",
}

SOLVER = {
    "maxiter": "Newton iterations per solve; a positive integer.",
    "atol": "Absolute residual tolerance; positive.",
    "rtol": "Relative residual tolerance; positive.",
}

AIRCRAFT = {
    "ac|aero|polar|e": "Oswald span efficiency (the parabolic polar's *e*; a lattice computes its own).",
    "ac|aero|Mach_max": "Maximum operating Mach number (empty-weight estimate).",
    "ac|aero|Vstall_land": "Landing stall speed (empty-weight estimate).",
    "ac|aero|airfoil_Cl_max": "Section maximum lift coefficient (clean and flapped CLmax).",
    "ac|aero|takeoff_flap_deg": "Takeoff flap deflection.",
    "ac|propulsion|engine|rating": "Sea-level static thrust per engine (the turbofan surrogate is scaled to it).",
    "ac|propulsion|num_engines": "Number of engines.",
    "ac|geom|wing|S_ref": "Wing reference area.",
    "ac|geom|wing|AR": "Wing aspect ratio.",
    "ac|geom|wing|c4sweep": "Wing quarter-chord sweep.",
    "ac|geom|wing|taper": "Wing taper ratio, tip chord over root chord.",
    "ac|geom|wing|toverc": "Wing thickness-to-chord ratio.",
    "ac|geom|hstab|AR": "Horizontal tail aspect ratio (its area is sized by a volume coefficient).",
    "ac|geom|hstab|c4sweep": "Horizontal tail quarter-chord sweep.",
    "ac|geom|hstab|taper": "Horizontal tail taper ratio.",
    "ac|geom|hstab|toverc": "Horizontal tail thickness-to-chord ratio.",
    "ac|geom|vstab|AR": "Vertical tail aspect ratio (its area is sized by a volume coefficient).",
    "ac|geom|vstab|c4sweep": "Vertical tail quarter-chord sweep.",
    "ac|geom|vstab|taper": "Vertical tail taper ratio.",
    "ac|geom|vstab|toverc": "Vertical tail thickness-to-chord ratio.",
    "ac|geom|fuselage|length": "Fuselage length (also sets both tail moment arms, at half of it).",
    "ac|geom|fuselage|height": "Fuselage height (diameter of its wetted-area cylinder).",
    "ac|geom|nacelle|length": "Nacelle length.",
    "ac|geom|nacelle|diameter": "Nacelle diameter.",
    "ac|geom|maingear|length": "Main landing gear length.",
    "ac|geom|maingear|num_wheels": "Main gear wheels.",
    "ac|geom|maingear|num_shock_struts": "Main gear shock struts.",
    "ac|geom|nosegear|length": "Nose gear length.",
    "ac|geom|nosegear|num_wheels": "Nose gear wheels.",
    "ac|weights|W_payload": "Design payload.",
    "ac|num_passengers_max": "Maximum passengers (empty-weight estimate).",
    "ac|num_flight_deck_crew": "Flight-deck crew.",
    "ac|num_cabin_crew": "Cabin crew.",
    "ac|cabin_pressure": "Cabin pressure differential.",
}


def _same_keys(what: str, described: dict[str, str], actual: list[str]) -> None:
    missing = [key for key in actual if key not in described]
    stale = [key for key in described if key not in actual]
    if missing or stale:
        raise ExtensionError(
            f"docs/_ext/cdadt_docs.py: the {what} descriptions are out of date with the code: "
            f"undocumented {missing}, no longer in the code {stale}"
        )


def _units(name: str) -> str:
    for suffix in sorted(UNITS_BY_SUFFIX, key=len, reverse=True):
        if name.endswith(suffix):
            return UNITS_BY_SUFFIX[suffix]
    return ""


def _literal(value: Any) -> str:
    if isinstance(value, tuple):
        value = list(value) if value[0] != value[1] else value[0]
    if isinstance(value, list):
        return "``[" + ", ".join(_number(v) for v in value) + "]``"
    if isinstance(value, float | int) and not isinstance(value, bool):
        return f"``{_number(value)}``"
    return f"``{value!r}``"


def _number(value: float) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


def _table(header: tuple[str, ...], rows: list[tuple[str, ...]], widths: str) -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1", f"   :widths: {widths}", ""]
    for row in (header, *rows):
        lines += [f"   * - {row[0]}"] + [f"     - {cell}" for cell in row[1:]]
    return [*lines, ""]


def case_reference(section: str) -> list[str]:
    """Return the reStructuredText table of one section of a case file."""
    from cdadt.cases import AIRCRAFT_INPUTS, PHASES, MissionProfile, ModelChoice, SolverSettings
    from cdadt.cases.files import default_case_path, read_case_table

    if section == "top-level":
        actual = ["title", "model", "mission", "solver", "aircraft", "overrides", "optimize", "sweep"]
        _same_keys("top-level", TOP_LEVEL, actual)
        return _table(("key", "meaning"), [(f"``{k}``", TOP_LEVEL[k]) for k in actual], "20 80")
    if section in ("model", "model-add"):
        described = MODEL if section == "model" else MODEL_ADD
        names = [f.name for f in fields(ModelChoice) if section == "model" or f.name != "add"]
        _same_keys(f"[{section.replace('-', '.')}]", described, names)
        defaults = {"name": _literal(ModelChoice.name) if section == "model" else "required", "add": "none"}
        rows = [
            ("*any other*" if n == "options" else f"``{n}``", described[n], defaults.get(n, "the model's ``OPTIONS``"))
            for n in names
        ]
        return _table(("key", "meaning", "default"), rows, "20 60 20")
    if section == "mission":
        defaults = MissionProfile()
        names = [f.name for f in fields(MissionProfile) if f.name != "phases"]
        _same_keys("[mission]", MISSION, names)
        rows = [(f"``{n}``", MISSION[n], _units(n), _literal(getattr(defaults, n))) for n in names]
        return _table(("key", "meaning", "units", "default"), rows, "25 50 10 15")
    if section == "phases":
        profile = MissionProfile()
        names = [f.name for f in fields(type(profile.phases["cruise"]))]
        _same_keys("phase", PHASE_KEYS, names)
        lines = _table(("key", "meaning", "units"), [(f"``{n}``", PHASE_KEYS[n], _units(n)) for n in names], "30 55 15")
        rows = [(f"``[mission.{p}]``", *(_literal(getattr(profile.phases[p], n)) for n in names)) for p in PHASES]
        defaults = _table(("table", *(f"``{n}``" for n in names)), rows, "30 35 35")
        return [*lines, "Defaults (OpenConcept's B738_sizing):", "", *defaults]
    if section == "solver":
        defaults = SolverSettings()
        names = [f.name for f in fields(SolverSettings)]
        _same_keys("[solver]", SOLVER, names)
        return _table(
            ("key", "meaning", "default"),
            [(f"``{n}``", SOLVER[n], _literal(getattr(defaults, n))) for n in names],
            "20 60 20",
        )
    if section == "aircraft":
        _same_keys("[aircraft]", AIRCRAFT, list(AIRCRAFT_INPUTS))
        shipped = read_case_table(default_case_path())["aircraft"]
        rows = [
            (f"``{n}``", AIRCRAFT[n], f"``{u}``" if u else "--", _literal(shipped[n]))
            for n, u in AIRCRAFT_INPUTS.items()
        ]
        return _table(("key", "meaning", "units of a bare number", "B738 value"), rows, "32 43 12 13")
    if section == "optimize-constraints":
        from cdadt.cases.optimize import CONSTRAINTS, THROTTLE_PHASES

        throttles = [f"{phase}_throttle" for phase in THROTTLE_PHASES]
        names = [name for name in CONSTRAINTS if name not in throttles]
        _same_keys("[optimize.constraints]", OPTIMIZE_CONSTRAINTS, names)
        rows = [(f"``{n}``", OPTIMIZE_CONSTRAINTS[n], f"``{CONSTRAINTS[n]}``") for n in names]
        rows.append(
            (
                ", ".join(f"``{n}``" for n in throttles),
                "Throttle at every node of that phase (each node one constraint); the balance caps it at 1.05.",
                "--",
            )
        )
        return _table(("name", "quantity", "units of a bare limit"), rows, "30 55 15")
    if section == "optimize-driver":
        from cdadt.cases.optimize import DriverSettings

        defaults = DriverSettings()
        names = [f.name for f in fields(DriverSettings)]
        _same_keys("[optimize.driver]", OPTIMIZE_DRIVER, names)
        return _table(
            ("key", "meaning", "default"),
            [(f"``{n}``", OPTIMIZE_DRIVER[n], _literal(getattr(defaults, n))) for n in names],
            "20 60 20",
        )
    if section == "sweep":
        from cdadt.cases.sweep import SweepBand, SweepLimits, SweepSettings

        defaults = SweepSettings()
        names = [f.name for f in fields(SweepSettings)]
        _same_keys("[sweep]", SWEEP, names)
        limits = SweepLimits()
        shown = {
            "bands": "--",
            "samples": "--",
            "seed": "none",
            "limits": f"``tofl_m = {limits.tofl_m:g}``, ``span_m = {limits.span_m:g}``",
        }
        rows = [
            (f"``{'vary' if n == 'bands' else n}``", SWEEP[n], shown.get(n) or _literal(getattr(defaults, n)))
            for n in names
        ]
        lines = _table(("key", "meaning", "default"), rows, "15 60 25")
        band = [f.name for f in fields(SweepBand) if f.name != "name"]
        _same_keys("sweep band", SWEEP_BAND, band)
        bands = _table(("band key", "meaning"), [(f"``{n}``", SWEEP_BAND[n]) for n in band], "20 80")
        return [*lines, "Each band of ``[sweep.vary]``:", "", *bands]
    raise ExtensionError(f"cdadt-case-keys: unknown section {section!r}")


def models_reference() -> list[str]:
    """Return the table of installed models: distribution, dependence and options with defaults."""
    from cdadt.plugins import installed_models

    rows = []
    for record in installed_models():
        if record.status != "ok":
            raise ExtensionError(f"cdadt-models: plugin {record.distribution} is broken: {record.error}")
        options = record.model_class.OPTIONS
        listed = "; ".join(f"``{name} = {_toml(value)}``" for name, value in options.items()) or "none"
        depends = ", ".join(f"``{name}``" for name in record.drag_depends_on)
        rows.append((f"``{record.model_name}``", f"``{record.distribution}``", depends, listed))
    return _table(("model_name", "distribution", "DRAG_DEPENDS_ON", "options (defaults)"), rows, "18 17 25 40")


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return f'"{value}"'
    return _number(value)


SCAFFOLD_LANGUAGES = {".toml": "toml", ".py": "python", ".md": "markdown"}


class ScaffoldDirective(SphinxDirective):
    """``.. cdadt-scaffold:: RELATIVE_PATH``: one file of ``cdadt new-model my_polar``, as written."""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        import tempfile
        from pathlib import Path

        from cdadt.scaffold import scaffold_model

        with tempfile.TemporaryDirectory() as directory:
            target = scaffold_model("my_polar", Path(directory) / "cdadt-my-polar")
            path = target / self.arguments[0]
            if not path.is_file():
                written = sorted(str(p.relative_to(target)) for p in target.rglob("*") if p.is_file())
                raise self.error(f"cdadt new-model writes no {self.arguments[0]!r}; it writes {written}")
            text = path.read_text()
        block = nodes.literal_block(text, text, language=SCAFFOLD_LANGUAGES.get(path.suffix, "text"))
        self.set_source_info(block)
        self.env.note_dependency(__file__)
        return [container_wrapper(self, block, f"cdadt-my-polar/{self.arguments[0]}")]


class _Generated(SphinxDirective):
    def _render(self, lines: list[str]) -> list[nodes.Node]:
        # With titles: the CLI reference makes one section per subcommand.
        holder = nodes.section()
        nested_parse_with_titles(self.state, StringList(lines, source="<generated by docs/_ext/cdadt_docs.py>"), holder)
        return holder.children


class CliDirective(_Generated):
    """``.. cdadt-cli::``"""

    def run(self) -> list[nodes.Node]:
        self.env.note_dependency(__file__)
        return self._render(cli_reference())


class CaseKeysDirective(_Generated):
    """``.. cdadt-scaffold:: FILE``
        One file exactly as ``cdadt new-model my_polar`` writes it.
    ``.. cdadt-case-keys:: SECTION``"""

    required_arguments = 1

    def run(self) -> list[nodes.Node]:
        self.env.note_dependency(__file__)
        return self._render(case_reference(self.arguments[0]))


class ModelsDirective(_Generated):
    """``.. cdadt-models::``"""

    def run(self) -> list[nodes.Node]:
        self.env.note_dependency(__file__)
        return self._render(models_reference())


def setup(app: Sphinx) -> dict[str, Any]:
    """Register the directives."""
    app.add_directive("cdadt-cli", CliDirective)
    app.add_directive("cdadt-case-keys", CaseKeysDirective)
    app.add_directive("cdadt-models", ModelsDirective)
    app.add_directive("cdadt-scaffold", ScaffoldDirective)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
