"""``cdadt optimize`` under bad input: every refusal named, exit 1, one JSON document, nothing flown."""

from __future__ import annotations

import pytest

from tests.cli.conftest import assert_refused

WING = "ac|geom|wing"

REFUSALS = [
    # driver settings SciPy cannot take
    (["--set", "optimize.driver.maxiter=2147483648"], "optimize.driver.maxiter must be an integer from 1 to 10000"),
    (["--set", "optimize.driver.maxiter=99999999999999999999"], "optimize.driver.maxiter must be an integer"),
    (["--set", "optimize.driver.tol=nan"], "optimize.driver.tol must be finite"),
    # design bands beyond the input's physical range: the optimizer evaluates the bounds
    (
        ["--set", f'optimize.design.{WING}|c4sweep={{lower=-200, upper=35, units="deg"}}'],
        f"optimize.design.{WING}|c4sweep must be in (-90, 90), got -200.0 deg",
    ),
    (["--set", "optimize.design.ac|aero|polar|e={lower=0.7, upper=5}"], "ac|aero|polar|e must be in (0, 1.5], got 5.0"),
    (
        ["--set", f'optimize.design.{WING}|S_ref={{lower=-10, upper=2000, units="ft**2"}}'],
        "must be positive, got -0.9290304 m**2, from -10.0 ft**2",
    ),
    (["--set", f"optimize.design.{WING}|taper={{lower=0, upper=0.5}}"], f"{WING}|taper must be in (0, 1]"),
    # the model: a complete model as an increment, a contradiction, an unknown name, a nested increment
    (
        ["--model", "parabolic_polar+vortex_lattice"],
        "vortex_lattice is a complete model, so it cannot be added to parabolic_polar",
    ),
    (["--model", "vortex_lattice", "--set", "model.name=parabolic_polar"], "--model vortex_lattice contradicts"),
    (["--model", "nope"], "no installed loads model is named 'nope'"),
    (
        ["--set", 'model.add=[{name="korn_wave", add=[{name="viscous_lift"}]}]'],
        "model.add[0].add: an increment has no increments of its own",
    ),
    # output paths, judged before the baseline flies
    (["--record", "no-such-dir/opt.sql"], "--record 'no-such-dir/opt.sql': the directory 'no-such-dir' does not exist"),
    (["--record", "."], "--record '.' is a directory"),
    (["--record", "/dev/null"], "--record '/dev/null' exists and is not a regular file"),
    (["--plot", "wing.xyz"], "--plot 'wing.xyz': unknown figure format 'xyz'"),
    (["--plot", "same.png", "--record", "same.png"], "is the file --plot names too"),
    # a case without [optimize]
    (["core-b738"], "the case has no [optimize] section"),
    # constraints no design can meet, and a scaling SLSQP cannot work with
    (["--set", "optimize.constraints.tofl={upper=0}"], "optimize.constraints.tofl can never be met: tofl is positive"),
    (["--set", "optimize.constraints.climb_throttle={upper=-1}"], "can never be met: a throttle is from 0.01 to 1.05"),
    (["--set", "optimize.constraints.cruise_throttle={lower=2}"], "can never be met: a throttle is from 0.01"),
    (["--set", "optimize.driver.objective_ref=1e-300"], "optimize.driver.objective_ref must be from 1 to 1e+09"),
]


@pytest.mark.parametrize(("args", "message"), REFUSALS, ids=[message for _, message in REFUSALS])
@pytest.mark.parametrize("as_json", [True, False], ids=["json", "table"])
def test_refused_before_the_baseline_flies(cdadt, args, message, as_json):
    from cdadt.cases import default_case_path

    args = [str(default_case_path()) if arg == "core-b738" else arg for arg in args]
    completed = cdadt("optimize", *args, *(["--json"] if as_json else []))
    assert_refused(completed, message, as_json=as_json)
    if as_json:
        document = completed.document()
        assert document["success"] is False and document["baseline"] is None and document["objective"] is None


