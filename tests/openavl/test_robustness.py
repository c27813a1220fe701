# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input as it reaches vortex_lattice through the model and the adapter, not the engine.

The engine's own refusals are tested in test_lattice.py (and in the child process below). Here:
what a case, a planform, a flight condition, an option or a workspace can hand to OpenAVLLoads
becomes a LoadsError or ValueError naming the value, in-process and in a child process that must
end normally, and inside a mission it becomes a clear, non-converged study result.
"""

import math
import subprocess
import sys

import numpy as np
import pytest

from cdadt.adapter import Study
from cdadt.cases import load_case
from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt_openavl import OpenAVLLoads

B738 = {"area": 124.6, "aspect_ratio": 9.45, "sweep": 25.0, "taper": 0.159}
CRUISE = FlightCondition(CL=[0.5], mach=[0.78])


@pytest.fixture(scope="module")
def workspace():
    store = OpenAVLLoads.new_workspace()
    yield store
    store.close()


def build(workspace, model=OpenAVLLoads, planform=None):
    planform = planform or TrapezoidalPlanform(**B738)
    return model.build(planform=planform, span_efficiency=0.8, zero_lift_drag=0.02, workspace=workspace)


# Negative, zero or NaN chords and spans cannot even be stated: the planform's numbers are refused.
BAD_PLANFORMS = {
    "negative chord (negative area)": {"area": -124.6},
    "negative tip chord (negative taper)": {"taper": -0.2},
    "zero tip chord (taper 0)": {"taper": 0.0},
    "zero span (AR 0)": {"aspect_ratio": 0.0},
    "negative span (negative AR)": {"aspect_ratio": -9.45},
    "NaN chord (NaN area)": {"area": math.nan},
    "NaN span (NaN AR)": {"aspect_ratio": math.nan},
    "NaN taper": {"taper": math.nan},
    "inf area": {"area": math.inf},
    "NaN sweep": {"sweep": math.nan},
    "sweep 90": {"sweep": 90.0},
}


@pytest.mark.parametrize("change", BAD_PLANFORMS.values(), ids=BAD_PLANFORMS.keys())
def test_bad_planform_is_refused_before_any_model(change):
    name = next(iter(change))
    with pytest.raises(ValueError, match=name):
        TrapezoidalPlanform(**{**B738, **change})


def test_a_legal_planform_the_lattice_cannot_mesh_is_a_loads_error(workspace):
    # c4 sweep 85 deg is a planform, but its leading edge is swept beyond the lattice's 80 deg.
    steep = TrapezoidalPlanform(**{**B738, "sweep": 85.0})
    with pytest.raises(LoadsError, match=r"vortex_lattice: leading-edge sweep 85.\d+ deg exceeds"):
        build(workspace, planform=steep).coefficients(CRUISE, steep)
    with pytest.raises(LoadsError, match="leading-edge sweep"):
        build(workspace, planform=steep).drag_gradients(CRUISE, steep)


@pytest.mark.parametrize("mach", [0.95, 1.0, 1.5])
def test_mach_at_or_beyond_the_samples_is_a_loads_error(workspace, mach):
    with pytest.raises(LoadsError, match=rf"Mach {mach} is outside the solved range \[0.0, 0.9\]"):
        build(workspace).coefficients(FlightCondition(CL=[0.5], mach=[mach]), TrapezoidalPlanform(**B738))
    with pytest.raises(LoadsError, match="outside the solved range"):
        build(workspace).drag_gradients(FlightCondition(CL=[0.5], mach=[mach]), TrapezoidalPlanform(**B738))


@pytest.mark.parametrize("mach", [math.nan, math.inf, -0.1])
def test_nan_or_negative_mach_cannot_be_a_flight_condition(mach):
    with pytest.raises(ValueError, match="mach"):
        FlightCondition(CL=[0.5], mach=[mach])


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"spanwise_panels": 0}, "spanwise_panels must be >= 1, got 0"),
        ({"chordwise_panels": 0}, "chordwise_panels must be >= 1, got 0"),
        ({"chordwise_panels": 26, "spanwise_panels": 200}, "5200 exceeds the cap of 2000 vortices"),
        ({"chordwise_panels": 40, "spanwise_panels": 200}, "8000 exceeds the cap of 2000 vortices"),
        (
            {"mach_samples": (0.0, 0.5, 1.0)},
            r"mach_samples must be at least 2 strictly increasing Mach numbers in \[0, 0.9\], got",
        ),
        ({"mach_samples": (0.0, math.nan)}, "strictly increasing"),
        # each of these used to escape as a bare IndexError, TypeError or numpy message
        ({"mach_samples": []}, r"mach_samples must be at least 2 strictly increasing Mach numbers .*, got \[\]"),
        ({"mach_samples": [0.5]}, r"at least 2 .*, got \[0.5\]"),
        ({"mach_samples": [0.0, 0.3, 0.3]}, "strictly increasing"),
        ({"mach_samples": [-0.2, 0.5]}, r"in \[0, 0.9\], got \[-0.2, 0.5\]"),
        ({"mach_samples": list(np.linspace(0.0, 0.9, 10))}, r"amplify errors 6.2\d*e\+04-fold \(at most 1000\)"),
    ],
)
def test_bad_panel_counts_and_samples_are_refused_by_configured(options, message):
    with pytest.raises(LoadsError, match=message):
        OpenAVLLoads.configured(**options)


def test_empty_mach_samples_from_a_case_are_refused_by_name_before_anything_is_built():
    # `cdadt run --set model.mach_samples=[]` once ended in "tuple index out of range"
    with pytest.raises(ValueError, match=r"model: vortex_lattice: mach_samples must be at least 2 .*, got \[\]"):
        Study(load_case(model="vortex_lattice", settings=["model.mach_samples=[]"]))


@pytest.mark.parametrize(
    "samples",
    [(), (0.5,), "0.1, 0.5", (0.1, "x"), (0.1, 0.5 + 1j), None],
    ids=["empty", "one", "text", "mixed", "complex", "None"],
)
def test_a_subclass_stating_bad_mach_samples_is_refused_by_name(samples):
    # configured() coerces types first; a subclass's own OPTIONS reach check_options unchecked.
    class Stated(OpenAVLLoads):
        model_name = "stated"
        OPTIONS = {**OpenAVLLoads.OPTIONS, "mach_samples": samples}

    with pytest.raises(LoadsError, match=r"stated: mach_samples must be (a list of )?at least 2 strictly increasing"):
        Stated.check_options(Stated.options)


def test_options_that_bypass_configured_are_still_refused_before_fortran(workspace):
    # A subclass may state its options directly; the engine validates them again at the solve.
    class ZeroStrips(OpenAVLLoads):
        model_name = "zero_strips"
        OPTIONS = {**OpenAVLLoads.OPTIONS, "spanwise_panels": 0}

    store = ZeroStrips.new_workspace()
    with pytest.raises(LoadsError, match="zero_strips: nspan must be >= 1, got 0"):
        build(store, ZeroStrips).coefficients(CRUISE, TrapezoidalPlanform(**B738))
    assert store.engine.densities == ()  # no solver was built for it
    store.close()


@pytest.mark.parametrize("store", [object(), {"polars": {}}, 42], ids=["object", "dict", "int"])
def test_a_foreign_workspace_is_refused(store):
    with pytest.raises(LoadsError, match=r"vortex_lattice needs the workspace from its own new_workspace\(\), got"):
        build(store)


def test_a_closed_workspace_is_a_loads_error():
    store = OpenAVLLoads.new_workspace()
    store.close()
    with pytest.raises(LoadsError, match="vortex_lattice: LatticeEngine is closed"):
        build(store).coefficients(CRUISE, TrapezoidalPlanform(**B738))


def test_refusals_leave_the_workspace_usable(workspace):
    wing = TrapezoidalPlanform(**B738)
    before = build(workspace).coefficients(CRUISE, wing).CD
    for call in (
        lambda: build(workspace).coefficients(FlightCondition(CL=[0.5], mach=[1.0]), wing),
        lambda: build(workspace, planform=TrapezoidalPlanform(**{**B738, "sweep": 85.0})).coefficients(
            CRUISE, TrapezoidalPlanform(**{**B738, "sweep": 85.0})
        ),
    ):
        with pytest.raises(LoadsError):
            call()
    np.testing.assert_array_equal(build(workspace).coefficients(CRUISE, wing).CD, before)


_CHILD = """
import math, sys
from cdadt.models import FlightCondition, LoadsError, TrapezoidalPlanform
from cdadt_openavl import OpenAVLLoads
from cdadt_openavl.lattice import HalfWing

