# SPDX-License-Identifier: GPL-3.0-or-later
"""Tests of the vortex-lattice engine (cdadt_openavl.lattice)."""

import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from cdadt_openavl._capture import FdCapture
from cdadt_openavl.lattice import (
    INPUT_NAMES,
    MACH_MAX,
    OUTPUT_NAMES,
    HalfWing,
    LatticeEngine,
    LatticeError,
    LatticeInputError,
    interpolate,
    mach_weights,
)

# --------------------------------------------------------------------------- helpers


def _as_vector(wing: HalfWing, mach: float) -> np.ndarray:
    return np.concatenate(
        [wing.xles, wing.yles, wing.zles, wing.chords, [wing.Sref, wing.Cref, wing.Bref], wing.XYZref, [mach]]
    )


def _from_vector(x: np.ndarray) -> tuple[HalfWing, float]:
    wing = HalfWing(
        xles=x[0:2], yles=x[2:4], zles=x[4:6], chords=x[6:8], Sref=x[8], Cref=x[9], Bref=x[10], XYZref=x[11:14]
    )
    return wing, float(x[14])


def _outputs(polar) -> np.ndarray:
    return np.array([getattr(polar, name) for name in OUTPUT_NAMES])


def _jacobian(polar) -> np.ndarray:
    rows = []
    for out in OUTPUT_NAMES:
        rows.append(np.concatenate([np.atleast_1d(polar.partials[out][inp]) for inp in INPUT_NAMES]))
    return np.array(rows)


def _rss_mb() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("VmRSS not found")


# --------------------------------------------------------------------------- values


def test_polar_is_exact_quadratic_and_symmetric(engine, b738):
    for mach in (0.0, 0.78):
        polar = engine.solve(b738, mach)
        assert polar.partials is None
        assert polar.k > 0.0
        # a 4th angle, outside the fitted ones, lies on the fitted quadratic
        for alpha in (-2.5, 8.0):
            raw = engine.evaluate(b738, mach, alpha)
            assert abs(polar.drag(raw["CLff"]) - raw["CDff"]) < 1e-10 * raw["CDff"]
            for side in ("CY", "Cl", "Cn", "CYff"):
                assert abs(raw[side]) < 1e-12
        # Cm is only nearly linear in CL (sin*cos terms): document the size of the miss
        raw = engine.evaluate(b738, mach, 4.5)
        assert abs(polar.moment(raw["CLff"]) - raw["Cm"]) < 2e-3 * abs(raw["Cm"])


def test_span_efficiency_is_plausible(engine, b738):
    polar = engine.solve(b738, 0.0)
    aspect = b738.Bref**2 / b738.Sref
    e = 0.25 / (np.pi * aspect * polar.drag(0.5))
    assert 0.95 < e < 1.0
    assert abs(polar.CLminD) < 1e-12 and abs(polar.CDmin) < 1e-15  # untwisted flat plate


