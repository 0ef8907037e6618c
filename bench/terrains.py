"""The sensed-terrain corpus: each terrain planned on its analytic features and on 2, 5 and
10 cm grids sampled from them — clean, and with sigma = 1 cm noise and 5 % unknown cells.

    .venv/bin/python bench/terrains.py [--only NAME ...] [--resolutions 0.02 0.05 0.1]
                                       [--wall-time 20] [--json bench/terrains.json]

Terrains: the shipped tasks (obstacle, gap, somersault) and bench/terrains/*.yaml (ridge,
steps up and down, gap, stairs, a 0.7-over-1 m slope, rough ground of 5 and 10 cm). A grid
case goes the planner node's way: the sharp terrain sampled on the grid, rounded to float32
(PointCloud2), noise and unknown cells added, then terrain/height_map.planning_terrain (on-map
check, crop, smoothing). Every plan is validated against the sharp terrain the grid came from
(the analytic features; rough ground: its 1 cm source grid). Prints per case: success, steps,
iterations, solve time (all tries), build time, and the grid/analytic solve-time ratio; then
the share of grid cases that converged and validated and the median solve times; writes JSON.
"""
from __future__ import annotations

import argparse
import os
import dataclasses
import json
import time
from pathlib import Path
from typing import Optional

import numpy as np
from scipy import ndimage

from hopper_planner import resources
from hopper_planner.errors import HopperPlannerError
from hopper_planner.planner import Planner
from hopper_planner.problem_cache import LIBRARIES_ENV
from hopper_planner.schedule_search import concrete_task
from hopper_planner.schema import merge
from hopper_planner.task import Task, task_from_dict
from hopper_planner.terrain import GridTerrain
from hopper_planner.terrain.height_map import HeightGrid, planning_terrain, sample_terrain
from hopper_planner.validation import validate

HERE = Path(__file__).parent / "terrains"
SHIPPED = ("obstacle", "gap", "somersault")
NOISE = 0.01           # m, sensor noise of the noisy variant
UNKNOWN = 0.05         # share of NaN cells of the noisy variant
SOURCE_RESOLUTION = 0.01  # m: rough ground's source grid


def rough_source(task: Task, amplitude: float, correlation: float, seed: int) -> GridTerrain:
    """Smoothed random ground (peak-to-peak about 2 x amplitude) as a 1 cm grid around the way."""
    o = task.formulation.height_map
    ends = np.array([task.initial.com[:2], task.goal.com[:2]])
    lo, hi = ends.min(axis=0) - o.crop_margin - 1.0, ends.max(axis=0) + o.crop_margin + 1.0
    shape = tuple(int(np.ceil((hi[i] - lo[i]) / SOURCE_RESOLUTION)) + 1 for i in (1, 0))
    field = ndimage.gaussian_filter(np.random.default_rng(seed).standard_normal(shape),
                                    correlation / SOURCE_RESOLUTION / 2.0, mode="wrap")
    field *= amplitude / np.abs(field).max()
    options = dataclasses.replace(o, max_input_cells=max(o.max_input_cells, field.size))
    return GridTerrain(field, SOURCE_RESOLUTION, (float(lo[0]), float(lo[1])), options,
                       task.formulation.gap_detection)


def sensed_grid(source: Task, resolution: float, noisy: bool, seed: int) -> HeightGrid:
    """The source's sharp terrain on a grid as a sensor would send it."""
    o = source.formulation.height_map
    ends = np.array([source.initial.com[:2], source.goal.com[:2]])
    reach = o.crop_margin + o.map_margin + 0.5
    lo = np.floor((ends.min(axis=0) - reach) / 0.5) * 0.5
    hi = np.ceil((ends.max(axis=0) + reach) / 0.5) * 0.5
    grid = sample_terrain(source.terrain, resolution, (lo[0], hi[0]), (lo[1], hi[1]))
    heights = grid.heights.astype(np.float32).astype(float)
    if noisy:
        rng = np.random.default_rng(seed)
        heights = heights + rng.normal(0.0, NOISE, heights.shape)
        heights[rng.random(heights.shape) < UNKNOWN] = np.nan
    return HeightGrid(heights, grid.resolution, grid.origin)


def load_sources(only: Optional[list[str]], wall_time: float) -> list[tuple[str, Task]]:
    out = []
    paths = [resources.task_path(n) for n in SHIPPED] + sorted(HERE.glob("*.yaml"))
    for path in paths:
        if only and path.stem not in only:
            continue
        data = merge(resources.load_yaml(path), {"solver": {"max_wall_time": wall_time}})
        extra = data.pop("bench", None) or {}
        task = task_from_dict(data, name=path.stem, base_dir=path.parent)
        if "rough" in extra:
            task = task.replace(terrain=rough_source(task, **extra["rough"]))
        out.append((path.stem, task))
    return out