def test_record_is_refused_when_it_is_the_case_file(cdadt, tmp_path):
    from cdadt.cases import optimize_case_path

    case = tmp_path / "wing.toml"
    case.write_text(optimize_case_path().read_text())
    completed = cdadt("optimize", str(case), "--record", str(case), "--json")
    assert_refused(completed, "is the file CASE names too", as_json=True)
    assert case.read_text() == optimize_case_path().read_text()  # the case is not overwritten


@pytest.mark.parametrize(
    ("setup", "message"),
    [
        (lambda path: path.mkdir(), "is a directory; give a TOML file"),
        (lambda path: path.write_bytes(b"title = '" + b"x" * (1 << 20) + b"'\n"), "is larger than 1024 KiB"),
        (lambda path: path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n"), "nests tables or arrays too deeply"),
        (lambda path: path.write_text("a = [[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]\n"), "too deeply (at most 16"),
        (lambda path: __import__("os").mkfifo(path), "is not a regular file (a device, FIFO or socket)"),
    ],
    ids=["directory", "one megabyte", "5000 deep", "20 deep", "fifo"],
)
def test_a_case_file_that_is_not_a_case_is_refused_at_once(cdadt, tmp_path, setup, message):
    path = tmp_path / "case.toml"
    setup(path)
    completed = cdadt("optimize", str(path), "--json")
    assert_refused(completed, message, as_json=True)


def test_a_device_as_the_case_is_refused_without_reading_it(cdadt):
    assert_refused(cdadt("optimize", "/dev/zero", "--json"), "is not a regular file", as_json=True)


def test_a_malformed_command_line_is_a_usage_error_with_its_document(cdadt):
    completed = cdadt("optimize", "--bogus", "--json")
    assert completed.status == 2 and "unrecognized arguments: --bogus" in completed.err
    assert "unrecognized arguments" in completed.document()["error"]


@pytest.fixture
def baseline_fails(monkeypatch):
    """The baseline's mission set up but reported unconverged, its last iterate's numbers beside it."""
    from cdadt.adapter.solve.study import Study, StudyResult

    def run(self):
        self.setup()
        return StudyResult(self.model.model_name, 1e-6, 4e4, 15929.7, 1.8e4, 1500.0, False, 0.1, "did not converge")

    monkeypatch.setattr(Study, "run", run)


@pytest.mark.parametrize("as_json", [True, False], ids=["json", "table"])
def test_an_unconverged_baseline_shows_no_number_as_a_result(cdadt, baseline_fails, as_json):
    completed = cdadt("optimize", "--set", "mission.num_nodes=3", *(["--json"] if as_json else []))
    assert completed.status == 3, completed.err
    if as_json:
        document = completed.document()
        assert document["objective"]["initial"] is None and document["objective"]["final"] is None
        assert document["baseline"]["converged"] is False and document["baseline"]["block_fuel_kg"] is None
        assert document["success"] is False and document["error"] is None
    else:
        assert "15,929.7" not in completed.out and "1e-06" not in completed.out and "nan" not in completed.out
        rows = dict(
            line.split(maxsplit=1) for line in completed.out.splitlines() if line.startswith(("converged", "KKT"))
        )
        assert rows == {"converged": "NO", "KKT": "residual          -"}


def test_the_record_is_written_where_it_says_and_no_output_directory_is_left(cdadt, tmp_path, monkeypatch):
    from cdadt.adapter.solve.study import Study, StudyResult

    def run(self):  # set up and start the driver's recorder, fly nothing
        self.setup().final_setup()
        return StudyResult(self.model.model_name, 1.0, 1.0, 1.0, 1.0, 1.0, False, 0.1, "did not converge")

    monkeypatch.setattr(Study, "run", run)
    completed = cdadt("optimize", "--set", "mission.num_nodes=3", "--record", "opt.sql")
    assert completed.status == 3, completed.err
    assert sorted(path.name for path in tmp_path.iterdir()) == ["opt.sql"]
