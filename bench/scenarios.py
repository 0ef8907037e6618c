"""The scenario corpus (bench/scenarios/*.yaml): hops, stairs, blocks, stepping stones, gaps,
flips, barrel rolls, yaw turns, running and spinning starts, and the C++ peer's six terrains.

    .venv/bin/python bench/scenarios.py [--only NAME ...] [--wall-time 10] [--json FILE]
                                        [--hessian exact|auto|limited-memory]

Each task is planned as a user would (its own file, automatic schedule where it says so) with
``solver.max_wall_time`` set to --wall-time (all tries and builds together), then validated by
re-integration (between-knot clearance against the sharp terrain included). Prints per
scenario: success, steps chosen, tries, iterations of the plan, solve time of all tries, build
time, the wall time until the plan (the disk-cache write of newly built problems follows it
and is reported apart, as ``cache_write_s`` in the JSON), the verdict and what failed; then
the share that converged and validated, and the median and largest solve time; writes the
same as JSON.
"""
from __future__ import annotations

import argparse
import os
import json
import time
from pathlib import Path
from typing import Optional

import numpy as np

from hopper_planner import resources
from hopper_planner.errors import HopperPlannerError
from hopper_planner.planner import Planner
from hopper_planner.problem_cache import LIBRARIES_ENV
from hopper_planner.schedule_search import concrete_task
from hopper_planner.schema import merge
from hopper_planner.task import task_from_dict
from hopper_planner.validation import validate

HERE = Path(__file__).parent / "scenarios"


def _store(planner: Planner) -> float:
    """Write the problems built for the last scenario to the disk cache; seconds it took."""
    start = time.perf_counter()
    planner.store_pending()
    return time.perf_counter() - start


def run(path: Path, planner: Planner, wall_time: float, hessian: Optional[str] = None) -> dict:
    solver = {"max_wall_time": wall_time} | ({"hessian": hessian} if hessian else {})
    data = merge(resources.load_yaml(path), {"solver": solver})
    row = {"scenario": path.stem}
    start = time.perf_counter()
    try:
        task = task_from_dict(data, name=path.stem)
        plan = planner.plan(task, store=False)
    except HopperPlannerError as error:
        row.update(success=False, feasible=False, message=str(error),
                   wall_s=time.perf_counter() - start, cache_write_s=_store(planner))
        return row
    # the wait for the plan; writing new problems to the disk cache comes after, apart
    row.update(wall_s=time.perf_counter() - start, cache_write_s=_store(planner))
    report = plan.schedule
    tried = [a for a in report.attempts if a.outcome in ("chosen", "failed")]
    row.update(success=plan.solver.success, steps=report.steps,
               knots_per_phase=report.knots_per_phase, tries=len(tried),
               iterations=plan.solver.iterations,
               solve_s=float(sum(a.solve_time_s for a in tried)),
               build_s=float(sum(a.build_time_s for a in tried)),
               message=plan.solver.message if not plan.solver.success else "")
    if plan.solver.success:
        verdict = validate(concrete_task(task, plan), plan, task.validation)
        row.update(feasible=verdict.feasible, failed_checks=sorted(verdict.failed()),
                   max_theta=verdict.metrics.max_orientation_error)
    else:
        row["feasible"] = False
    return row


def main() -> None:
    # solves timed without the disk cache's compiles beside them (=on to have those)
    os.environ.setdefault(LIBRARIES_ENV, "off")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", help="scenario names (file stems) to run")
    parser.add_argument("--wall-time", type=float, default=10.0,
                        help="solver.max_wall_time per scenario (s), all tries together")
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    parser.add_argument("--hessian", choices=("exact", "auto", "limited-memory"),
                        help="solver.hessian for every scenario (default: the task's)")
    args = parser.parse_args()
    paths = sorted(HERE.glob("*.yaml"))
    if args.only:
        paths = [p for p in paths if p.stem in args.only]
    planner = Planner(cache_size=4)
    print(f"{'scenario':<26} {'ok':<4} {'steps':>8} {'tries':>5} {'iter':>5} {'solve s':>8} "
          f"{'build s':>8} {'wall s':>7}  verdict")
    rows = []
    for path in paths:
        r = run(path, planner, args.wall_time, args.hessian)
        rows.append(r)
        k = r.get("knots_per_phase")
        knots = "/".join(map(str, sorted(set(k)))) if isinstance(k, (list, tuple)) else k
        schedule = f"{r.get('steps')}x{knots}" if "steps" in r else "-"
        verdict = ("FEASIBLE" if r["feasible"] else
                   ("INFEASIBLE " + ",".join(r.get("failed_checks", [])) if r["success"]
                    else r["message"][:90]))
        print(f"{r['scenario']:<26} {'yes' if r['success'] else 'NO':<4} {schedule:>8} "
              f"{r.get('tries', 0):>5} {r.get('iterations', 0):>5} {r.get('solve_s', 0):8.3f} "
              f"{r.get('build_s', 0):8.2f} {r['wall_s']:7.2f}  {verdict}", flush=True)
    good = [r for r in rows if r["feasible"]]
    solves = [r["solve_s"] for r in rows if "solve_s" in r]
    summary = {"scenarios": len(rows), "converged_and_validated": len(good),
               "share": len(good) / max(len(rows), 1),
               "median_solve_s": float(np.median(solves)) if solves else None,
               "max_solve_s": float(max(solves)) if solves else None,
               "max_failure_wall_s": max((r["wall_s"] for r in rows if not r["feasible"]),
                                         default=None)}
    print(f"\n{summary['converged_and_validated']}/{summary['scenarios']} converged and validated "
          f"({100 * summary['share']:.0f} %); solve time (all tries) median "
          f"{summary['median_solve_s']:.3f} s, max {summary['max_solve_s']:.3f} s; "
          + ("no failure" if summary["max_failure_wall_s"] is None else
             f"slowest failure {summary['max_failure_wall_s']:.2f} s"))
    args.json.write_text(json.dumps({"summary": summary, "rows": rows}, indent=1))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
