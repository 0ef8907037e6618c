"""Goal -> plan latency of planner_node, as a user's node sees it: planner_node as its own
process, this client over DDS (its own ROS domain). Not a test: prints a table, writes JSON.

    .venv/bin/python bench/latency.py [--repeats 3] [--json bench/latency.json]
                                      [--hessian exact|auto|limited-memory]

Cases, each repeated (a fresh planner_node process per repeat; the disk cache is a directory
of this run, empty at its start, so process 1 builds every structure; planner_node reads the
disk cache and its background worker writes the entries and compiles their native libraries
— docs/formulation.md "Disk cache" — which this script waits for, up to --worker-wait s,
before it starts the next process: processes 2+ show what a robot's node restarted on known
structures sees):
- ``first goal``: the first goal after start, on a new 2 cm ridge map (the obstacle task's
  0.55 m ridge as a PointCloud2);
- ``second goal, same map``: another goal (0.1 m further) on that map (the crop window, snapped
  to height_map.crop_quantum, stays: the same structure; the node starts it from the first
  goal's plan, parameter warm_start);
- ``new map, same size``: a 0.45 m ridge on the same window, the same goal;
- ``new map, other size``: a map 0.4 m wider (another window: another structure);
- ``replan 0.1 s along``: replan.on_odometry on; an Odometry with the current plan's state
  0.1 s into it (position, orientation, velocity, body rate from ~/plan's points); the latency
  is odometry -> plan stamped with it. The odometry is stamped with that knot's time, so
  the node starts the replan from the replanned plan's solution shifted by it (warm start,
  status warm_shift_s).
Latency = publish of the input -> arrival of ~/plan here; build and solve are the node's own
status values (build_source says memory, disk, library or built; warm: how many of the runs
started from the previous plan's solution).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory
from sensor_msgs.msg import PointCloud2

from hopper_planner.problem_cache import ENV, DiskCache
from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.demo import scenario_grid

DOMAIN = 76
BIN = Path(sys.executable).parent
TIMEOUT = 120.0
ALONG = 0.1  # s along the current plan the replan starts from
Y_RANGE = (-2.2, 1.7)
GOAL_Y = 0.9  # the obstacle task's goal, beyond the ridge (the start: its initial state)


class Client(Node):
    """Publishes maps, goals, odometry; records every plan and final status with its time."""

    def __init__(self, context: Context):
        super().__init__("latency_client", context=context)
        self.lock = threading.Lock()
        self.plans: list[tuple[float, MultiDOFJointTrajectory]] = []
        self.finals: list[dict[str, str]] = []
        self.map_pub = self.create_publisher(PointCloud2, "height_map", common.latched())
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.create_subscription(MultiDOFJointTrajectory, "/planner_node/plan", self._plan,
                                 common.latched())
        self.create_subscription(DiagnosticArray, "/planner_node/status", self._status,
                                 common.latched(100))
        self.params = self.create_client(SetParameters, "/planner_node/set_parameters")

    def _plan(self, msg: MultiDOFJointTrajectory) -> None:
        with self.lock:
            self.plans.append((time.monotonic(), msg))

    def _status(self, msg: DiagnosticArray) -> None:
        values = conv.status_values(msg)
        if values.get("state") in ("succeeded", "failed"):
            with self.lock:
                self.finals.append(values)

    def header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id="map")

    def plan_after(self, since: float, finals_before: int,
                   stamp: Optional[tuple[int, int]] = None):
        """The first plan received after `since` (with `stamp`, when given), or None when a
        request failed meanwhile or nothing came within TIMEOUT."""
        end = time.monotonic() + TIMEOUT
        while time.monotonic() < end:
            with self.lock:
                for at, msg in self.plans:
                    if at > since and (stamp is None or conv.stamp_key(msg.header.stamp) == stamp):
                        return at, msg
                failed = [f for f in self.finals[finals_before:] if f.get("state") == "failed"]
            if failed:
                return None
            time.sleep(0.005)
        return None

    def final_for(self, plan_stamp: str) -> dict[str, str]:
        end = time.monotonic() + 10.0
        while time.monotonic() < end:
            with self.lock:
                for f in self.finals:
                    if f.get("plan_stamp") == plan_stamp:
                        return f
            time.sleep(0.01)
        return {}

    def set_bool(self, name: str, value: bool) -> None:
        self.params.wait_for_service(timeout_sec=10.0)
        request = SetParameters.Request(parameters=[ParameterMsg(name=name, value=ParameterValue(
            type=ParameterType.PARAMETER_BOOL, bool_value=value))])
        future = self.params.call_async(request)
        end = time.monotonic() + 10.0
        while not future.done() and time.monotonic() < end:
            time.sleep(0.01)


def ridge_map(height: float, x_range=(-0.6, 0.6)) -> conv.HeightGrid:
    grid = scenario_grid("obstacle", 0.02, x_range, Y_RANGE)
    ridge = grid.heights > 1e-9
    heights = np.where(ridge, grid.heights * (height / grid.heights.max()), 0.0)
    return conv.HeightGrid(heights=heights, resolution=grid.resolution, origin=grid.origin)


def measure(client: Client, send) -> dict[str, Any]:
    """Publish with `send()` (returns the stamp the plan must carry, or None), wait for it."""
    time.sleep(0.3)  # let earlier traffic settle
    with client.lock:
        finals_before = len(client.finals)
    since = time.monotonic()
    stamp = send()
    got = client.plan_after(since, finals_before, stamp)
    if got is None:
        return {"ok": False}
    at, msg = got
    final = client.final_for("{}.{:09d}".format(*conv.stamp_key(msg.header.stamp)))
    return {"ok": True, "latency_s": at - since,
            "build_s": float(final.get("build_time_s", "nan")),
            "solve_s": float(final.get("solve_time_s", "nan")),
            "iterations": int(final.get("iterations", "-1")),
            "build_source": final.get("build_source", ""),
            "warm_start": final.get("warm_start", "") == "true",
            "warm_shift_s": float(final.get("warm_shift_s", "0"))}


def send_goal(client: Client, y: float) -> None:
    client.goal_pub.publish(PoseStamped(header=client.header(), pose=Pose(
        position=Point(x=0.0, y=y, z=0.0), orientation=Quaternion(w=1.0))))


def odometry_along(client: Client, plan: MultiDOFJointTrajectory) -> tuple[Odometry, tuple]:
    """The plan's state at the knot nearest ALONG s into it, as body-frame Odometry stamped
    with that knot's time (the plan's stamp is its start state's time)."""
    odom = conv.odometry_along(plan, ALONG, "base_link")
    odom.header.frame_id = client.header().frame_id
    return odom, conv.stamp_key(odom.header.stamp)


