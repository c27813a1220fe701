"""AerodynamicLoadsComp: values, analytic partials, sparsity, errors and the workspace.

Partials are verified two ways. Complex step cannot be used: a loads model is real-valued code
(the component refuses it, tested below). So (1) ``check_partials`` with central finite
differences, step 1e-7 relative, agreeing to 1e-6 relative; and (2) the polar's partials
against formulas written out here by hand, independently of ``PolarLoads.drag_gradients``, to
1e-13. ``test_wrong_gradient_is_caught`` proves check (1) can fail.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import openmdao.api as om
import pytest
from openmdao.utils.assert_utils import assert_check_partials

from cdadt.adapter import AerodynamicLoadsComp
from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt_polar import PolarLoads

NN = 4
POINT = {
    "fltcond|CL": np.array([0.3, 0.5, 0.62, 0.71]),
    "fltcond|q": np.array([9000.0, 12000.0, 14500.0, 5000.0]),
    "fltcond|M": np.array([0.3, 0.55, 0.78, 0.6]),
    "fltcond|h": np.array([0.0, 3000.0, 10668.0, 4500.0]),
    "CD0": np.array([0.018, 0.0185, 0.0191, 0.02]),
    "ac|geom|wing|S_ref": 124.6,
    "ac|geom|wing|AR": 9.45,
    "ac|geom|wing|c4sweep": 25.0,
    "ac|geom|wing|taper": 0.159,
    "ac|aero|polar|e": 0.801,
}


class EverythingLoads(AerodynamicLoads):
    """Test-only model whose CD depends on every gradient name, Mach and altitude."""

    model_name = "everything"
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = (*AerodynamicLoads.GRADIENT_NAMES, "mach", "altitude")

    def __init__(self, e: float, cd0: np.ndarray) -> None:
        self.e, self.cd0 = e, np.asarray(cd0)

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
        return cls(span_efficiency, zero_lift_drag)

    def _parts(self, c: FlightCondition, p: Planform):
        beta = np.sqrt(1.0 - c.mach**2)  # Prandtl-Glauert on the zero-lift drag
        reynolds = 1.0 + 1e-5 * c.altitude
        shape = (1.0 + 1e-4 * p.sweep**2) * (1.0 + 0.1 * (p.taper - 0.3) ** 2)
        k = shape / (np.pi * self.e * p.aspect_ratio)
        return beta, reynolds, shape, k

    def coefficients(self, c, p):
        beta, reynolds, _, k = self._parts(c, p)
        cd = self.cd0 * reynolds / beta + k * c.CL**2 + 1e-5 * p.area
        return AeroCoefficients(CL=c.CL, CD=cd, Cm=-0.1 * c.CL)

    def drag_gradients(self, c, p):
        beta, reynolds, shape, k = self._parts(c, p)
        induced = k * c.CL**2
        one = np.ones_like(c.CL)
        return {
            "CL": 2.0 * k * c.CL,
            "CD0": reynolds / beta,
            "e": -induced / self.e,
            "area": 1e-5 * one,
            "AR": -induced / p.aspect_ratio,
            "sweep": induced / shape * 2e-4 * p.sweep * (1.0 + 0.1 * (p.taper - 0.3) ** 2),
            "taper": induced / shape * (1.0 + 1e-4 * p.sweep**2) * 0.2 * (p.taper - 0.3),
            "mach": self.cd0 * reynolds * c.mach / beta**3,
            "altitude": self.cd0 * 1e-5 / beta,
        }


class MachLoads(PolarLoads):
    """Test-only polar with a compressibility term: CD depends on Mach, as a lattice's does."""

    model_name = "mach_polar"
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = (*PolarLoads.DRAG_DEPENDS_ON, "mach")

    def coefficients(self, c, p):
        base = super().coefficients(c, p)
        return AeroCoefficients(CL=base.CL, CD=base.CD + 0.01 * c.mach**3)

    def drag_gradients(self, c, p):
        return {**super().drag_gradients(c, p), "mach": 0.03 * c.mach**2}


class WrongLoads(PolarLoads):
    """Test-only polar whose CL gradient is deliberately wrong by 1%."""

    model_name = "wrong_polar"

    def drag_gradients(self, c, p):
        gradients = super().drag_gradients(c, p)
        return {**gradients, "CL": 1.01 * gradients["CL"]}


def make_problem(model, *, point=POINT, coefficients=False, workspace=None, force_alloc_complex=False):
    problem = om.Problem(reports=False)
    problem.model.add_subsystem(
        "loads",
        AerodynamicLoadsComp(num_nodes=NN, model=model, workspace=workspace, coefficients=coefficients),
        promotes=["*"],
    )
    problem.setup(force_alloc_complex=force_alloc_complex)
    for name, value in point.items():
        problem.set_val(name, value)
    problem.run_model()
    return problem


def check(problem, **options):
    return problem.check_partials(
        method="fd", form="central", step=1e-7, step_calc="rel_avg", compact_print=True, out_stream=None, **options
    )


