"""The paper's eq. (11) against the ``linear`` impulse split, on the shipped tasks: validation
metrics of each (not a test; prints a table, writes JSON).

    .venv/bin/python bench/impulse_split.py [--out bench/impulse_split.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from hopper_planner import resources
from hopper_planner.planner import Planner
from hopper_planner.task import load_task
from hopper_planner.validation import validate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("impulse_split.json"))
    args = parser.parse_args()
    paper = resources.load_yaml(resources.config_dir() / "paper_results.yaml")
    rows = []
    for name in resources.task_names():
        base = load_task(name)
        for split in ("paper", "linear"):
            task = base.replace(formulation=dataclasses.replace(base.formulation, impulse_split=split))
            plan = Planner(cache_size=1).plan(task)
            verdict = validate(task, plan, task.validation)
            m = verdict.metrics
            rows.append({"task": name, "split": split, "success": plan.solver.success,
                         "iterations": plan.solver.iterations,
                         "com_rmse": m.com_rmse.tolist(), "theta_foot": m.max_orientation_error,
                         "theta_replay": m.replay_max_orientation_error,
                         "paper_com_rmse": paper.get(name, {}).get("com_rmse"),
                         "paper_theta": paper.get(name, {}).get("theta")})
    print(f"{'task':11s} {'split':7s} {'CoM RMSE x, y, z (m)':30s} {'theta foot':>10s} "
          f"{'theta replay':>12s} {'paper theta':>11s}")
    for r in rows:
        rmse = ", ".join(f"{v:.1e}" for v in r["com_rmse"])
        print(f"{r['task']:11s} {r['split']:7s} {rmse:30s} {r['theta_foot']:10.4f} "
              f"{r['theta_replay']:12.4f} {r['paper_theta'] or float('nan'):11.4f}")
    args.out.write_text(json.dumps(rows, indent=1))
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
