"""Time the ``b738_wing`` optimization with four drag sources and two kinds of totals, in one process.

    .venv/bin/python benchmarks/optimize_wing.py [--only a,b,c,d] [--maxiter N]

Needs ``openaerostruct`` for (c); see ``benchmarks/README.md``. Every run is the shipped
``core/cdadt/cases/b738_wing.toml`` problem (block fuel over S_ref, AR, sweep and taper, TOFL,
span and throttle constraints, SLSQP), flown by :class:`cdadt.adapter.drivers.optimize.OptimizationStudy`:

(a) ``parabolic_polar``, analytic totals;
(b) ``vortex_lattice``, analytic totals (cold workspace);
(c) OpenConcept's ``VLMDragPolar`` in the same mission (as in ``mission_vortex_lattice.py``: its
    default 2 x 6 OpenAeroStruct mesh, viscous and wave drag off, the parasite buildup's CD0 as
    ``CD_nonwing``), analytic totals; it retrains its surrogate whenever the planform moves;
(d) ``parabolic_polar`` with OpenMDAO's forward finite-difference totals over the converged mission
    (``approx_totals``: here only, as the thing analytic totals are measured against).

Printed per run: wall time (whole run, and the driver alone after the baseline's staged start),
iterations, mission evaluations, gradient evaluations and the optimum; then the ratios against
the targets (b) <= 1.3 x (a), (c) / (b) >= 10, (d) / (a) >= 3, on the driver time and on the
whole run. A run that does not converge is reported as such; its time still counts.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ["OPENMDAO_REPORTS"] = "0"  # before OpenMDAO is imported

import openmdao.api as om

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mission_vortex_lattice import VLMDragPolarSizingAnalysis
from ratios import RatioLog

from cdadt.adapter.drivers.optimize import OptimizationResult, OptimizationStudy
from cdadt.adapter.solve.study import Study
from cdadt.cases import load_case, optimize_case_path

TARGETS = (("b", "a", "<=", 1.3), ("c", "b", ">=", 10.0), ("d", "a", ">=", 3.0))


def finite_difference_totals(problem: om.Problem) -> None:
    """(d): OpenMDAO's forward-difference totals of the converged mission instead of the analytic ones."""
    problem.model.approx_totals(method="fd")


class VLMDragPolarStudy(Study):
    """(c): the same problem and mission with OpenConcept's VLMDragPolar as the drag."""

    def build_problem(self, model: Any, workspace: object) -> om.Problem:
        """VLMDragPolar's aircraft in the sizing mission; Newton as in the case."""
        mission, solver = self.case.mission, self.case.solver
        self.progress("setting up the mission: VLMDragPolar")
        problem = om.Problem(
            VLMDragPolarSizingAnalysis(
                num_nodes=mission.num_nodes, loads_model=None, aircraft=self.case.aircraft_inputs()
            ),
            reports=False,
        )
        newton = problem.model.nonlinear_solver = om.NewtonSolver(iprint=-1, solve_subsystems=True)
        for option in ("maxiter", "atol", "rtol"):
            newton.options[option] = getattr(solver, option)
        # Its Newton stalls near 1e-8 relative (mission_vortex_lattice.py): stop there, not fail.
        newton.options["stall_limit"] = 3
        newton.options["stall_tol"] = 1e-3
        newton.options["err_on_non_converge"] = False
        newton.linesearch = om.BoundsEnforceLS(print_bound_enforce=False)
        problem.model.linear_solver = om.DirectSolver()
        return problem


@dataclass
class Run:
    label: str
    result: OptimizationResult
    wall: float
    driver: float


def fly(label: str, maxiter: int | None) -> Run:
    settings = [] if maxiter is None else [f"optimize.driver.maxiter={maxiter}"]
    model = "vortex_lattice" if label == "b" else "parabolic_polar"
    case = load_case(optimize_case_path(), model=model, settings=settings)
    stages: list[float] = []

    def progress(line: str) -> None:
        if line.startswith("optimizing"):
            stages.append(time.perf_counter())

    study = OptimizationStudy(
        case,
        progress=progress,
        configure=finite_difference_totals if label == "d" else None,
        study=VLMDragPolarStudy if label == "c" else Study,
    )
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        result = study.optimize()
    end = time.perf_counter()
    driver = end - stages[0] if stages else float("nan")
    if study.workspace is not None and hasattr(study.workspace, "close"):
        study.workspace.close()
    return Run(label, result, end - start, driver)


NAMES = {
    "a": "parabolic_polar",
    "b": "vortex_lattice",
    "c": "VLMDragPolar",
    "d": "parabolic_polar, FD totals",
}


def describe(run: Run) -> str:
    result = run.result
    design = ", ".join(f"{name.split('|')[-1]} {report.final:.4g}" for name, report in result.design.items())
    status = "converged" if result.success else f"NOT converged ({result.message})"
    return (
        f"({run.label}) {NAMES[run.label]:28s} wall {run.wall:8.1f} s, driver {run.driver:8.1f} s, "
        f"{result.iterations:3d} iterations, {result.mission_evaluations:3d} mission evaluations "
        f"({result.failed_evaluations} failed), {result.gradient_evaluations:3d} gradients; {status}\n"
        f"      block fuel {result.objective_initial:,.1f} -> {result.objective_final:,.1f} kg "
        f"({100.0 * result.objective_change:+.2f} %); {design}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", default="a,b,c,d", help="comma-separated subset of a,b,c,d (default all)")
    parser.add_argument("--maxiter", type=int, default=None, help="override the case's optimize.driver.maxiter")
    args = parser.parse_args()
    labels = [label.strip() for label in args.only.split(",") if label.strip()]
    warnings.filterwarnings("ignore")
    runs = {}
    print("b738_wing optimization (core/cdadt/cases/b738_wing.toml), one process", flush=True)
    for label in labels:
        runs[label] = fly(label, args.maxiter)
        print(describe(runs[label]), flush=True)
    print("\nratios (driver time; whole run in brackets):")
    log = RatioLog(__file__)
    for numerator, denominator, sense, target in TARGETS:
        if numerator in runs and denominator in runs:
            top, bottom = runs[numerator], runs[denominator]
            ratio = log.add(f"driver time: ({numerator}) / ({denominator})", top.driver / bottom.driver, sense, target)
            print(
                f"  ({numerator}) / ({denominator}) = {ratio.value:7.2f}  [{top.wall / bottom.wall:6.2f}]  "
                f"{ratio.verdict()}"
            )
    log.save()


if __name__ == "__main__":
    main()