def declared(problem) -> set[tuple[str, str]]:
    # OpenMDAO has no public listing of declared partials; the sub-Jacobian table is it.
    # It also holds each output's own residual diagonal, which is not a partial of the physics.
    pairs = {(of.split(".", 1)[1], wrt.split(".", 1)[1]) for of, wrt in problem.model.loads._subjacs_info}
    return {(of, wrt) for of, wrt in pairs if of != wrt}


def test_polar_drag_is_cd_q_s():
    problem = make_problem(PolarLoads)
    cl, q = POINT["fltcond|CL"], POINT["fltcond|q"]
    cd = POINT["CD0"] + cl**2 / (np.pi * POINT["ac|aero|polar|e"] * POINT["ac|geom|wing|AR"])
    np.testing.assert_allclose(problem.get_val("drag"), cd * q * POINT["ac|geom|wing|S_ref"], rtol=1e-14)


def test_polar_partials_match_hand_derivatives():
    problem = make_problem(PolarLoads)
    wrt = ["fltcond|CL", "fltcond|q", "CD0", "ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|aero|polar|e"]
    totals = problem.compute_totals(of=["drag"], wrt=wrt)
    cl, q, cd0 = POINT["fltcond|CL"], POINT["fltcond|q"], POINT["CD0"]
    s, ar, e = POINT["ac|geom|wing|S_ref"], POINT["ac|geom|wing|AR"], POINT["ac|aero|polar|e"]
    induced = cl**2 / (np.pi * e * ar)
    expected = {
        "fltcond|CL": np.diag(q * s * 2.0 * cl / (np.pi * e * ar)),
        "fltcond|q": np.diag(s * (cd0 + induced)),
        "CD0": np.diag(q * s),
        "ac|geom|wing|S_ref": (q * (cd0 + induced))[:, None],
        "ac|geom|wing|AR": (-q * s * induced / ar)[:, None],
        "ac|aero|polar|e": (-q * s * induced / e)[:, None],
    }
    for name, value in expected.items():
        np.testing.assert_allclose(totals["drag", name], value, rtol=1e-13, atol=1e-12, err_msg=name)


def test_polar_partials_pass_finite_differences():
    assert_check_partials(check(make_problem(PolarLoads)), atol=1e-6, rtol=1e-6)


def test_polar_declares_exactly_its_dependencies():
    pairs = declared(make_problem(PolarLoads))
    expected = {"fltcond|q", "ac|geom|wing|S_ref", "fltcond|CL", "CD0", "ac|aero|polar|e", "ac|geom|wing|AR"}
    assert pairs == {("drag", wrt) for wrt in expected}


def test_partials_are_diagonal_per_node_and_one_column_per_scalar():
    problem = make_problem(EverythingLoads)
    subjacs = problem.model.loads._subjacs_info
    for wrt in ("fltcond|CL", "fltcond|q", "fltcond|M", "fltcond|h", "CD0"):
        info = subjacs["loads.drag", f"loads.{wrt}"]
        assert list(info["rows"]) == list(range(NN)) and list(info["cols"]) == list(range(NN)), wrt
    for wrt in ("ac|geom|wing|S_ref", "ac|geom|wing|AR", "ac|geom|wing|c4sweep", "ac|geom|wing|taper"):
        info = subjacs["loads.drag", f"loads.{wrt}"]
        assert list(info["rows"]) == list(range(NN)) and list(info["cols"]) == [0] * NN, wrt


def test_every_name_mach_and_altitude_pass_finite_differences():
    problem = make_problem(EverythingLoads, coefficients=True)
    data = check(problem)
    wrts = {wrt for of, wrt in declared(problem) if of == "drag"}
    assert wrts == {
        "fltcond|CL",
        "fltcond|q",
        "fltcond|M",
        "fltcond|h",
        "CD0",
        "ac|geom|wing|S_ref",
        "ac|geom|wing|AR",
        "ac|geom|wing|c4sweep",
        "ac|geom|wing|taper",
        "ac|aero|polar|e",
    }
    assert_check_partials({"loads": {k: v for k, v in data["loads"].items() if k[0] in ("drag", "CD")}}, 1e-6, 1e-6)


def test_mach_model_gets_a_diagonal_mach_partial():
    problem = make_problem(MachLoads)
    pairs = declared(problem)
    assert ("drag", "fltcond|M") in pairs and ("drag", "fltcond|h") not in pairs
    assert_check_partials(check(problem), atol=1e-6, rtol=1e-6)
    totals = problem.compute_totals(of=["drag"], wrt=["fltcond|M"])["drag", "fltcond|M"]
    q_s = POINT["fltcond|q"] * POINT["ac|geom|wing|S_ref"]
    np.testing.assert_allclose(totals, np.diag(q_s * 0.03 * POINT["fltcond|M"] ** 2), rtol=1e-13)


def test_negative_mach_and_q_of_a_newton_iterate_are_evaluated_consistently():
    # A line search can step fltcond|M and fltcond|q below zero; the residual must still exist
    # and its partials must still be the derivative of what compute returns.
    point = {**POINT, "fltcond|M": np.array([-0.2, 0.5, -0.7, 0.6]), "fltcond|q": np.array([-50.0, 1e4, 2e3, -3.0])}
    problem = make_problem(MachLoads, point=point)
    assert np.all(np.isfinite(problem.get_val("drag")))
    assert_check_partials(check(problem), atol=1e-6, rtol=1e-6)