b738 = dict(area=124.6, aspect_ratio=9.45, sweep=25.0, taper=0.159)
w = dict(xles=[0.0, 9.3], yles=[0.0, 17.2], zles=[0.0, 0.0], chords=[6.27, 1.0],
         Sref=124.6, Cref=4.2, Bref=34.3, XYZref=[3.0, 0.0, 0.0])
half = HalfWing(**w)
wing = TrapezoidalPlanform(**b738)
cruise = FlightCondition(CL=[0.5], mach=[0.78])
store = OpenAVLLoads.new_workspace()
model = OpenAVLLoads.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=store)
reference = model.drag_gradients(cruise, wing)["AR"]  # optvl loaded, a solver live: it could be hurt

class ZeroStrips(OpenAVLLoads):  # 0 spanwise panels: LAPACK would end the process with status 0
    model_name = "zero_strips"
    OPTIONS = {**OpenAVLLoads.OPTIONS, "spanwise_panels": 0}

def zero_strips():
    ZeroStrips.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=store).coefficients(
        cruise, wing)

attempts = [
    ("0 spanwise panels", lambda: OpenAVLLoads.configured(spanwise_panels=0)),
    ("0 spanwise panels past configured", zero_strips),
    ("26x200", lambda: OpenAVLLoads.configured(chordwise_panels=26, spanwise_panels=200)),
    ("40x200", lambda: OpenAVLLoads.configured(chordwise_panels=40, spanwise_panels=200)),
    ("Mach 1", lambda: model.coefficients(FlightCondition(CL=[0.5], mach=[1.0]), wing)),
    ("NaN Mach", lambda: FlightCondition(CL=[0.5], mach=[math.nan])),
    ("zero span", lambda: TrapezoidalPlanform(**{**b738, "aspect_ratio": 0.0})),
    ("negative chord", lambda: TrapezoidalPlanform(**{**b738, "taper": -0.2})),
    ("NaN chord", lambda: TrapezoidalPlanform(**{**b738, "area": math.nan})),
    ("sweep beyond the lattice", lambda: model.drag_gradients(
        cruise, TrapezoidalPlanform(**{**b738, "sweep": 85.0}))),
    ("foreign workspace", lambda: OpenAVLLoads.build(
        planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=object())),
    # the engine itself, past the model: each of these would reach Fortran unchecked
    ("engine: 0 spanwise", lambda: store.engine.solve(half, 0.5, nspan=0)),
    ("engine: 26x200", lambda: store.engine.solve(half, 0.5, nchord=26, nspan=200)),
    ("engine: NaN alpha", lambda: store.engine.evaluate(half, 0.5, float("nan"))),
    ("engine: Mach 1", lambda: store.engine.solve(half, 1.0)),
    ("engine: zero span", lambda: HalfWing(**{**w, "yles": [0.0, 0.0]})),
    ("engine: NaN chord", lambda: HalfWing(**{**w, "chords": [float("nan"), 1.0]})),
]
for name, call in attempts:
    try:
        call()
    except (LoadsError, ValueError) as exc:
        print("refused:", name, "|", exc, flush=True)
    else:
        print("NOT refused:", name, flush=True)
