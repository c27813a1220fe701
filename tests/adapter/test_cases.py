"""Case files: the shipped B738 case, validation errors naming the key, --set. No mission is run."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from cdadt.adapter import Study
from cdadt.cases import (
    AIRCRAFT_INPUTS,
    CaseError,
    MissionProfile,
    Quantity,
    apply_setting,
    load_case,
    parse_case,
    parse_setting,
)


def flatten(data, prefix=""):
    for key, value in data.items():
        name = f"{prefix}|{key}" if prefix else key
        if "value" in value:
            yield name, value
        else:
            yield from flatten(value, name)


def test_shipped_case_is_openconcepts_b738():
    from openconcept.examples.aircraft_data.B738_sizing import data

    case = load_case()
    reference = dict(flatten(data))
    assert set(case.aircraft) == set(AIRCRAFT_INPUTS)
    for name, quantity in case.aircraft.items():
        assert quantity == Quantity(reference[name]["value"], reference[name].get("units")), name
    assert case.mission == MissionProfile()
    assert case.model.name == "parabolic_polar" and not case.model.options
    assert not case.overrides


def test_case_without_aircraft_flies_the_b738_data_and_overrides_apply():
    case = parse_case({"overrides": {"ac|geom|wing|AR": 10}, "mission": {"range_nmi": 2500}})
    assert case.aircraft == load_case().aircraft
    inputs = case.aircraft_inputs()
    assert inputs["ac|geom|wing|AR"] == Quantity(10.0, None)
    assert inputs["ac|geom|wing|S_ref"] == Quantity(124.6, "m**2")
    assert case.mission.range_nmi == 2500.0


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"missions": {}}, "unknown key 'missions'"),
        ({"mission": {"range": 1}}, "unknown key 'mission.range'"),
        ({"mission": {"climb": {"eas": 1}}}, "unknown key 'mission.climb.eas'"),
        ({"mission": {"range_nmi": "far"}}, "mission.range_nmi must be a number, got 'far'"),
        ({"mission": {"range_nmi": -1.0}}, "mission.range_nmi must be positive"),
        ({"mission": {"num_nodes": 10}}, "mission.num_nodes must be an odd integer"),
        ({"mission": {"num_nodes": 11.0}}, "mission.num_nodes must be an odd integer"),
        ({"mission": {"climb": {"eas_kn": [230, 240, 250]}}}, "mission.climb.eas_kn must be a number or"),
        ({"mission": {"cruise": {"eas_kn": 0}}}, "mission.cruise.eas_kn must be positive"),
        ({"mission": {"descent": 5}}, "mission.descent must be a table"),
        ({"solver": {"maxiter": 0}}, "solver.maxiter must be an integer from 1 to 1000, got 0"),
        ({"model": {"name": 3}}, "model.name must be a string"),
        ({"overrides": {"ac|geom|wing|span": 30}}, "overrides.ac|geom|wing|span is not an aircraft input"),
        ({"overrides": {"ac|geom|wing|AR": True}}, "overrides.ac|geom|wing|AR must be a number"),
        ({"overrides": {"ac|geom|wing|S_ref": {"val": 1}}}, "unknown key 'overrides.ac|geom|wing|S_ref.val'"),
        ({"overrides": {"ac|geom|wing|S_ref": {"units": "m**2"}}}, "overrides.ac|geom|wing|S_ref has no value"),
        ({"aircraft": {"ac|geom|wing|AR": 9.0}}, "aircraft is missing ac|aero|polar|e"),
    ],
)
def test_bad_case_names_the_key(table, message):
    with pytest.raises(CaseError, match=message.replace("|", "\\|").replace("(", "\\(")):
        parse_case(table, "my.toml")


def test_error_names_the_file():
    with pytest.raises(CaseError, match="^my.toml: "):
        parse_case({"nope": 1}, "my.toml")


def test_missing_and_invalid_files(tmp_path):
    with pytest.raises(CaseError, match="does not exist"):
        load_case(tmp_path / "absent.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[mission\n")
    with pytest.raises(CaseError, match="not valid TOML"):
        load_case(bad)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ({"value": 1340, "units": "furlongs**2"}, "'furlongs\\*\\*2' is not a unit OpenMDAO knows"),
        ({"value": 1340, "units": "ft"}, "'ft' cannot be converted to 'm\\*\\*2'"),
    ],
)
def test_bad_units_are_refused_before_setup(override, message):
    case = parse_case({"overrides": {"ac|geom|wing|S_ref": override}}, "my.toml")
    with pytest.raises(CaseError, match="overrides.ac\\|geom\\|wing\\|S_ref: " + message):
        Study(case)


def test_units_on_a_dimensionless_value_are_refused():
    case = parse_case({"overrides": {"ac|geom|wing|AR": {"value": 10, "units": "m"}}})
    with pytest.raises(CaseError, match="AR is dimensionless and takes no units"):
        Study(case)


def test_compatible_units_are_accepted():
    case = parse_case({"overrides": {"ac|geom|wing|S_ref": {"value": 1341.0, "units": "ft**2"}}})
    assert Study(case).problem is None  # validated, nothing built yet


def test_unknown_model_lists_the_installed_ones():
    with pytest.raises(CaseError, match="model.name: no installed loads model is named 'nope'; installed: .*parabolic"):
        Study(load_case(model="nope"))


def test_unknown_model_option_is_named():
    with pytest.raises(CaseError, match="model: parabolic_polar has no option 'nspan'"):
        Study(load_case(settings=["model.nspan=30"]))


def test_settings_parse_toml_values():
    assert parse_setting("mission.climb.eas_kn=[230, 250]") == (["mission", "climb", "eas_kn"], [230, 250])
    assert parse_setting("model.name=vortex_lattice") == (["model", "name"], "vortex_lattice")
    assert parse_setting("overrides.ac|geom|wing|AR = 10") == (["overrides", "ac|geom|wing|AR"], 10)
    case = load_case(settings=["mission.range_nmi=2500", "overrides.ac|geom|wing|AR=10.5", "mission.cruise.eas_kn=250"])
    assert case.mission.range_nmi == 2500.0
    assert case.overrides["ac|geom|wing|AR"].value == 10.5
    assert case.mission.phases["cruise"].eas_kn == (250.0, 250.0)


@pytest.mark.parametrize(
    ("setting", "message"),
    [("mission.range_nmi", "expects KEY=VALUE"), ("=3", "expects KEY=VALUE"), ("mission..x=1", "empty part")],
)
def test_malformed_settings(setting, message):
    with pytest.raises(CaseError, match=message):
        parse_setting(setting)


def test_setting_through_a_value_is_refused():
    table = {"mission": {"range_nmi": 100}}
    with pytest.raises(CaseError, match="mission.range_nmi is not a table"):
        apply_setting(table, "mission.range_nmi.x=1")


def test_cases_do_not_import_openmdao():
    code = "import sys, cdadt.cases as c; c.load_case(); assert 'openmdao' not in sys.modules, 'openmdao imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


# Every aircraft input has a physical range, checked before anything is built.
@pytest.mark.parametrize(
    ("name", "value", "message"),
    [
        ("ac|geom|wing|AR", -1, "must be positive, got -1.0"),
        ("ac|geom|wing|AR", 0, "must be positive, got 0.0"),
        ("ac|geom|wing|taper", 0, "must be in (0, 1], got 0.0"),
        ("ac|geom|wing|taper", 1e300, "must be in (0, 1], got 1e+300"),
        ("ac|aero|polar|e", 0, "must be in (0, 1.5], got 0.0"),
        ("ac|geom|wing|S_ref", 0, "must be positive, got 0.0 m**2"),
        ("ac|geom|wing|c4sweep", 90, "must be in (-90, 90), got 90.0 deg"),
        ("ac|geom|wing|toverc", -0.1, "must be in (0, 0.5]"),
        ("ac|aero|Mach_max", 1.2, "must be in (0, 1)"),
        ("ac|propulsion|num_engines", 1, "must be a whole number of at least 2"),
        ("ac|geom|maingear|num_wheels", 2.5, "must be a whole number of at least 1"),
        ("ac|weights|W_payload", -1, "must be at least 0"),
        ("ac|propulsion|engine|rating", -27000, "must be positive"),
    ],
)
def test_impossible_aircraft_values_are_refused_naming_the_key(name, value, message):
    with pytest.raises(CaseError, match=re.escape(f"my.toml: overrides.{name} {message}")):
        parse_case({"overrides": {name: value}}, "my.toml")


def test_every_aircraft_input_has_a_range_and_the_b738_is_inside_it():
    from cdadt.cases.limits import AIRCRAFT_LIMITS

    assert set(AIRCRAFT_LIMITS) == set(AIRCRAFT_INPUTS)
    for name, quantity in load_case().aircraft.items():
        assert AIRCRAFT_LIMITS[name].problem(name, quantity.value) is None, name


def test_ranges_hold_for_values_given_in_other_units():
    # The case cannot convert units, so the adapter checks these, still before anything is built.
    for override, message in (
        ({"value": 0.0, "units": "ft**2"}, "S_ref must be positive, got 0.0 m**2, from 0.0 ft**2"),
        ({"value": 1.6, "units": "rad"}, "c4sweep must be in (-90, 90), got 91.67"),
    ):
        name = "ac|geom|wing|S_ref" if override["units"] == "ft**2" else "ac|geom|wing|c4sweep"
        case = parse_case({"overrides": {name: override}}, "my.toml")
        with pytest.raises(CaseError, match=re.escape(message)):
            Study(case)
    assert Study(parse_case({"overrides": {"ac|geom|wing|c4sweep": {"value": 0.4, "units": "rad"}}})).problem is None


# Node-count ceiling, binary files, and --model against --set model=...
@pytest.mark.parametrize("nodes", [103, 10001])
def test_num_nodes_has_an_upper_bound(nodes):
    with pytest.raises(CaseError, match="mission.num_nodes must be an odd integer from 3 to 101"):
        parse_case({"mission": {"num_nodes": nodes}})


def test_binary_or_unreadable_case_file_is_named(tmp_path):
    binary = tmp_path / "case.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe")
    with pytest.raises(CaseError, match=re.escape(f"case file {str(binary)!r} is not a UTF-8 text file")):
        load_case(binary)
    with pytest.raises(CaseError, match=re.escape(f"case file {str(tmp_path)!r} is a directory; give a TOML file")):
        load_case(tmp_path)


def test_model_table_set_on_the_command_line_keeps_the_model_flag():
    assert load_case(model="vortex_lattice", settings=["model={}"]).model.name == "vortex_lattice"
    case = load_case(model="vortex_lattice", settings=["model={spanwise_panels=30}"])
    assert case.model.name == "vortex_lattice" and dict(case.model.options) == {"spanwise_panels": 30}
    for setting in ("model.name=parabolic_polar", 'model={name="parabolic_polar"}'):
        with pytest.raises(CaseError, match="--model vortex_lattice contradicts --set model"):
            load_case(model="vortex_lattice", settings=[setting])
    assert load_case(settings=["model={}"]).model.name == "parabolic_polar"
