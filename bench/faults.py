"""Hostile inputs against planner_node as its own process, a client in this one (one ROS
domain): what the node does, measured. Not a test: it prints a table and writes JSON.

    .venv/bin/python bench/faults.py [--json bench/faults.json] [--only NAME ...]

Cases (issue "Faults and hostile inputs"):
- replaced_map: map A, a goal, map B (a 5 cm higher ridge) 0.3 s later: which map the
  published plan was solved on, and how long after map B it came;
- map_and_goal_stream: a changed map at 5 Hz and a goal every 1.5 s for 15 s: plans published;
- identical_goals: 100 identical goals at 10 Hz: requests made, time to the first plan;
- padded_cloud: a 999 x 999 cloud padded to 512 bytes a point (511 MB): refused how, the
  node's peak and final RSS, and how long a probe (refused odometry) waited meanwhile;
- pit_goal: "stand there" inside a 3 m pit: time to the refusal;
- start_up_limits: knots_per_phase 1000 and robot.mass 1e9 at start-up: exit status and time;
- duplicate_names: two planner_node processes: does each warn about the other.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.terrain.height_map import HeightGrid

DOMAIN = 79
BIN = Path(sys.executable).parent


def node_env() -> dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED="1",
                ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def grid(ridge: float = 0.0, x=(-0.9, 0.9), y=(-2.2, 1.8), res=0.04) -> HeightGrid:
    xs, ys = np.arange(x[0], x[1] + 1e-9, res), np.arange(y[0], y[1] + 1e-9, res)
    heights = np.zeros((ys.size, xs.size))
    heights[(ys > -0.25) & (ys < -0.05)] = ridge
    return HeightGrid(heights, res, (float(xs[0]), float(ys[0])))


class Client(Node):
    def __init__(self, context: Context):
        super().__init__("fault_client", context=context)
        self.lock = threading.Lock()
        self.statuses: list[tuple[float, dict, str]] = []
        self.plans: list[float] = []
        self.map_pub = self.create_publisher(PointCloud2, "height_map", common.latched())
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 100)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.create_subscription(DiagnosticArray, "/planner_node/status", self._status,
                                 common.latched(100))
        self.create_subscription(MultiDOFJointTrajectory, "/planner_node/plan",
                                 lambda m: self._plan(), common.latched())

    def _status(self, msg: DiagnosticArray) -> None:
        with self.lock:
            self.statuses.append((time.monotonic(), conv.status_values(msg),
                                  msg.status[0].message if msg.status else ""))

    def _plan(self) -> None:
        with self.lock:
            self.plans.append(time.monotonic())

    def header(self, frame: str = "map") -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id=frame)

    def send_map(self, g: HeightGrid) -> str:
        header = self.header()
        self.map_pub.publish(conv.grid_to_pointcloud(g, header))
        return "{}.{:09d}".format(*conv.stamp_key(header.stamp))

    def send_goal(self, x: float, y: float) -> str:
        header = self.header()
        self.goal_pub.publish(PoseStamped(header=header, pose=Pose(
            position=Point(x=x, y=y, z=0.0), orientation=Quaternion(w=1.0))))
        return "{}.{:09d}".format(*conv.stamp_key(header.stamp))

    def find(self, predicate: Callable[[dict, str], bool]) -> list[tuple[float, dict, str]]:
        with self.lock:
            return [s for s in self.statuses if predicate(s[1], s[2])]

    def wait(self, predicate: Callable[[dict, str], bool], timeout: float):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            found = self.find(predicate)
            if found:
                return found[0]
            time.sleep(0.01)
        return None


def rss_mb(pid: int) -> tuple[float, float]:
    """(current, peak) resident set of a process in MB."""
    fields = dict(line.split(":", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                  if ":" in line)
    return (int(fields["VmRSS"].split()[0]) / 1024.0, int(fields["VmHWM"].split()[0]) / 1024.0)


def replaced_map(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    a = client.send_map(grid(0.3))
    client.wait(lambda v, m: v.get("map_stamp") == a and v["state"] == "accepted", 10.0)
    goal = client.send_goal(0.0, 0.9)
    time.sleep(0.3)
    b = client.send_map(grid(0.35))
    sent_b = time.monotonic()
    done = client.wait(lambda v, m: v.get("goal_stamp") == goal and v["state"] == "succeeded", 60.0)
    stopped = client.find(lambda v, m: v.get("goal_stamp") == goal and v["state"] == "preempted")
    return {"plan_solved_on": ("map B" if done and done[1].get("map_stamp") == b else
                               "map A" if done else "no plan"),
            "map_A_request": stopped[0][2] if stopped else "not preempted",
            "plan_after_map_B_s": round(done[0] - sent_b, 3) if done else None}


def map_and_goal_stream(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    plans_before, start = len(client.plans), time.monotonic()
    next_goal, k, goals = start, 0, []
    while time.monotonic() - start < 15.0:
        client.send_map(grid(0.3 + 0.05 * (k % 2)))
        if time.monotonic() >= next_goal:
            goals.append(client.send_goal(0.0, 0.8 + 0.05 * (len(goals) % 3)))
            next_goal += 1.5
        k += 1
        time.sleep(0.2)
    time.sleep(5.0)
    with client.lock:
        plans = [t - start for t in client.plans[plans_before:]]
    protected = client.find(lambda v, m: v.get("goal_stamp") in goals and "protected" in v
                            and v["state"] == "succeeded")
    return {"maps": k, "goals": len(goals), "plans": len(plans),
            "first_plan_s": round(plans[0], 2) if plans else None,
            "plans_under_the_guarantee": len(protected)}


def identical_goals(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    client.send_map(grid(0.3, x=(-1.0, 1.0)))  # a new window: the first request compiles
    time.sleep(0.5)
    plans_before, start, stamps = len(client.plans), time.monotonic(), []
    for _ in range(100):
        stamps.append(client.send_goal(0.0, 0.9))
        time.sleep(0.1)
    time.sleep(3.0)
    with client.lock:
        plans = [t - start for t in client.plans[plans_before:]]
    requests = {v["request"] for _, v, _ in client.find(
        lambda v, m: v.get("goal_stamp") in stamps and "request" in v)}
    ignored = client.find(lambda v, m: v.get("goal_stamp") in stamps and v["state"] == "ignored")
    return {"goals": 100, "requests": len(requests), "ignored": len(ignored),
            "plans": len(plans), "first_plan_s": round(plans[0], 2) if plans else None}


def padded_cloud(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    before = rss_mb(process.pid)[0]
    side, step = 999, 512
    xs = np.arange(side, dtype=np.float32) * 0.04
    gx, gy = np.meshgrid(xs, xs)
    points = np.zeros((side * side, step), np.uint8)
    points[:, :12] = np.stack([gx.ravel(), gy.ravel(), np.zeros(side * side, np.float32)],
                              axis=1).view(np.uint8).reshape(-1, 12)
    msg = PointCloud2(header=client.header(), height=side, width=side,
                      fields=conv.grid_to_pointcloud(grid(), client.header()).fields,
                      is_bigendian=False, point_step=step, row_step=step * side,
                      data=points.tobytes(), is_dense=True)
    del points
    sent = time.monotonic()
    client.map_pub.publish(msg)
    published = time.monotonic()  # serialising 511 MB takes the client itself a while
    probe_frame = "probe_after_cloud"
    probe = Odometry(header=client.header(probe_frame))
    probe.pose.pose.orientation = Quaternion(w=1.0)
    client.odom_pub.publish(probe)
    refused = client.wait(lambda v, m: "height map" in m and "bytes" in m and v["state"] == "failed"
                          and v.get("input") == "height_map", 60.0)
    answered = client.wait(lambda v, m: probe_frame in m, 60.0)
    time.sleep(2.0)
    now, peak = rss_mb(process.pid)
    return {"message_mb": round(len(msg.data) / 1e6, 1),
            "outcome": refused[2] if refused else "no status",
            "client_publish_s": round(published - sent, 3),
            "refused_after_publish_s": round(refused[0] - published, 3) if refused else None,
            "probe_answered_after_s": round(answered[0] - published, 3) if answered else None,
            "rss_before_mb": round(before), "rss_peak_mb": round(peak), "rss_after_mb": round(now)}


def pit_goal(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    pit = grid(0.0)
    ys = pit.origin[1] + pit.resolution * np.arange(pit.heights.shape[0])
    pit.heights[np.abs(ys) < 0.5] = -3.0
    stamp = client.send_map(pit)
    client.wait(lambda v, m: v.get("map_stamp") == stamp and v["state"] == "accepted", 10.0)
    sent = time.monotonic()
    goal = client.send_goal(0.0, 0.0)
    final = client.wait(lambda v, m: v.get("goal_stamp") == goal
                        and v["state"] in ("failed", "succeeded"), 60.0)
    return {"outcome": final[2] if final else "no status",
            "answered_after_s": round(final[0] - sent, 3) if final else None}


def start_up_limits(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    out = {}
    for name, value in (("schedule.knots_per_phase", "1000"), ("robot.mass", "1e9")):
        started = time.monotonic()
        result = subprocess.run([str(BIN / "planner_node"), "--ros-args", "-p", f"{name}:={value}",
                                 "-r", "__node:=limits_probe"], env=node_env(),
                                capture_output=True, text=True, timeout=60)
        out[f"{name}={value}"] = {"exit": result.returncode,
                                  "seconds": round(time.monotonic() - started, 2),
                                  "said": (result.stdout + result.stderr).strip().splitlines()[-1]}
    return out


def duplicate_names(client: Client, process: subprocess.Popen) -> dict[str, Any]:
    twin = subprocess.Popen([str(BIN / "planner_node")], env=node_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    time.sleep(8.0)
    warned = client.find(lambda v, m: v["state"] == "warning" and v.get("input") == "graph")
    twin.terminate()
    twin_output = twin.communicate(timeout=30)[0]
    return {"warning_statuses": len(warned), "twin_warned": "other node(s) named" in twin_output}


CASES = {f.__name__: f for f in (replaced_map, map_and_goal_stream, identical_goals,
                                  padded_cloud, pit_goal, start_up_limits, duplicate_names)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    parser.add_argument("--only", nargs="*", choices=sorted(CASES), default=None)
    args = parser.parse_args()
    process = subprocess.Popen([str(BIN / "planner_node")], env=node_env(),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    client = Client(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)
    spin = common.BackgroundSpin(executor, period=0.02).start()
    results: dict[str, Any] = {}
    try:
        end = time.monotonic() + 30.0
        while client.goal_pub.get_subscription_count() == 0 and time.monotonic() < end:
            time.sleep(0.1)
        for name in args.only or CASES:
            results[name] = CASES[name](client, process)
            print(f"{name:22s} {json.dumps(results[name])}", flush=True)
    finally:
        spin.stop(10.0)
        client.destroy_node()
        rclpy.try_shutdown(context=context)
        process.terminate()
        process.wait(timeout=30)
    args.json.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
