"""Launch-free ROS test helpers: an isolated context per test module, an executor spinning in a
thread, a client node that records what the planner and simulator publish."""
from __future__ import annotations

import os
import threading
import time
from contextlib import contextmanager
from typing import Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Odometry, Path
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


def wait_for(predicate: Callable[[], bool], timeout: float, period: float = 0.01) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(period)
    return predicate()


@contextmanager
def ros_context(domain_id: int):
    """A fresh rclpy context on its own ROS domain."""
    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)


@contextmanager
def spinning(context: Context, nodes: list[Node], threads: int = 4):
    """Spin `nodes` in a background thread; threads=1 is planner_node's own executor kind.
    On exit the thread must end (a spin thread left running fails the test here, instead of
    raising InvalidHandle later when its nodes are destroyed)."""
    from rclpy.executors import SingleThreadedExecutor

    executor = (SingleThreadedExecutor(context=context) if threads == 1
                else MultiThreadedExecutor(num_threads=threads, context=context))
    for node in nodes:
        executor.add_node(node)
    spin = common.BackgroundSpin(executor, period=0.02).start()
    try:
        yield executor
    finally:
        assert spin.stop(timeout=30.0), "the spin thread did not end"


class Client(Node):
    """Publishes inputs and records every planner / simulator output."""

    def __init__(self, context: Context, frame: str = "map", name: str = "test_client",
                 keep: int = 0):
        super().__init__(name, context=context)
        self.frame = frame
        self.keep = keep  # 0: keep every message; n: only the last n of each topic
        self.lock = threading.Lock()
        self.counts: dict[str, int] = {}
        self.arrivals: dict[str, list[float]] = {}  # time.monotonic() of each kept message
        self.republished: set = set()  # stamp keys of plans this client republished itself
        self.got: dict[str, list] = {k: [] for k in
                                     ("status", "plan", "forces", "com_path", "foot_path",
                                      "markers", "verdict", "simulated_path", "dense")}
        latched = common.latched()
        self.map_pub = self.create_publisher(PointCloud2, "height_map", latched)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 100)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        topics = [("status", DiagnosticArray, "/planner_node/status", common.latched(100)),
                  ("plan", MultiDOFJointTrajectory, "/planner_node/plan", latched),
                  ("forces", JointTrajectory, "/planner_node/contact_forces", latched),
                  ("dense", MultiDOFJointTrajectory, "/planner_node/plan_dense", latched),
                  ("com_path", Path, "/planner_node/com_path", latched),
                  ("foot_path", Path, "/planner_node/foot_path", latched),
                  ("markers", MarkerArray, "/planner_node/markers", latched),
                  ("verdict", DiagnosticArray, "/simulator_node/verdict", common.latched(10)),
                  ("simulated_path", Path, "/simulator_node/simulated_path", latched)]
        for key, kind, topic, qos in topics:
            self.create_subscription(kind, topic, self._recorder(key), qos)

    def _recorder(self, key: str):
        def record(msg):
            with self.lock:
                self.got[key].append(msg)
                self.arrivals.setdefault(key, []).append(time.monotonic())
                if self.keep and len(self.got[key]) > self.keep:
                    del self.arrivals[key][0]
                    self.counts[key] = self.counts.get(key, 0) + 1
                    del self.got[key][0]
        return record

    def count(self, key: str) -> int:
        with self.lock:
            return len(self.got[key]) + self.counts.get(key, 0)

    def last(self, key: str):
        with self.lock:
            return self.got[key][-1]

    def mark_republished(self, stamp) -> tuple:
        """The client hears the plans it republishes itself: remember their stamps to skip
        them; returns the stamp's key."""
        key = conv.stamp_key(stamp)
        with self.lock:
            self.republished.add(key)
        return key

    def planners_last(self):
        """The last plan and forces the planner published (not one this client republished)."""
        with self.lock:
            forces = {conv.stamp_key(m.header.stamp): m for m in self.got["forces"]}
            for plan in reversed(self.got["plan"]):
                key = conv.stamp_key(plan.header.stamp)
                if key not in self.republished and key in forces:
                    return plan, forces[key]
        raise AssertionError("no plan from the planner yet")

    def states(self) -> list[dict]:
        with self.lock:
            return [conv.status_values(m) for m in self.got["status"]]

    def header(self, frame: str | None = None) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=self.frame if frame is None else frame)

    def send_map(self, grid: conv.HeightGrid, frame: str | None = None, wait: float = 0.0) -> None:
        """Publish a height map; with `wait` > 0, block until the planner accepted it."""
        header = self.header(frame)
        self.map_pub.publish(conv.grid_to_pointcloud(grid, header))
        if wait > 0.0:
            stamp = "{}.{:09d}".format(*conv.stamp_key(header.stamp))
            assert wait_for(lambda: any(s.get("map_stamp") == stamp and s["state"] == "accepted"
                                        for s in self.states()), wait), "map not accepted"

    def send_goal(self, x: float, y: float, z: float = 0.0, q=(1.0, 0.0, 0.0, 0.0),
                  frame: str | None = None) -> None:
        pose = Pose(position=Point(x=float(x), y=float(y), z=float(z)),
                    orientation=Quaternion(w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3])))
        self.goal_pub.publish(PoseStamped(header=self.header(frame), pose=pose))


@contextmanager
def parameter_for_test(node: Node, name: str, value):
    """Node parameter `name` set to `value` for one test and set back after it, whatever
    fails (e.g. a budget raised so that a verdict does not hinge on this machine's speed)."""
    from rclpy.parameter import Parameter

    before = node.get_parameter(name).value
    assert node.set_parameters([Parameter(name, value=value)])[0].successful
    try:
        yield
    finally:
        assert node.set_parameters([Parameter(name, value=before)])[0].successful


def flat_grid(x=(-0.8, 0.8), y=(-2.2, 1.8), res=0.04, height=0.0) -> conv.HeightGrid:
    xs = np.arange(x[0], x[1] + 1e-9, res)
    ys = np.arange(y[0], y[1] + 1e-9, res)
    return conv.HeightGrid(np.full((ys.size, xs.size), height), res, (float(xs[0]), float(ys[0])))


def final_states(states: list[dict]) -> dict[int, list[str]]:
    """request id -> its non-'solving' states."""
    out: dict[int, list[str]] = {}
    for s in states:
        if "request" in s and s["state"] != "solving":
            out.setdefault(int(s["request"]), []).append(s["state"])
    return out


def node_env(domain: int) -> dict[str, str]:
    """Environment of a node process on its own ROS domain, local discovery only."""
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1",
                ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def latched_publisher(node: Node, kind, topic: str):
    """A publisher with the planner's output QoS (reliable, transient local)."""
    return node.create_publisher(kind, topic, common.latched())
