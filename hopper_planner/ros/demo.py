"""The main job: planner node, simulator node and a scenario publisher in one process.

The publisher sends the default scenario's terrain as an organised PointCloud2 height map and
its goal as a PoseStamped with z = 0 ("stand there"); the planner plans on the height map, the
simulator re-integrates the published plan; the solve summary and the verdict are printed and
the figures written. Exit status 0 when the plan succeeded and the simulator judged it feasible.
"""
from __future__ import annotations

import sys
import threading
import time
from pathlib import Path
from typing import Optional

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.planner_node import PlannerNode
from hopper_planner.ros.simulator_node import SimulatorNode
from hopper_planner.task import load_task


def scenario_grid(task_name: str, resolution: float, x_range, y_range) -> conv.HeightGrid:
    """The task's sharp terrain sampled on a regular grid."""
    task = load_task(task_name)
    xs = np.arange(x_range[0], x_range[1] + 1e-9, resolution)
    ys = np.arange(y_range[0], y_range[1] + 1e-9, resolution)
    gx, gy = np.meshgrid(xs, ys)
    heights = task.terrain.height(np.stack([gx, gy], axis=-1))
    return conv.HeightGrid(heights=heights, resolution=resolution,
                           origin=(float(xs[0]), float(ys[0])))


class ScenarioClient(Node):
    """Publishes the scenario and collects what comes back."""

    def __init__(self, frame_id: str):
        super().__init__("hopper_demo")
        self.frame_id = frame_id
        self.statuses: list[DiagnosticArray] = []
        self.verdicts: list[DiagnosticArray] = []
        self.plans: list[MultiDOFJointTrajectory] = []
        self.forces: list[JointTrajectory] = []
        self.done = threading.Event()
        self.map_pub = self.create_publisher(PointCloud2, "height_map", common.latched())
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        latched = common.latched()
        self.create_subscription(DiagnosticArray, "/planner_node/status", self._on_status,
                                 common.latched(100))
        self.create_subscription(DiagnosticArray, "/simulator_node/verdict", self._on_verdict,
                                 common.latched(10))
        self.create_subscription(MultiDOFJointTrajectory, "/planner_node/plan", self.plans.append, latched)
        self.create_subscription(JointTrajectory, "/planner_node/contact_forces", self.forces.append, latched)

    def header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.frame_id)

    def send(self, grid: conv.HeightGrid, goal: np.ndarray) -> None:
        self.map_pub.publish(conv.grid_to_pointcloud(grid, self.header()))
        pose = Pose(position=Point(x=float(goal[0]), y=float(goal[1]), z=float(goal[2])),
                    orientation=Quaternion(w=1.0))
        self.goal_pub.publish(PoseStamped(header=self.header(), pose=pose))

    def _on_status(self, msg: DiagnosticArray) -> None:
        self.statuses.append(msg)
        if conv.status_values(msg).get("state") in ("failed", "preempted"):
            self.done.set()

    def _on_verdict(self, msg: DiagnosticArray) -> None:
        self.verdicts.append(msg)
        self.done.set()


# what the verdict's numbers mean (msg_docs/simulator_node.md), printed next to them
MEANINGS = {
    "max_theta_rad": "eq. (17) orientation error, forces re-integrated with the torque at the foot",
    "replay_max_theta_rad": "the same with the plan's knot torques replayed linearly "
                            "(the kind of the paper's Table II)",
    "final_error_m": "simulated final CoM from the plan's",
    "dense_com_rmse_m": "~/plan_dense against the re-integration",
}


def _print_status(msg: DiagnosticArray) -> None:
    status = msg.status[0]
    print(f"[{status.name}] {status.message}")
    for kv in status.values:
        meaning = MEANINGS.get(kv.key)
        print(f"    {kv.key}: {kv.value}" + (f"   ({meaning})" if meaning else ""))


def main(argv: Optional[list[str]] = None) -> int:
    if common.wants_help(argv):
        print(common.node_help("hopper_demo", __doc__.split("\n\n")[0] + "\n\n" +
                               __doc__.split("\n\n")[1], "msg_docs/planner_node.md, "
                               "msg_docs/simulator_node.md", program="hopper-demo")
              + "\n(the hopper_demo section of config/planner.yaml; --ros-args parameters go "
              "to both nodes)")
        return 0
    rclpy.init(args=argv)
    settings = common.config_defaults("hopper_demo")
    executor = MultiThreadedExecutor(num_threads=3)
    planner = PlannerNode()
    simulator = SimulatorNode()
    frame = planner.get_parameter("frame_id").value
    client = ScenarioClient(frame)
    for node in (planner, simulator, client):
        executor.add_node(node)
    spinner = common.BackgroundSpin(executor, period=0.05).start()
    code = 1
    try:
        task = load_task(settings["task"])
        grid = scenario_grid(settings["task"], settings["map_resolution"], settings["map_x"],
                             settings["map_y"])
        goal = np.array([task.goal.com[0], task.goal.com[1], 0.0])  # z = 0: stand there
        print(f"hopper demo: scenario '{settings['task']}', height map {grid.heights.shape[0]} x "
              f"{grid.heights.shape[1]} cells at {grid.resolution} m, goal ({goal[0]}, {goal[1]}) "
              f"standing; planning ...")
        time.sleep(0.5)  # let discovery settle so the latched map reaches the planner first
        client.send(grid, goal)
        start = time.monotonic()
        if not client.done.wait(settings["timeout"]):
            print(f"hopper demo: no verdict within {settings['timeout']} s")
            return 1
        time.sleep(0.2)
        for msg in client.statuses:
            _print_status(msg)
        for msg in client.verdicts:
            _print_status(msg)
        print(f"hopper demo: round trip {time.monotonic() - start:.2f} s")
        ok_plan = any(conv.status_values(m).get("state") == "succeeded" for m in client.statuses)
        ok_sim = bool(client.verdicts) and conv.status_values(client.verdicts[-1]).get("feasible") == "True"
        if settings["figures"] and client.plans and client.forces:
            _figures(settings, grid, client, simulator)
        code = 0 if ok_plan and ok_sim else 1
    finally:
        spinner.stop(timeout=30.0)
        for node in (planner, simulator, client):
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def _figures(settings, grid, client: ScenarioClient, simulator: SimulatorNode) -> None:
    """Rebuild the plan from the messages and draw the paper-style figures."""
    from hopper_planner.figures import write_all
    from hopper_planner.validation import validate

    plan = conv.plan_from_messages(client.plans[-1], client.forces[-1], 1e-6)
    plan.task = f"demo_{settings['task']}"
    task = simulator._task_for(plan, grid, 1, simulator._settings)
    verdict = validate(task, plan, task.validation)
    folder = Path(settings["figures"])
    for path in write_all(task, plan, verdict.simulated, folder):
        print(f"figure {path}")


if __name__ == "__main__":
    sys.exit(main())