def test_in_place_update_matches_fresh_solver(engine, b738, make_wing):
    other = make_wing(area=90.0, aspect_ratio=7.0, taper=0.35, sweep_c4_deg=10.0, dihedral_deg=6.0)
    moved = HalfWing(
        xles=other.xles,
        yles=other.yles,
        zles=other.zles,
        chords=other.chords,
        Sref=other.Sref,
        Cref=other.Cref,
        Bref=other.Bref,
        XYZref=other.XYZref + np.array([1.5, 0.0, 0.3]),
    )
    cases = [(other, 0.3), (moved, 0.3), (moved, 0.7), (b738, 0.78)]
    reused = LatticeEngine(cache_size=0)
    reused.solve(b738, 0.0)  # builds the solver with a different wing and Mach
    for wing, mach in cases:
        got = reused.solve(wing, mach)
        fresh = LatticeEngine(cache_size=0)
        want = fresh.solve(wing, mach)
        fresh.close()
        np.testing.assert_allclose(_outputs(got), _outputs(want), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got.CD, want.CD, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(got.Cm, want.Cm, rtol=1e-12, atol=1e-15)
    assert reused.densities == ((6, 20),)
    # the reference point really moves the moment: dCm = (dx CN - dz CX)/Cref at fixed CL
    p_other, p_moved = reused.solve(other, 0.3), reused.solve(moved, 0.3)
    assert abs(p_moved.moment(0.5) - p_other.moment(0.5)) > 0.1
    np.testing.assert_array_equal(p_other.CD, p_moved.CD)
    reused.close()


def test_densities_get_their_own_solver(engine, b738):
    coarse = engine.solve(b738, 0.5, nchord=4, nspan=12)
    fine = engine.solve(b738, 0.5, nchord=8, nspan=30)
    again = engine.solve(b738, 0.5, nchord=4, nspan=12)
    assert {(4, 12), (8, 30)} <= set(engine.densities)
    assert coarse.k != fine.k
    assert again.k == coarse.k


def test_cache_returns_same_object_and_derivatives_serve_values(b738):
    eng = LatticeEngine(cache_size=4)
    first = eng.solve(b738, 0.4)
    assert eng.solve(b738, 0.4) is first
    with_d = eng.solve_with_derivatives(b738, 0.4)
    assert with_d.partials is not None
    assert eng.solve(b738, 0.4) is with_d
    np.testing.assert_allclose(_outputs(with_d), _outputs(first), rtol=1e-13, atol=1e-16)
    eng.close()


def test_values_unchanged_after_adjoint(b738):
    # optvl: after an adjoint with iysym=1, CL reads half until the next solve
    eng = LatticeEngine(cache_size=0)
    before = eng.evaluate(b738, 0.6, 5.0)
    eng.solve_with_derivatives(b738, 0.6)
    after = eng.evaluate(b738, 0.6, 5.0)
    for key in before:
        assert after[key] == pytest.approx(before[key], rel=1e-13, abs=1e-16)
    eng.close()


# --------------------------------------------------------------------------- derivatives


def test_derivatives_match_central_differences(engine, make_wing):
    wing = make_wing(area=80.0, aspect_ratio=8.0, taper=0.3, sweep_c4_deg=20.0, dihedral_deg=5.0)
    wing = HalfWing(
        xles=wing.xles + np.array([0.3, 0.0]),
        yles=wing.yles,
        zles=wing.zles + np.array([0.2, 0.0]),
        chords=wing.chords,
        Sref=wing.Sref,
        Cref=wing.Cref,
        Bref=wing.Bref,
        XYZref=wing.XYZref + np.array([0.0, 0.0, 0.4]),
    )
    mach = 0.55
    polar = engine.solve_with_derivatives(wing, mach)
    jac = _jacobian(polar)
    x0 = _as_vector(wing, mach)
    fd = np.zeros_like(jac)
    for j in range(x0.size):
        if j == 12:  # XYZref[1] is pinned to the symmetry plane: no freedom, zero partial
            continue
        h = 1e-6 * max(1.0, abs(x0[j]))
        xs = [x0.copy() for _ in range(2)]
        if j == 2:  # root y sits on the symmetry plane: second-order one-sided difference
            xs[0][j] += h
            xs[1][j] += 2 * h
            f1, f2 = (_outputs(engine.solve(*_from_vector(x))) for x in xs)
            f0 = _outputs(polar)
            fd[:, j] = (-3 * f0 + 4 * f1 - f2) / (2 * h)
        else:
            xs[0][j] += h
            xs[1][j] -= h
            fp, fm = (_outputs(engine.solve(*_from_vector(x))) for x in xs)
            fd[:, j] = (fp - fm) / (2 * h)
    for i, name in enumerate(OUTPUT_NAMES):
        # CDmin and CLminD are identically 0 for an untwisted flat plate: their FD is
        # pure round-off (~1e-10), hence the absolute floor.
        atol = max(1e-6 * np.max(np.abs(fd[i])), 1e-8)
        np.testing.assert_allclose(jac[i], fd[i], rtol=2e-5, atol=atol, err_msg=name)
    # the derivatives are not trivially zero where physics says they are not
    assert abs(polar.partials["k"]["yles"][1]) > 1e-4
    assert abs(polar.partials["dCm_dCL"]["XYZref"][0]) > 1e-2
    assert abs(polar.partials["k"]["mach"]) > 1e-5


# --------------------------------------------------------------------------- memory


def test_memory_flat_over_500_geometries(make_wing):
    eng = LatticeEngine(cache_size=0)
    rng = np.random.default_rng(7)

    def wing(i: int) -> HalfWing:
        return make_wing(
            area=100.0 + 40.0 * rng.random(),
            aspect_ratio=7.0 + 4.0 * rng.random(),
            taper=0.15 + 0.3 * rng.random(),
            sweep_c4_deg=30.0 * rng.random(),
            dihedral_deg=6.0 * rng.random(),
        )

    for i in range(10):  # warm-up: imports, first solver, first adjoint workspaces
        eng.solve_with_derivatives(wing(i), 0.5)
    start = _rss_mb()
    for i in range(500):
        mach = 0.8 * rng.random()
        if i % 50 == 0:
            eng.solve_with_derivatives(wing(i), mach)
        else:
            eng.solve(wing(i), mach)
    growth = _rss_mb() - start
    assert eng.densities == ((6, 20),)
    assert growth < 50.0, f"resident memory grew {growth:.1f} MB"
    eng.close()


# --------------------------------------------------------------------------- bad input


def _bad_wing(**change) -> dict:
    good = HalfWing([0.0, 9.3], [0.0, 17.2], [0.0, 0.0], [6.27, 1.0], 124.6, 4.2, 34.3, [3.0, 0.0, 0.0])
    args = {
        "xles": good.xles,
        "yles": good.yles,
        "zles": good.zles,
        "chords": good.chords,
        "Sref": good.Sref,
        "Cref": good.Cref,
        "Bref": good.Bref,
        "XYZref": good.XYZref,
    }
    args.update(change)
    return args


BAD_WINGS = {
    "negative chord": {"chords": [6.0, -1.0]},
    "zero chord": {"chords": [6.0, 0.0]},
    "zero span": {"yles": [0.0, 0.0]},
    "negative span": {"yles": [0.0, -3.0]},
    "root below symmetry plane": {"yles": [-1.0, 17.0]},
    "NaN chord": {"chords": [np.nan, 1.0]},
    "inf chord": {"chords": [np.inf, 1.0]},
    "NaN Sref": {"Sref": np.nan},
    "Sref = 0": {"Sref": 0.0},
    "negative Cref": {"Cref": -4.0},
    "Bref = inf": {"Bref": np.inf},
    "NaN sweep": {"xles": [0.0, np.nan]},
    "sweep near 90 deg": {"xles": [0.0, 1e5]},
    "NaN XYZref": {"XYZref": [np.nan, 0.0, 0.0]},
    "XYZref wrong size": {"XYZref": [1.0, 0.0]},
    "XYZref off the symmetry plane": {"XYZref": [3.0, 2.0, 0.0]},
    "three sections": {"chords": [6.0, 3.0, 1.0]},
    "text chord": {"chords": ["a", "b"]},
}


@pytest.mark.parametrize("change", BAD_WINGS.values(), ids=BAD_WINGS.keys())
def test_bad_wing_rejected(change):
    with pytest.raises(LatticeInputError):
        HalfWing(**_bad_wing(**change))


BAD_CALLS = {
    "Mach = 1": {"mach": 1.0},
    "Mach above cap": {"mach": MACH_MAX + 1e-9},
    "Mach 1.5": {"mach": 1.5},
    "negative Mach": {"mach": -0.1},
    "NaN Mach": {"mach": np.nan},
    "0 spanwise panels": {"nspan": 0},
    "0 chordwise panels": {"nchord": 0},
    "26x200": {"nchord": 26, "nspan": 200},
    "40x200": {"nchord": 40, "nspan": 200},
    "nspan above strip limit": {"nchord": 1, "nspan": 501},
    "float nspan": {"nspan": 20.0},
    "bool nchord": {"nchord": True},
    "NaN alpha": {"alpha_deg": np.nan},
    "alpha 90": {"alpha_deg": 90.0},
}


@pytest.mark.parametrize("change", BAD_CALLS.values(), ids=BAD_CALLS.keys())
def test_bad_call_rejected_before_fortran(change, b738):
    eng = LatticeEngine()  # no solver yet: a rejected call must not create one
    args = {"mach": 0.5, "nchord": 6, "nspan": 20}
    args.update(change)
    alpha = args.pop("alpha_deg", None)
    with pytest.raises(LatticeInputError) as info:
        if alpha is None:
            eng.solve(b738, **args)
        else:
            eng.evaluate(b738, alpha_deg=alpha, **args)
    assert isinstance(info.value, ValueError) and isinstance(info.value, LatticeError)
    assert eng.densities == ()
    eng.close()


def test_bad_engine_options(b738):
    for alphas in [(0.0, 2.0), (0.0, 2.0, 2.0), (0.0, np.nan, 4.0)]:
        with pytest.raises(LatticeInputError):
            LatticeEngine(alphas_deg=alphas)
    with pytest.raises(LatticeInputError):
        LatticeEngine(cache_size=-1)
    eng = LatticeEngine()
    with pytest.raises(LatticeInputError):
        eng.solve({"chords": [1.0, 1.0]}, 0.5)
    eng.close()
    with pytest.raises(LatticeError):
        eng.solve(b738, 0.5)


_CHILD = """
import sys
sys.path.insert(0, {root!r})
import numpy as np
from cdadt_openavl.lattice import HalfWing, LatticeEngine, LatticeInputError
w = dict(xles=[0.0, 9.3], yles=[0.0, 17.2], zles=[0.0, 0.0], chords=[6.27, 1.0],
         Sref=124.6, Cref=4.2, Bref=34.3, XYZref=[3.0, 0.0, 0.0])
eng = LatticeEngine()
wing = HalfWing(**w)
ref = eng.solve(wing, 0.5).k  # a live solver, so optvl is loaded and could be hurt
attempts = [
    ("0 spanwise", lambda: eng.solve(wing, 0.5, nspan=0)),
    ("26x200", lambda: eng.solve(wing, 0.5, nchord=26, nspan=200)),
    ("40x200", lambda: eng.solve(wing, 0.5, nchord=40, nspan=200)),
    ("NaN alpha", lambda: eng.evaluate(wing, 0.5, float("nan"))),
    ("Mach 1", lambda: eng.solve(wing, 1.0)),
    ("zero span", lambda: eng.solve(HalfWing(**{{**w, "yles": [0.0, 0.0]}}), 0.5)),
    ("NaN chord", lambda: eng.solve(HalfWing(**{{**w, "chords": [float("nan"), 1.0]}}), 0.5)),
]
for name, call in attempts:
    try:
        call()
    except LatticeInputError:
        print("raised:", name, flush=True)
    else:
        print("NOT raised:", name, flush=True)
assert eng.solve(wing, 0.5).k == ref
print("survived", flush=True)
sys.exit(17)  # distinctive: LAPACK's silent process exit would give 0
"""


def test_nasty_inputs_in_subprocess(plugin_root):
    script = _CHILD.format(root=plugin_root)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 17, proc.stdout + proc.stderr
    assert "NOT raised" not in proc.stdout
    assert proc.stdout.count("raised:") == 7
    assert "survived" in proc.stdout


# --------------------------------------------------------------------------- process hygiene


def test_fd_capture_catches_low_level_writes(capfd):
    cap = FdCapture()
    with cap:
        os.write(1, b"to fd one\n")
        os.write(2, b"to fd two\n")
    assert cap.text == "to fd one\nto fd two\n"
    with cap:  # reusable, truncated on entry
        os.write(1, b"x")
    assert cap.text == "x"
    cap.close()
    out, err = capfd.readouterr()
    assert "fd one" not in out and "fd two" not in err


def test_fortran_failure_message_becomes_exception(b738):
    eng = LatticeEngine()
    eng.solve(b738, 0.5)
    # Force a genuine Fortran message through the capture: an unreachable trim target.
    with pytest.raises(LatticeError, match="Cannot trim|Trim convergence"):
        with eng._session(b738, 0.5, 6, 20) as slot:
            slot.solver.set_constraint("alpha", "CL", 1e3)
            slot.solver.execute_run()
    assert eng.densities == ()  # the solver in an unknown state was retired
    assert eng.solve(b738, 0.5).k > 0.0
    eng.close()


def test_concurrent_use_is_refused(b738):
    eng = LatticeEngine()
    eng.solve(b738, 0.5)
    errors = []
    with eng._session(b738, 0.5, 6, 20):

        def other() -> None:
            try:
                eng.solve(b738, 0.6)
            except LatticeError as exc:
                errors.append(exc)

        thread = threading.Thread(target=other)
        thread.start()
        thread.join()
    assert len(errors) == 1
    eng.close()


_CLEANUP_CHILD = """
import os, sys
sys.path.insert(0, {root!r})
from cdadt_openavl.lattice import HalfWing, LatticeEngine
eng = LatticeEngine()
w = HalfWing([0.0, 9.3], [0.0, 17.2], [0.0, 0.0], [6.27, 1.0], 124.6, 4.2, 34.3, [3.0, 0.0, 0.0])
eng.solve(w, 0.5)
eng.solve(w, 0.5, nchord=4, nspan=10)
for path in eng._tmp_dirs:
    print("dir", path)
print("link_created", eng._link_state["created"])
"""


def test_temporary_library_copies_removed_at_exit(plugin_root):
    script = _CLEANUP_CHILD.format(root=plugin_root)
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    dirs = [line.split(" ", 1)[1] for line in proc.stdout.splitlines() if line.startswith("dir ")]
    assert len(dirs) == 2
    for path in dirs:
        assert not Path(path).exists(), path


# --------------------------------------------------------------------------- Mach interpolation


@pytest.mark.parametrize("variable", ["mach", "pg"])
def test_mach_weights_properties(variable):
    samples = np.array([0.0, 0.3, 0.5, 0.7, 0.85])
    lo = -0.1 if variable == "mach" else 0.0
    m = np.linspace(lo, 0.95, 211)  # includes extrapolation beyond 0.85
    w, dw = mach_weights(samples, m, variable)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-13)
    np.testing.assert_allclose(dw.sum(axis=1), 0.0, atol=1e-11)

    # functions linear in the spline variable are reproduced exactly, also outside
    def var(x):
        return x if variable == "mach" else 1.0 / np.sqrt(1.0 - x**2)

    np.testing.assert_allclose(w @ (2.0 + 3.0 * var(samples)), 2.0 + 3.0 * var(m), atol=1e-11)
    # interpolating property and derivative consistency
    np.testing.assert_allclose(mach_weights(samples, samples, variable)[0], np.eye(5), atol=1e-13)
    h = 1e-6
    mm = np.clip(m, h, None)
    fd = (mach_weights(samples, mm + h, variable)[0] - mach_weights(samples, mm - h, variable)[0]) / (2 * h)
    np.testing.assert_allclose(mach_weights(samples, mm, variable)[1], fd, atol=1e-6)
    # C1 across knots (C2 by construction): slopes from both sides agree
    for knot in samples[1:-1]:
        left = mach_weights(samples, knot - 1e-9, variable)[1]
        right = mach_weights(samples, knot + 1e-9, variable)[1]
        np.testing.assert_allclose(left, right, atol=1e-6)
    if variable == "pg":  # like the lattice, the interpolant is flat at M = 0
        np.testing.assert_allclose(mach_weights(samples, 0.0)[1], 0.0, atol=1e-14)
        with pytest.raises(LatticeInputError):
            mach_weights(samples, 1.0)


