"""Goals a robot asks for: rest at a goal 1-8 m away on flat ground and on a 0.4 m step up,
with the number of steps chosen by the planner (schedule.steps: auto).

    .venv/bin/python bench/goals.py [--json bench/goals.json]

Prints per goal: distance, steps chosen (x knots per phase), candidates tried, iterations of
the chosen solve, build and solve time, and the re-integrated end (speed, angular speed, tilt)
with the validation verdict; writes the same as JSON.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from hopper_planner.planner import Planner
from hopper_planner.schedule_search import concrete_task
from hopper_planner.task import task_from_dict
from hopper_planner.validation import validate

START = [0.0, 0.0, 1.1]
UPRIGHT = [1.0, 0.0, 0.0, 0.0]


def goal_task(name: str, distance: float, step_height: float = 0.0) -> dict:
    features = []
    if step_height > 0.0:  # a step up halfway, and the goal on top of it
        features = [{"type": "block", "axis": "y", "start": distance / 2, "end": distance + 2.0,
                     "height": step_height}]
    return {"name": name,
            "initial": {"com": START, "velocity": [0, 0, 0], "orientation": UPRIGHT,
                        "angular_velocity": [0, 0, 0]},
            "goal": {"com": [0.0, distance, 1.1 + step_height], "rest": True},
            "terrain": {"ground_height": 0.0, "features": features}}


CASES = [goal_task(f"flat {d:g} m", d) for d in (1.0, 2.0, 4.0, 6.0, 8.0)] + [
    goal_task("0.4 m step up, 2 m", 2.0, 0.4)]


def run(case: dict, planner: Planner) -> dict:
    task = task_from_dict(case, name=case["name"])
    start = time.perf_counter()
    plan = planner.plan(task)
    wall = time.perf_counter() - start
    report = plan.schedule
    chosen = report.chosen
    row = {"case": case["name"], "distance_m": case["goal"]["com"][1],
           "success": plan.solver.success, "steps": report.steps,
           "knots_per_phase": report.knots_per_phase, "tries": len([
               a for a in report.attempts if a.outcome in ("chosen", "failed")]),
           "iterations": plan.solver.iterations, "build_s": plan.solver.build_time_s,
           "solve_s": plan.solver.solve_time_s, "wall_s": wall,
           "attempts": [a.line() for a in report.attempts]}
    if chosen is not None:
        verdict = validate(concrete_task(task, plan), plan, task.validation)
        m = verdict.metrics
        row.update(feasible=verdict.feasible, final_speed=m.final_speed,
                   final_angular_speed=m.final_angular_speed,
                   final_tilt_deg=float(np.degrees(m.final_tilt)),
                   failed_checks=sorted(verdict.failed()))
    return row


REFUSALS = {
    "goal 30 m away, max_steps 6": dict(goal_task("far", 30.0), schedule={"max_steps": 6}),
    "3 m wall": dict(goal_task("wall", 2.0), terrain={"ground_height": 0.0, "features": [
        {"type": "block", "axis": "y", "start": 1.0, "end": 5.0, "height": 3.0}]},
        goal={"com": [0.0, 2.0, 4.1], "rest": True}),
    "angle in degrees": dict(goal_task("degrees", 2.0), constraints={"orientation": [
        {"flight_phase": 0, "at": "middle", "axis": "x", "angle": -180}]}),
    "steps: 1 across a gap": dict(goal_task("gap", 2.0), schedule={"steps": 1}, terrain={
        "ground_height": 0.0, "features": [{"type": "gap", "axis": "y", "start": 0.5,
                                            "end": 1.5, "depth": 3.0}]}),
}


def refusal(name: str, case: dict, planner: Planner) -> dict:
    from hopper_planner.errors import HopperPlannerError

    start = time.perf_counter()
    try:
        planner.plan(task_from_dict(case, name=name))
        message = "NOT REFUSED"
    except HopperPlannerError as error:
        message = str(error)
    return {"case": name, "seconds": time.perf_counter() - start, "message": message}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args()
    planner = Planner(cache_size=16)
    rows = [run(case, planner) for case in CASES]
    header = (f"{'case':<22} {'ok':<3} {'steps':>7} {'tries':>5} {'iter':>5} {'build s':>8} "
              f"{'solve s':>8} {'wall s':>7} {'v end':>7} {'w end':>7} {'tilt':>6} verdict")
    print(header)
    for r in rows:
        k = r["knots_per_phase"]
        k = k if not isinstance(k, (list, tuple)) else (
            k[0] if len(set(k)) == 1 else "/".join(map(str, sorted(set(k)))))
        schedule = f"{r['steps']}x{k}"
        end = (f"{r['final_speed']:7.4f} {r['final_angular_speed']:7.4f} {r['final_tilt_deg']:6.2f} "
               f"{'FEASIBLE' if r['feasible'] else 'INFEASIBLE ' + ','.join(r['failed_checks'])}"
               if "feasible" in r else "-")
        print(f"{r['case']:<22} {'yes' if r['success'] else 'NO':<3} {schedule:>7} {r['tries']:>5} "
              f"{r['iterations']:>5} {r['build_s']:8.2f} {r['solve_s']:8.3f} {r['wall_s']:7.2f} {end}")
    refused = [refusal(name, case, planner) for name, case in REFUSALS.items()]
    print(f"\n{'impossible request':<30} {'s':>5}  message")
    for r in refused:
        print(f"{r['case']:<30} {r['seconds']:5.2f}  {r['message'][:150]}")
    args.json.write_text(json.dumps({"goals": rows, "refusals": refused}, indent=1))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
