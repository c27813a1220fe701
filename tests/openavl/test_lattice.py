# SPDX-License-Identifier: GPL-3.0-or-later
"""Tests of the vortex-lattice engine (cdadt_openavl.lattice)."""

import os
import shlex
import shutil
import signal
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
    chebyshev_samples,
    interpolate,
    lebesgue_constant,
    mach_weights,
)
from cdadt_openavl.lattice import loading as loading_module
from cdadt_openavl.lattice.mach import slope_mismatch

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


@pytest.mark.parametrize("mach", [0.0, 0.5, MACH_MAX])
def test_every_coefficient_is_exactly_zero_at_zero_incidence(engine, make_wing, mach):
    # Why a polar's sample at alpha = 0 is not solved: flat, untwisted sections carry no circulation there.
    wings = (
        make_wing(),
        make_wing(sweep_c4_deg=35.0, taper=0.2),
        make_wing(20.0, 6.0, 1.4),
        make_wing(dihedral_deg=6.0),
    )
    for wing in wings:
        forces = engine.evaluate(wing, mach, 0.0)
        assert all(value == 0.0 for value in forces.values()), forces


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


_LINK = "/tmp/optvl.libs"  # where optvl's MExt puts it, whatever TMPDIR says

_SOLVING_CHILD = """
import os, sys, time
from cdadt_openavl.lattice import HalfWing, LatticeEngine
eng = LatticeEngine()
w = HalfWing([0.0, 9.3], [0.0, 17.2], [0.0, 0.0], [6.27, 1.0], 124.6, 4.2, 34.3, [3.0, 0.0, 0.0])
print("k", eng.solve(w, 0.5).k, flush=True)
eng.solve(w, 0.5, nchord=4, nspan=10)
print("link", os.path.lexists({link!r}), flush=True)
print("ready", flush=True)
if {wait}:
    time.sleep(120)
"""


def _needed_under_tmp() -> list[str]:
    """The top-level entries of /tmp this interpreter runs from: a venv or checkout that lives there."""
    import cdadt
    import cdadt_openavl

    needed = set()
    for path in (sys.prefix, sys.executable, cdadt.__file__, cdadt_openavl.__file__):
        parts = Path(path).resolve().parts
        if len(parts) > 2 and parts[:2] == ("/", "tmp"):
            needed.add(parts[2])
    return sorted(needed)