assert model.drag_gradients(cruise, wing)["AR"] == reference
print("survived", flush=True)
sys.exit(17)  # distinctive: an exit from inside optvl would give 0
"""


@pytest.mark.slow
def test_nastiest_inputs_through_the_model_in_a_child_process():
    proc = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True, timeout=180)
    assert proc.returncode == 17, proc.stdout + proc.stderr
    assert "NOT refused" not in proc.stdout
    assert proc.stdout.count("refused:") == 17, proc.stdout
    assert "survived" in proc.stdout


@pytest.mark.slow
def test_a_loads_error_in_a_mission_is_a_clear_non_converged_result():
    # Samples up to Mach 0.2 only: the climb flies faster, so every stage's first evaluation fails.
    case = load_case(model="vortex_lattice", settings=["mission.num_nodes=3", "model.mach_samples=[0.0, 0.2]"])
    result = Study(case).run()
    assert not result.converged
    assert [stage.converged for stage in result.stages] == [False, False, False]
    for stage in result.stages:
        assert "vortex_lattice: Mach" in stage.message and "is outside the solved range [0.0, 0.2]" in stage.message
        assert "mission." in stage.message  # names the component that evaluated it
    assert result.message.startswith("the mission did not converge:")
    assert "set the option mach_samples to cover it" in result.message


@pytest.mark.slow
def test_cdadt_run_reports_it_and_exits_3_without_a_traceback():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "cdadt",
            "run",
            "--model",
            "vortex_lattice",
            "--set",
            "mission.num_nodes=3",
            "--set",
            "model.mach_samples=[0.0, 0.2]",
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 3, proc.stdout + proc.stderr
    assert "outside the solved range [0.0, 0.2]" in proc.stderr
    assert "Traceback" not in proc.stderr