def test_interpolate_values_and_shapes():
    samples = np.linspace(0.0, 0.85, 6)
    vals = np.stack([np.sin(3 * samples), np.cos(2 * samples)], axis=1)  # (6, 2)
    # "pg" suits functions of the Prandtl-Glauert factor (even in M), not sin(3 M)
    v, dv = interpolate(samples, vals, 0.61, variable="mach")
    assert v.shape == (2,) and dv.shape == (2,)
    assert v[0] == pytest.approx(np.sin(1.83), abs=2e-3)
    vv, dvv = interpolate(samples, vals, [0.1, 0.61], variable="mach")
    assert vv.shape == (2, 2)
    np.testing.assert_allclose(vv[1], v)
    np.testing.assert_allclose(dvv[1], dv)
    with pytest.raises(LatticeInputError):
        mach_weights([0.5, 0.3], 0.4)
    with pytest.raises(LatticeInputError):
        interpolate(samples, vals[:3], 0.4)
    with pytest.raises(LatticeInputError):
        interpolate(samples, vals, 0.4, variable="beta")


def test_interpolated_polar_tracks_lattice(engine, b738):
    samples = np.array([0.0, 0.3, 0.5, 0.65, 0.78, 0.85])
    ks = np.array([engine.solve(b738, m).k for m in samples])
    k_interp, dk_interp = interpolate(samples, ks, 0.72)
    exact = engine.solve_with_derivatives(b738, 0.72)
    assert k_interp == pytest.approx(exact.k, rel=2e-3)
    assert dk_interp == pytest.approx(exact.partials["k"]["mach"], rel=5e-2)
