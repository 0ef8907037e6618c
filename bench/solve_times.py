"""Benchmark: build and solve times of the shipped tasks (not a test; prints a table, writes JSON).

    .venv/bin/python bench/solve_times.py [--repeats 10] [--out bench/solve_times.json]
                                          [--hessian exact|auto|limited-memory] [TASK ...]

Build = formulation + CasADi/IPOPT set-up (once per problem structure); solve = one IPOPT run
from the automatic initial guess on the compiled problem, repeated; validate = the
re-integration and every check of the first plan (hopper_planner.validation.validate, what
the simulator node does per verdict), repeated; replan = a solve from the first plan's state
REPLAN_ALONG s into it (hopper_planner.dense.start_along), warm-started from that plan shifted
in time (Planner.plan's warm_start and warm_along, what planner_node does; a zero-cost task's
warm start is first projected onto the constraints, and when that reaches the feasible stop
IPOPT is not run: "projected" counts those, "GN" their Gauss-Newton steps, "replan verdict"
re-integrates the last replan), repeated, against the same replan warm-started unshifted and
from the guess.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Optional

import casadi

from hopper_planner import dense, resources
from hopper_planner.planner import Planner
from hopper_planner.schedule_search import concrete_task
from hopper_planner.solver import PROJECTED_STATUS
from hopper_planner.task import load_task
from hopper_planner.validation import validate


REPLAN_ALONG = 0.1  # s: the robot's progress along the plan before it replans (issue 10)


def bench_task(name: str, repeats: int, hessian: Optional[str] = None) -> dict:
    task = load_task(name)
    if hessian:  # solver.hessian for this run (default: the task's)
        task = task.replace(solver=dataclasses.replace(task.solver, hessian=hessian))
    planner = Planner(cache_size=1)
    start = time.perf_counter()
    first = planner.plan(task)
    first_wall = time.perf_counter() - start
    solves, iterations = [], []
    for _ in range(repeats):
        plan = planner.plan(task)
        if not plan.solver.success:
            raise SystemExit(f"{name}: solve failed: {plan.solver.message}")
        solves.append(plan.solver.solve_time_s)
        iterations.append(plan.solver.iterations)
    validations, concrete = [], concrete_task(task, first)
    for _ in range(repeats):
        start = time.perf_counter()
        verdict = validate(concrete, first, task.validation)
        validations.append(time.perf_counter() - start)
    moved = dense.start_along(concrete, first, REPLAN_ALONG)
    replans = [planner.plan(moved, warm_start=first, warm_along=REPLAN_ALONG)
               for _ in range(repeats)]
    unshifted = [planner.plan(moved, warm_start=first) for _ in range(repeats)]
    if not all(r.solver.success and r.solver.warm_start for r in replans + unshifted):
        raise SystemExit(f"{name}: a warm replan failed: {replans[-1].solver.message}")
    cold_replan = planner.plan(moved)
    replan_verdict = validate(moved, replans[-1], task.validation)
    return {
        "task": name, "variables": first.solver.n_variables,
        "constraints": first.solver.n_constraints, "iterations": statistics.median(iterations),
        "build_time_s": first.solver.build_time_s, "first_plan_wall_s": first_wall,
        "median_solve_time_s": statistics.median(solves), "min_solve_time_s": min(solves),
        "max_solve_time_s": max(solves), "repeats": repeats,
        "max_violation": first.solver.max_violation, "success": first.solver.success,
        "median_validate_time_s": statistics.median(validations), "feasible": verdict.feasible,
        "replan_along_s": REPLAN_ALONG,
        "median_replan_solve_time_s": statistics.median(r.solver.solve_time_s for r in replans),
        "replan_iterations": statistics.median(r.solver.iterations for r in replans),
        "replan_shift_s": replans[-1].solver.warm_shift_s,
        "median_unshifted_replan_solve_time_s": statistics.median(
            r.solver.solve_time_s for r in unshifted),
        "unshifted_replan_iterations": statistics.median(r.solver.iterations for r in unshifted),
        "cold_replan_iterations": cold_replan.solver.iterations,
        "replans_projected": sum(r.solver.status == PROJECTED_STATUS for r in replans),
        "replan_projection_steps": statistics.median(r.solver.polish_steps for r in replans),
        "replan_feasible": replan_verdict.feasible,
        "replan_max_orientation_error": replan_verdict.metrics.max_orientation_error,
        "hessian": first.solver.hessian,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("solve_times.json"))
    parser.add_argument("--hessian", choices=("exact", "auto", "limited-memory"),
                        help="solver.hessian for every task (default: the task's)")
    parser.add_argument("tasks", nargs="*", default=resources.task_names())
    args = parser.parse_args()
    rows = [bench_task(name, args.repeats, args.hessian) for name in args.tasks]
    header = (f"{'task':12s} {'vars':>6s} {'cons':>6s} {'iter':>5s} {'build s':>8s} "
              f"{'median solve s':>15s} {'min':>7s} {'max':>7s} {'max viol':>9s} "
              f"{'validate s':>10s} {'replan s':>9s} {'unshifted':>9s} "
              f"{'it warm/unshifted/cold':>22s} {'projected':>9s} {'GN':>3s} verdict"
              f" {'replan verdict':>14s}")
    print(header)
    print("-" * len(header))
    for r in rows:
        print(f"{r['task']:12s} {r['variables']:6d} {r['constraints']:6d} {r['iterations']:5.0f} "
              f"{r['build_time_s']:8.3f} {r['median_solve_time_s']:15.3f} "
              f"{r['min_solve_time_s']:7.3f} {r['max_solve_time_s']:7.3f} {r['max_violation']:9.2e} "
              f"{r['median_validate_time_s']:10.3f} {r['median_replan_solve_time_s']:9.3f} "
              f"{r['median_unshifted_replan_solve_time_s']:9.3f} "
              f"{r['replan_iterations']:10.0f}/{r['unshifted_replan_iterations']:.0f}"
              f"/{r['cold_replan_iterations']:<5d} "
              f"{r['replans_projected']:>5d}/{r['repeats']:<3d} {r['replan_projection_steps']:3.0f} "
              f"{'FEASIBLE' if r['feasible'] else 'INFEASIBLE'} "
              f"{'FEASIBLE' if r['replan_feasible'] else 'INFEASIBLE':>14s}")
    meta = {"python": platform.python_version(), "casadi": casadi.__version__,
            "machine": platform.machine(), "processor_count": __import__("os").cpu_count()}
    args.out.write_text(json.dumps({"meta": meta, "results": rows}, indent=1))
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