def _private_tmp(tmp_path: Path, script: str) -> subprocess.Popen:
    """Run ``script`` with its own /tmp (the bind-mounted ``tmp_path/tmp``), in mount and user namespaces.

    MExt hard-codes /tmp/optvl.libs, so a private TMPDIR alone would still share the link with every
    other optvl process on the machine; planting a stale one there would break them. A venv or
    checkout that itself lives under /tmp stays visible at its own path inside the private one.
    """
    if shutil.which("unshare") is None:
        pytest.skip("needs unshare(1) for a private /tmp")
    private = tmp_path / "tmp"
    private.mkdir(exist_ok=True)
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", 'mount --bind "$0" /tmp', str(private)], capture_output=True)
    if probe.returncode != 0:
        pytest.skip(f"no private /tmp (user and mount namespaces): {probe.stderr.decode().strip()}")
    keep = ""
    for name in _needed_under_tmp():
        (private / name).mkdir(exist_ok=True)
        keep += f'mount --bind {shlex.quote("/tmp/" + name)} "$0"/{shlex.quote(name)} && '
    command = keep + 'mount --rbind "$0" /tmp && exec "$1" -c "$2"'
    env = {**os.environ, "TMPDIR": "/tmp"}
    return subprocess.Popen(
        ["unshare", "-rm", "sh", "-c", command, str(private), sys.executable, script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _leftovers(private: Path) -> list[str]:
    """optvl's link and any library copy MExt left in the private /tmp."""
    found = [p.name for p in private.iterdir() if p.name == "optvl.libs"]
    found += [str(p) for p in private.glob("tmp*/libavl*.so")]
    return found


@pytest.mark.slow
def test_a_run_ended_by_sigterm_leaves_nothing_in_tmp(tmp_path):
    proc = _private_tmp(tmp_path, _SOLVING_CHILD.format(link=_LINK, wait=True))
    try:
        lines = []
        for line in proc.stdout:  # two solvers built, so two chances to leave things behind
            lines.append(line)
            if line.startswith("ready"):
                break
        assert any(line.startswith("k 0.03") for line in lines), "".join(lines) + proc.stderr.read()
        assert "link False\n" in lines  # not even while running
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == -signal.SIGTERM
    assert _leftovers(tmp_path / "tmp") == []


@pytest.mark.slow
def test_a_stale_link_left_by_another_process_is_removed_and_said(tmp_path):
    private = tmp_path / "tmp"
    private.mkdir()
    (private / "optvl.libs").symlink_to(tmp_path / "deleted-venv" / "optvl.libs")  # dangling
    proc = _private_tmp(tmp_path, _SOLVING_CHILD.format(link=_LINK, wait=False))
    out, err = proc.communicate(timeout=120)
    # before: "could not build the optvl solver: [Errno 17] File exists", in every later run
    assert proc.returncode == 0, out + err
    assert "k 0.03" in out
    assert f"removed the stale symbolic link {_LINK} -> {tmp_path / 'deleted-venv' / 'optvl.libs'}" in err
    assert _leftovers(private) == []


def test_a_stale_link_that_cannot_be_removed_is_reported(tmp_path, monkeypatch):
    link = tmp_path / "optvl.libs"
    link.symlink_to(tmp_path / "gone")

    def refuse(path):
        raise PermissionError(1, "Operation not permitted", path)

    monkeypatch.setattr(loading_module.os, "unlink", refuse)
    with pytest.raises(LatticeError, match=rf"{link} is a stale symbolic link .*Operation not permitted.*rm {link}"):
        loading_module.remove_stale_link(str(link))
    monkeypatch.undo()
    valid = tmp_path / "valid.libs"
    valid.symlink_to(tmp_path)
    assert loading_module.remove_stale_link(str(valid)) is None and valid.is_symlink()  # a live link is kept
    assert loading_module.remove_stale_link(str(link)) == str(tmp_path / "gone") and not link.is_symlink()


# --------------------------------------------------------------------------- Mach interpolation


def _beta(mach):
    return np.sqrt(1.0 - np.asarray(mach) ** 2)


def test_mach_weights_are_the_polynomial_in_beta_through_the_samples():
    samples = chebyshev_samples(0.0, MACH_MAX, 6)
    m = np.linspace(0.0, MACH_MAX, 181)
    w, dw = mach_weights(samples, m)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-13)
    np.testing.assert_allclose(dw.sum(axis=1), 0.0, atol=1e-11)
    np.testing.assert_array_equal(mach_weights(samples, samples)[0], np.eye(6))  # exact at the samples
    # any polynomial of degree 5 in beta, and its Mach slope, is reproduced exactly
    coefficients = np.array([0.3, -1.2, 0.7, 2.0, -0.4, 0.9])
    poly = np.polynomial.Polynomial(coefficients)
    np.testing.assert_allclose(w @ poly(_beta(samples)), poly(_beta(m)), atol=1e-12)
    slope = poly.deriv()(_beta(m)) * (-m / _beta(m))
    np.testing.assert_allclose(dw @ poly(_beta(samples)), slope, atol=1e-10)
    # the slope is the derivative of the weights, and it is zero at M = 0 like the lattice's
    h = 1e-6
    mm = np.clip(m, h, MACH_MAX - h)
    fd = (mach_weights(samples, mm + h)[0] - mach_weights(samples, mm - h)[0]) / (2 * h)
    np.testing.assert_allclose(mach_weights(samples, mm)[1], fd, atol=1e-6)
    np.testing.assert_array_equal(mach_weights(samples, 0.0)[1], 0.0)
    # two samples: linear in beta
    w2, _ = mach_weights((0.2, 0.6), 0.4)
    np.testing.assert_allclose(w2 @ _beta([0.2, 0.6]), _beta(0.4), rtol=1e-14)


def test_chebyshev_samples_and_the_lebesgue_constant():
    samples = chebyshev_samples(0.0, 0.9, 9)
    assert len(samples) == 9 and samples[0] == 0.0 and samples[-1] == 0.9
    assert np.all(np.diff(samples) > 0.0)
    assert np.all(np.diff(_beta(samples)) < 0.0)
    assert lebesgue_constant(samples) < 2.5  # a near-optimal placement
    assert lebesgue_constant((0.2, 0.6)) == pytest.approx(1.0)
    assert lebesgue_constant(np.linspace(0.0, 0.9, 9)) > 1e4  # equally spaced in Mach: Runge
    with pytest.raises(LatticeInputError, match="count must be an integer >= 2"):
        chebyshev_samples(0.0, 0.9, 1)


@pytest.mark.parametrize(
    "samples",
    [[], [0.5], [0.5, 0.3], [0.0, np.nan], [0.0, 1.0], [-0.1, 0.5], ["a", "b"]],
    ids=["empty", "one", "decreasing", "NaN", "Mach 1", "negative", "text"],
)
def test_bad_mach_samples_are_named(samples):
    with pytest.raises(LatticeInputError, match="Mach samples must"):
        mach_weights(samples, 0.4)


def test_interpolate_values_and_shapes():
    samples = chebyshev_samples(0.0, 0.85, 6)
    # smooth functions of beta (even in Mach, as the lattice is), (6, 2)
    vals = np.stack([np.cos(3 * np.asarray(samples)), 1.0 / _beta(samples)], axis=1)
    v, dv = interpolate(samples, vals, 0.61)
    assert v.shape == (2,) and dv.shape == (2,)
    assert v[0] == pytest.approx(np.cos(1.83), abs=1e-4)
    assert dv[0] == pytest.approx(-3.0 * np.sin(1.83), rel=1e-2)
    vv, dvv = interpolate(samples, vals, [0.1, 0.61])
    assert vv.shape == (2, 2)
    np.testing.assert_allclose(vv[1], v)
    np.testing.assert_allclose(dvv[1], dv)
    with pytest.raises(LatticeInputError):
        interpolate(samples, vals[:3], 0.4)
    with pytest.raises(LatticeInputError):
        mach_weights(samples, 1.0)


def test_slope_mismatch_measures_the_interpolant_against_the_adjoint(engine, b738):
    def sampled(samples):
        polars = [engine.solve_with_derivatives(b738, m, moments=False) for m in samples]
        return np.array([p.k for p in polars]), np.array([p.partials["k"]["mach"] for p in polars])

    dense = chebyshev_samples(0.0, MACH_MAX, 9)
    coarse = (0.0, 0.5, MACH_MAX)
    dense_miss = np.abs(slope_mismatch(dense, *sampled(dense)))
    coarse_miss = np.abs(slope_mismatch(coarse, *sampled(coarse)))
    scale = np.abs(sampled(dense)[1]).max()
    assert dense_miss.max() < 1e-4 * scale
    assert coarse_miss.max() > 1e-2 * scale
