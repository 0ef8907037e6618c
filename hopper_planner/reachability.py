"""Quick necessary conditions on a task, checked before building the NLP.

They catch goals no plan can reach (below the ground, out of leg reach of any terrain, off a
height map, or farther than the friction cone and the time bounds allow) with a message naming
the key; passing them does not prove a plan exists (the solver decides that).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from hopper_planner.errors import TaskError

if TYPE_CHECKING:
    from hopper_planner.task import Task

_DISK_SAMPLES = 21  # per axis, for the leg-reach search over the terrain


def leg_reach(task: "Task") -> float:
    """Largest CoM-to-foot distance the kinematic box allows (farthest box corner)."""
    r = task.robot
    corner = np.abs(r.box_center) + np.asarray(r.kinematic_box_size) / 2.0
    return float(np.linalg.norm(corner))


def leg_reach_min(task: "Task") -> float:
    """Smallest CoM-to-foot distance the kinematic box allows (nearest box point)."""
    r = task.robot
    near = np.maximum(np.abs(r.box_center) - np.asarray(r.kinematic_box_size) / 2.0, 0.0)
    return float(np.linalg.norm(near))


def _terrain_distance(task: "Task", com: np.ndarray, reach: float) -> float:
    """Distance from com (3,) to the nearest sampled terrain point within horizontal reach."""
    offsets = np.linspace(-reach, reach, _DISK_SAMPLES)
    dx, dy = np.meshgrid(offsets, offsets)
    xy = np.stack([com[0] + dx.ravel(), com[1] + dy.ravel()], axis=-1)
    heights = task.terrain.height(xy)
    d = np.sqrt(dx.ravel() ** 2 + dy.ravel() ** 2 + (com[2] - heights) ** 2)
    return float(d.min())


def max_travel(task: "Task") -> float:
    """Upper bound of the horizontal distance the CoM can cover (m).

    During a contact phase the CoM stays within leg reach R of the fixed foot, so it moves at
    most 2R, and the horizontal speed² grows at most by 2 a_h 2R with a_h = 4 γ_max μ g (the
    friction cone's largest horizontal acceleration). A flight lasts at most K dt_max.
    """
    r, s = task.robot, task.schedule
    reach = leg_reach(task)
    a_h = 4.0 * r.force_gain_max * r.friction_coefficient * r.gravity
    speed2 = float(np.dot(task.initial.velocity[:2], task.initial.velocity[:2]))
    total = 0.0
    for j in range(s.steps):
        total += 2.0 * reach
        speed2 += 2.0 * a_h * 2.0 * reach
        if j < s.steps - 1:
            total += np.sqrt(speed2) * s.knots_per_phase * s.dt_max
    return total


def check_reachable(task: "Task") -> None:
    """Raise TaskError when the task's start or goal cannot be part of any plan."""
    with np.errstate(over="ignore", invalid="ignore"):  # absurd coordinates fail, not warn
        _check_reachable(task)


def _check_reachable(task: "Task") -> None:
    c0 = np.asarray(task.initial.com)
    cf = np.asarray(task.goal.com)
    extent = task.terrain.extent()
    if extent is not None:
        margin = task.formulation.height_map.map_margin
        for key, point in (("initial.com", c0), ("goal.com", cf)):
            x0, x1, y0, y1 = extent
            if not (x0 + margin <= point[0] <= x1 - margin and y0 + margin <= point[1] <= y1 - margin):
                raise TaskError(key, f"({point[0]:.3f}, {point[1]:.3f}) is off the height map, "
                                f"which covers x in [{x0:.3f}, {x1:.3f}], y in [{y0:.3f}, {y1:.3f}] "
                                f"(positions must stay {margin} m inside)")
    reach, reach_min = leg_reach(task), leg_reach_min(task)
    for key, point in (("initial.com", c0), ("goal.com", cf)):
        ground = float(task.terrain.height(point[None, :2])[0])
        if point[2] - ground < reach_min:
            raise TaskError(key, f"CoM height {point[2]:.3f} m is only {point[2] - ground:.3f} m "
                            f"above the terrain; the leg box needs at least {reach_min:.3f} m")
        distance = _terrain_distance(task, point, reach)
        if distance > reach:
            raise TaskError(key, f"the nearest terrain is {distance:.3f} m from the CoM, beyond "
                            f"the leg's reach of {reach:.3f} m: the foot cannot stand there")
    travel = float(np.linalg.norm(cf[:2] - c0[:2]))
    bound = max_travel(task)
    if travel > bound:
        raise TaskError("goal.com", f"is {travel:.2f} m from the start, but {task.schedule.steps} "
                        f"steps with dt_max {task.schedule.dt_max} s cover at most {bound:.2f} m")
