"""Helpers of the disk-cache tests (test_problem_cache.py, test_native_library.py)."""
from __future__ import annotations

import numpy as np

from hopper_planner.terrain.height_map import HeightGrid, planning_terrain


def same_plan(a, b) -> None:
    """Two plans are one: the same iterations, knots, forces and times."""
    assert a.solver.iterations == b.solver.iterations
    for name in ("com", "foot", "force", "quat_wxyz", "t"):
        assert np.allclose(getattr(a, name), getattr(b, name), atol=1e-9), name


def on_grid(task, grid: HeightGrid):
    """`task` planning on `grid`, cropped around its start and goal as planner_node does."""
    o = task.formulation.height_map
    start, goal = np.asarray(task.initial.com[:2]), np.asarray(task.goal.com[:2])
    return task.replace(terrain=planning_terrain(grid, start, goal, o, o.map_margin,
                                                 o.crop_margin, o.crop_quantum,
                                                 task.formulation.gap_detection))