def one_process(cache: Path, log: Path, node_args: list[str]) -> dict[str, dict[str, Any]]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED="1",
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", **{ENV: str(cache)})
    with open(log, "ab") as sink:  # the node's console, for when a case fails
        process = subprocess.Popen([str(BIN / "planner_node"), *node_args], env=env, stdout=sink,
                                   stderr=subprocess.STDOUT)
    context = Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    client = Client(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)
    spin = common.BackgroundSpin(executor, period=0.02).start()
    out: dict[str, dict[str, Any]] = {}
    try:
        client.params.wait_for_service(timeout_sec=60.0)  # the node is up ...
        end = time.monotonic() + 30.0                    # ... and hears us
        while time.monotonic() < end and min(
                p.get_subscription_count() for p in (client.map_pub, client.goal_pub,
                                                     client.odom_pub)) == 0:
            time.sleep(0.05)
        time.sleep(0.5)
        client.map_pub.publish(conv.grid_to_pointcloud(ridge_map(0.55), client.header()))
        time.sleep(0.5)
        out["first goal"] = measure(client, lambda: send_goal(client, GOAL_Y))
        out["second goal, same map"] = measure(client, lambda: send_goal(client, GOAL_Y + 0.1))
        client.map_pub.publish(conv.grid_to_pointcloud(ridge_map(0.45), client.header()))
        out["new map, same size"] = measure(client, lambda: send_goal(client, GOAL_Y))
        client.map_pub.publish(conv.grid_to_pointcloud(ridge_map(0.45, (-0.8, 0.8)),
                                                       client.header()))
        out["new map, other size"] = measure(client, lambda: send_goal(client, GOAL_Y + 0.1))
        client.set_bool("replan.on_odometry", True)
        time.sleep(0.3)
        with client.lock:
            if not client.plans:
                raise RuntimeError(f"no plan came back; planner_node's console: {log}")
            current = client.plans[-1][1]

        def replan() -> tuple:
            odom, stamp = odometry_along(client, current)
            client.odom_pub.publish(odom)
            return stamp

        out["replan 0.1 s along"] = measure(client, replan)
    finally:
        process.terminate()
        try:
            process.wait(10.0)
        except subprocess.TimeoutExpired:
            process.kill()
        spin.stop(10.0)
        client.destroy_node()
        rclpy.try_shutdown(context=context)
    return out