def plan_case(planner: Planner, source: Task, terrain) -> dict:
    """Plan `source` on `terrain`, validate against the source's sharp terrain."""
    row: dict = {}
    start = time.perf_counter()
    try:
        task = source.replace(terrain=terrain)
        plan = planner.plan(task)
    except HopperPlannerError as error:
        row.update(success=False, feasible=False, message=str(error)[:300],
                   wall_s=time.perf_counter() - start)
        return row
    report = plan.schedule
    tried = [a for a in report.attempts if a.outcome in ("chosen", "failed")]
    row.update(wall_s=time.perf_counter() - start, success=plan.solver.success,
               steps=report.steps, tries=len(tried), iterations=plan.solver.iterations,
               solve_s=float(sum(a.solve_time_s for a in tried)),
               build_s=float(sum(a.build_time_s for a in tried)),
               message="" if plan.solver.success else plan.solver.message[:300])
    if plan.solver.success:
        verdict = validate(concrete_task(source, plan), plan, source.validation,
                           map_uncertainty=terrain.height_uncertainty())
        row["map_uncertainty"] = terrain.height_uncertainty()
        row.update(feasible=verdict.feasible, failed_checks=sorted(verdict.failed()))
    else:
        row["feasible"] = False
    return row


def main() -> None:
    # solves timed without the disk cache's compiles beside them (=on to have those)
    os.environ.setdefault(LIBRARIES_ENV, "off")
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*")
    parser.add_argument("--resolutions", nargs="*", type=float, default=[0.02, 0.05, 0.1])
    parser.add_argument("--wall-time", type=float, default=20.0)
    parser.add_argument("--no-noise", action="store_true", help="clean grids only")
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args()
    rows = []
    header = f"{'terrain':12s} {'case':12s} {'ok':3s} {'steps':>5s} {'it':>5s} {'solve':>7s} {'build':>6s} {'ratio':>6s}  note"
    print(header)
    for seed, (name, source) in enumerate(load_sources(args.only, args.wall_time)):
        planner = Planner(cache_size=2)
        analytic = dict(terrain=name, case="analytic", resolution=None, noisy=False,
                        **plan_case(planner, source, source.terrain))
        rows.append(analytic)
        cases = [(r, False) for r in args.resolutions]
        if not args.no_noise:
            cases += [(r, True) for r in args.resolutions]
        shown = [analytic]
        for res, noisy in cases:
            o = source.formulation.height_map
            try:
                grid = sensed_grid(source, res, noisy, seed)
                terrain = planning_terrain(grid, np.asarray(source.initial.com[:2]),
                                           np.asarray(source.goal.com[:2]), o, o.map_margin,
                                           o.crop_margin, o.crop_quantum,
                                           source.formulation.gap_detection)
                row = plan_case(planner, source, terrain)
            except HopperPlannerError as error:
                row = dict(success=False, feasible=False, message=str(error)[:300])
            row.update(terrain=name, case=f"{res * 100:g} cm" + (" noisy" if noisy else ""),
                       resolution=res, noisy=noisy)
            if row.get("solve_s") and analytic.get("solve_s"):
                row["ratio"] = row["solve_s"] / analytic["solve_s"]
            rows.append(row)
            shown.append(row)
        for r in shown:
            ok = "yes" if r.get("feasible") else "NO"
            note = "" if r.get("feasible") else (r.get("message") or ", ".join(r.get("failed_checks", [])))
            print(f"{r['terrain']:12s} {r['case']:12s} {ok:3s} {r.get('steps', '-'):>5} "
                  f"{r.get('iterations', '-'):>5} {r.get('solve_s', float('nan')):7.3f} "
                  f"{r.get('build_s', float('nan')):6.2f} {r.get('ratio', float('nan')):6.2f}  {note[:90]}",
                  flush=True)
    grid_rows = [r for r in rows if r["case"] != "analytic"]
    analytic_rows = [r for r in rows if r["case"] == "analytic"]
    good = [r for r in grid_rows if r.get("feasible")]
    summary = {
        "grid_cases": len(grid_rows), "grid_feasible": len(good),
        "grid_share": len(good) / max(1, len(grid_rows)),
        "grid_median_solve_s": float(np.median([r["solve_s"] for r in good])) if good else None,
        "analytic_median_solve_s": float(np.median([r["solve_s"] for r in analytic_rows
                                                    if r.get("feasible")])) if analytic_rows else None,
        "median_ratio": float(np.median([r["ratio"] for r in good if "ratio" in r])) if good else None,
    }
    print(f"\ngrid cases converged and validated: {len(good)}/{len(grid_rows)} "
          f"({100 * summary['grid_share']:.0f}%); median solve grid "
          f"{summary['grid_median_solve_s']} s, analytic {summary['analytic_median_solve_s']} s, "
          f"median grid/analytic ratio {summary['median_ratio']}")
    args.json.write_text(json.dumps({"summary": summary, "cases": rows}, indent=1, default=str))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
