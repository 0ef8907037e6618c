"""The messages of one plan, built once for the node's publishers and for bag recordings
(hopper-plan --bag), so that a recorded plan is exactly what planner_node publishes."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np
from std_msgs.msg import Header

from hopper_planner import dense
from hopper_planner.plan import Plan
from hopper_planner.ros import conversions as conv
from hopper_planner.task import Task
from hopper_planner.validation import Verdict

NODE_NAMESPACE = "/planner_node"  # where the node publishes; a bag uses the same topic names
STATUS_NAME = "hopper_planner: plan"
INFO_NAME = "hopper_planner: plan info"
VERDICT_NAME = "hopper_planner: simulated plan"
VERDICT_TOPIC = "/simulator_node/verdict"
# plans a subscriber pairs by stamp (simulator_node's memory; the planner keeps their stamps
# distinct over as many)
PLANS_REMEMBERED = 16
# the node's publisher of each output (planner_node "~/<name>"), in publication order: what the
# plan was made for first (the simulator checks its robot), the dense reference before the knots
ORDER = ("plan_info", "plan_dense", "plan", "contact_forces", "com_path", "foot_path", "markers")
_MARKER_MARGIN = 0.5  # m of terrain drawn around the CoM path
_MIN_MARKER_CELL = 0.01  # m


@dataclass(frozen=True)
class OutputOptions:
    """The planner_node parameters that shape its outputs (config/planner.yaml)."""

    dense_rate: float          # Hz
    snapshots: int             # body boxes drawn
    force_scale: float         # m per N
    max_terrain_points: int    # terrain cubes at most

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> "OutputOptions":
        return cls(values["dense.rate"], values["markers.snapshots"],
                   values["markers.force_scale"], values["markers.max_terrain_points"])


def marker_terrain(task: Task, plan: Plan, limit: int) -> conv.HeightGrid:
    """The terrain around the plan as a grid of at most `limit` cells."""
    lo = plan.com[:, :2].min(axis=0) - _MARKER_MARGIN
    hi = plan.com[:, :2].max(axis=0) + _MARKER_MARGIN
    res = max(float(np.sqrt(np.prod(hi - lo) / limit)), _MIN_MARKER_CELL)
    nx, ny = (max(1, int(n)) for n in np.floor((hi - lo) / res))
    while nx * ny > limit:  # floor can still leave one row or column too many
        res *= 1.01
        nx, ny = (max(1, int(n)) for n in np.floor((hi - lo) / res))
    gx, gy = np.meshgrid(lo[0] + res * np.arange(nx), lo[1] + res * np.arange(ny))
    heights = task.terrain.height(np.stack([gx, gy], axis=-1))
    return conv.HeightGrid(heights=heights, resolution=res, origin=(float(lo[0]), float(lo[1])))


def plan_message_makers(task: Task, plan: Plan, header: Header, options: OutputOptions,
                        made_for: dict[str, str]) -> dict[str, Callable[[], Any]]:
    """{output name (ORDER): a function making its message}, all with `header`: planner_node
    publishes each as soon as it is made, so ~/plan does not wait for the markers;
    `made_for`: the plan_info values besides the robot's (goal_stamp, map_stamp)."""
    return {
        "plan_info": lambda: conv.status_array(header, INFO_NAME, "succeeded", "plan made for",
                                               {**made_for, **conv.robot_values(task.robot)}),
        "plan_dense": lambda: conv.dense_to_trajectory(
            dense.sample_at_rate(plan, task.robot, options.dense_rate), header),
        "plan": lambda: conv.plan_to_trajectory(plan, header, task.robot),
        "contact_forces": lambda: conv.forces_to_trajectory(plan, header),
        "com_path": lambda: conv.path_message(plan.com, plan.quat_wxyz, plan.t, header),
        "foot_path": lambda: conv.path_message(plan.foot, None, plan.t, header),
        "markers": lambda: conv.plan_markers(plan, header, task.robot.body_size,
                                             options.snapshots, options.force_scale,
                                             marker_terrain(task, plan,
                                                            options.max_terrain_points)),
    }


def plan_messages(task: Task, plan: Plan, header: Header, options: OutputOptions,
                  made_for: dict[str, str]) -> dict[str, Any]:
    """{output name (ORDER): message}: :func:`plan_message_makers`' messages, all made."""
    return {name: make() for name, make in
            plan_message_makers(task, plan, header, options, made_for).items()}


def verdict_values(verdict: Verdict) -> dict[str, str]:
    """The verdict's metrics and checks as the simulator's status values (msg_docs)."""
    m = verdict.metrics
    values = {"feasible": str(verdict.feasible),
              "com_rmse_x": f"{m.com_rmse[0]:.4g}", "com_rmse_y": f"{m.com_rmse[1]:.4g}",
              "com_rmse_z": f"{m.com_rmse[2]:.4g}",
              "max_theta_rad": f"{m.max_orientation_error:.4g}",
              "final_error_m": f"{m.goal_error:.4g}",
              "final_speed_mps": f"{m.final_speed:.4g}",
              "final_angular_speed_radps": f"{m.final_angular_speed:.4g}",
              "final_tilt_rad": f"{m.final_tilt:.4g}",
              "replay_max_theta_rad": f"{m.replay_max_orientation_error:.4g}"}
    for check in verdict.checks:
        values[f"check.{check.name}"] = ("ok: " if check.passed else "FAILED: ") + check.message
    return values


def record_plan(path: str, task: Task, plan: Plan, verdict: Optional[Verdict], frame_id: str,
                options: OutputOptions, status: dict[str, str]) -> dict[str, int]:
    """Write one plan's messages (as planner_node publishes them), its final status and, when
    known, the verdict into a new rosbag2 MCAP bag at `path`; returns the message counts."""
    import time

    from builtin_interfaces.msg import Time

    from hopper_planner.ros.recording import BagRecorder

    now = time.time_ns()
    header = Header(stamp=Time(sec=now // 10**9, nanosec=now % 10**9), frame_id=frame_id)
    messages = plan_messages(task, plan, header, options, {})
    with BagRecorder(path) as bag:
        for name in ORDER:
            bag.write(f"{NODE_NAMESPACE}/{name}", messages[name], now)
        state = "succeeded" if plan.solver.success else "failed"
        bag.write(f"{NODE_NAMESPACE}/status", conv.status_array(
            header, STATUS_NAME, state, f"{task.name}: {plan.solver.status}", status), now,
            depth=100)
        if verdict is not None:
            summary = verdict.summary().splitlines()[0]
            bag.write(VERDICT_TOPIC, conv.status_array(
                header, VERDICT_NAME, "OK" if verdict.feasible else "ERROR", summary,
                verdict_values(verdict)), now, depth=10)
        return dict(bag.counts)
