"""Bounds on the task values whose size drives physics or cost (config/limits.yaml), checked
before anything is built: an absurd mass, a spinning start or a schedule of thousands of knots
is refused with the reason instead of planning for minutes (or planning 5.8e10 N)."""
from __future__ import annotations

from typing import Any

import numpy as np

from hopper_planner import resources
from hopper_planner.errors import TaskError


def load_limits() -> dict[str, Any]:
    """config/limits.yaml as a dictionary."""
    return resources.load_yaml(resources.config_dir() / "limits.yaml")


def check_limits(robot: Any, initial: Any, limits: dict[str, Any]) -> None:
    """TaskError naming the key when the robot (RobotModel) or the initial state
    (InitialState) is outside `limits`."""
    for name, (low, high) in limits["robot"].items():
        values = np.atleast_1d(np.asarray(getattr(robot, name), float))
        if np.any(values < low) or np.any(values > high):
            raise TaskError(f"robot.{name}", f"{getattr(robot, name)} is outside the plausible "
                            f"range [{low}, {high}] (config/limits.yaml)")
    check_twist(initial.velocity, initial.angular_velocity, limits)


def check_twist(velocity: Any, angular_velocity: Any, limits: dict[str, Any]) -> None:
    """TaskError when a start's velocity (3,) or body rate (3,) is beyond `limits` (a task's
    initial state, or an odometry message that would become one)."""
    for name, field, value, key in (("speed", "velocity", velocity, "max_speed"),
                                    ("angular speed", "angular_velocity", angular_velocity,
                                     "max_angular_speed")):
        with np.errstate(over="ignore"):  # 1e300 m/s is refused as inf
            norm = float(np.linalg.norm(np.asarray(value, float)))
        if not norm <= limits["initial"][key]:
            raise TaskError(f"initial.{field}", f"{name} {norm:.3g} is beyond "
                            f"{limits['initial'][key]} (config/limits.yaml initial.{key})")


def check_intervals(steps: Any, knots: Any, limits: dict[str, Any]) -> None:
    """TaskError when a concrete schedule (`steps` an int, `knots` an int or a list; "auto"
    passes: its candidates are checked one by one) has more knot intervals than `limits`."""
    if isinstance(steps, int) and knots != "auto":
        phases = 2 * steps - 1
        intervals = sum(knots) if isinstance(knots, (list, tuple)) else phases * int(knots)
        top = limits["schedule"]["max_intervals"]
        if intervals > top:
            raise TaskError("schedule.knots_per_phase", f"{steps} steps x {knots} make "
                            f"{intervals} knot intervals, more than {top} (config/limits.yaml "
                            "schedule.max_intervals: the build's time and memory grow with them)")