def wait_for_workers(cache: Path, limit_s: float) -> dict[str, Any]:
    """Wait until the disk cache's background workers are done (or `limit_s` passed)."""
    disk = DiskCache(cache, 0)
    start = time.monotonic()
    while disk.pending_jobs() and time.monotonic() - start < limit_s:
        time.sleep(1.0)
    return {"waited_s": round(time.monotonic() - start, 1),
            "jobs_left": len(disk.pending_jobs()),
            "libraries": len(list(cache.glob("*.lib"))),
            "failed": [p.read_text(errors="replace")[:200] for p in cache.glob("*.failed")]}


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r["ok"]]
    if not ok:
        return {"runs": len(rows), "ok": 0}
    pick = lambda key: [r[key] for r in ok]  # noqa: E731
    return {"runs": len(rows), "ok": len(ok),
            "latency_median_s": statistics.median(pick("latency_s")),
            "latency_max_s": max(pick("latency_s")),
            "build_median_s": statistics.median(pick("build_s")),
            "solve_median_s": statistics.median(pick("solve_s")),
            "iterations_median": statistics.median(pick("iterations")),
            "build_sources": sorted(set(pick("build_source"))),
            "warm_starts": sum(pick("warm_start")),
            "shifted": sum(1 for r in ok if r.get("warm_shift_s", 0.0) > 0.0)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    parser.add_argument("--hessian", choices=("exact", "auto", "limited-memory"),
                        help="planner_node's solver.hessian (default: config/planner.yaml's)")
    parser.add_argument("--worker-wait", type=float, default=900.0,
                        help="s to wait after each process for the disk cache's workers")
    args = parser.parse_args()
    cache = Path(tempfile.mkdtemp(prefix="hopper_latency_cache_"))
    log = cache / "planner_node.log"
    node_args = ["--ros-args", "-p", f"solver.hessian:={args.hessian}"] if args.hessian else []
    runs, workers = [], []
    for _ in range(args.repeats):
        runs.append(one_process(cache, log, node_args))
        workers.append(wait_for_workers(cache, args.worker_wait))
        print(f"process {len(runs)}: disk cache workers {workers[-1]}", flush=True)
    cases = list(runs[0])
    table: dict[str, Any] = {}
    # process 1 apart: with a disk cache, the later processes would restore from it
    table["first goal, process 1"] = summarise([runs[0]["first goal"]])
    for case in cases:
        later = [r[case] for r in runs[1:]] if len(runs) > 1 else [runs[0][case]]
        table[case + (", processes 2+" if len(runs) > 1 else "")] = summarise(later)
    print(f"{'case':44s} {'ok':>5s} {'median s':>9s} {'max s':>7s} {'build s':>8s} "
          f"{'solve s':>8s} {'iter':>5s} {'warm':>5s} {'shift':>5s}  source")
    for name, row in table.items():
        if not row.get("ok"):
            print(f"{name:44s} {row.get('ok', 0)}/{row['runs']}  no plan")
            continue
        print(f"{name:44s} {row['ok']}/{row['runs']:<3d} {row['latency_median_s']:9.3f} "
              f"{row['latency_max_s']:7.3f} {row['build_median_s']:8.3f} "
              f"{row['solve_median_s']:8.3f} {row['iterations_median']:5.0f} "
              f"{row['warm_starts']:>2d}/{row['ok']:<2d} {row['shifted']:>2d}/{row['ok']:<2d}  "
              f"{','.join(row['build_sources'])}")
    args.json.write_text(json.dumps({"hessian": args.hessian or "config", "cases": table,
                                     "runs": runs, "disk_cache_workers": workers}, indent=1))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