def test_wrong_gradient_is_caught():
    data = check(make_problem(WrongLoads))
    with pytest.raises(ValueError, match="fltcond\\|CL"):
        assert_check_partials(data, atol=1e-6, rtol=1e-6)


def test_coefficients_are_output_when_asked():
    problem = make_problem(EverythingLoads, coefficients=True)
    np.testing.assert_allclose(problem.get_val("Cm"), -0.1 * POINT["fltcond|CL"])
    np.testing.assert_allclose(
        problem.get_val("drag"), problem.get_val("CD") * POINT["fltcond|q"] * POINT["ac|geom|wing|S_ref"]
    )


def test_loads_error_becomes_analysis_error_with_the_models_message():
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("loads", AerodynamicLoadsComp(num_nodes=NN, model=PolarLoads), promotes=["*"])
    problem.setup()
    problem.set_val("ac|aero|polar|e", 0.0)
    with pytest.raises(om.AnalysisError, match="parabolic_polar: span_efficiency must be positive"):
        problem.run_model()


def test_complex_step_is_refused_clearly():
    problem = make_problem(PolarLoads, force_alloc_complex=True)
    with pytest.raises(RuntimeError, match="cannot be complex-stepped"):
        problem.check_partials(method="cs", out_stream=None)


def test_model_option_must_be_a_loads_model():
    with pytest.raises(TypeError, match="AerodynamicLoads subclass"):
        AerodynamicLoadsComp(num_nodes=2, model=dict)


def test_partials_reuse_the_evaluation_of_compute_and_workspace_is_handed_to_build():
    class Counting(PolarLoads):
        model_name = "counting_polar"

        @classmethod
        def new_workspace(cls):
            return {"builds": 0}

        @classmethod
        def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None):
            workspace["builds"] += 1
            return super().build(planform=planform, span_efficiency=span_efficiency, zero_lift_drag=zero_lift_drag)

    workspace = Counting.new_workspace()
    problem = make_problem(Counting, workspace=workspace)
    assert workspace["builds"] == 1
    problem.compute_totals(of=["drag"], wrt=["fltcond|CL"])
    assert workspace["builds"] == 1  # the partials used the model compute built
    problem.set_val("fltcond|CL", POINT["fltcond|CL"] * 1.1)
    problem.run_model()
    totals = problem.compute_totals(of=["drag"], wrt=["fltcond|CL"])["drag", "fltcond|CL"]
    assert workspace["builds"] == 2  # a changed input is a new evaluation, for values and partials
    cl, q_s = 1.1 * POINT["fltcond|CL"], POINT["fltcond|q"] * POINT["ac|geom|wing|S_ref"]
    np.testing.assert_allclose(np.diag(totals), q_s * 2 * cl / (np.pi * 0.801 * 9.45), rtol=1e-13)


def test_missing_gradient_is_a_clear_error():
    class Missing(PolarLoads):
        model_name = "missing_polar"

        def drag_gradients(self, c, p):
            gradients = super().drag_gradients(c, p)
            del gradients["AR"]
            return gradients

    problem = make_problem(Missing)
    with pytest.raises(LoadsError, match="has no 'AR'"):
        problem.compute_totals(of=["drag"], wrt=["ac|geom|wing|AR"])


class OverflowingLoads(PolarLoads):
    """Test-only polar whose arithmetic fails the way an unguarded model's does."""

    model_name = "overflowing_polar"

    def coefficients(self, c, p):
        return AeroCoefficients(CL=c.CL, CD=1e300 ** float(p.aspect_ratio))  # OverflowError


class DividingLoads(PolarLoads):
    model_name = "dividing_polar"

    def drag_gradients(self, c, p):
        return {**super().drag_gradients(c, p), "CL": 1.0 / 0.0}  # ZeroDivisionError


@pytest.mark.parametrize(
    ("model", "error"), [(OverflowingLoads, "OverflowError"), (DividingLoads, "ZeroDivisionError")]
)
def test_arithmetic_failure_in_a_model_becomes_a_named_analysis_error(model, error):
    # Never a bare OverflowError out of compute(); the model and the failure are named.
    problem = om.Problem(reports=False)
    problem.model.add_subsystem("loads", AerodynamicLoadsComp(num_nodes=NN, model=model), promotes=["*"])
    problem.setup()
    for name, value in POINT.items():
        problem.set_val(name, value)
    with pytest.raises(om.AnalysisError, match=f"{model.model_name}: arithmetic failure \\({error}"):
        problem.run_model()
        problem.compute_totals("drag", "fltcond|CL")


def test_planform_overflow_inside_the_component_is_a_named_analysis_error():
    problem = make_problem(PolarLoads)
    problem.set_val("ac|geom|wing|taper", 1e300)
    with pytest.raises(om.AnalysisError, match="parabolic_polar: .*has no finite wing geometry"):
        problem.run_model()
