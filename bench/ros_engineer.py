"""What a ROS engineer tries first, re-tried against planner_node and simulator_node as their own
processes, a client in this one (one ROS domain). Not a test: it prints what happened per item
and writes JSON.

    .venv/bin/python bench/ros_engineer.py [--json bench/ros_engineer.json]

Items (issue "What a ROS engineer expects"): 1 integer for a real parameter (start-up and
runtime); 2 an invalid start-up parameter's exit status; 3 frame_id at runtime; 4 the
simulator's plan_topic at runtime; 5 terrain markers against max_terrain_points; 6 the terrain
a map-less goal used; 7 the goal stamp in the statuses; 8 the console lines of both nodes;
10 odometry in odom and its child frame; 11 units and ranges in the descriptors, formulation.*
parameters; 12 ~/plan_dense and its check; 13 a recording read back.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.terrain.height_map import HeightGrid

DOMAIN = 78
BIN = Path(sys.executable).parent
TIMEOUT = 90.0


def env() -> dict[str, str]:
    return dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), PYTHONUNBUFFERED="1",
                ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


class Client(Node):
    def __init__(self, context):
        super().__init__("engineer_client", context=context)
        self.lock = threading.Lock()
        self.got: dict[str, list] = {k: [] for k in ("status", "plan", "dense", "markers", "verdict")}
        latched = common.latched()
        for key, kind, topic, qos in (
                ("status", DiagnosticArray, "/planner_node/status", common.latched(100)),
                ("plan", MultiDOFJointTrajectory, "/planner_node/plan", latched),
                ("dense", MultiDOFJointTrajectory, "/planner_node/plan_dense", latched),
                ("markers", MarkerArray, "/planner_node/markers", latched),
                ("verdict", DiagnosticArray, "/simulator_node/verdict", common.latched(10))):
            self.create_subscription(kind, topic, self._keep(key), qos)
        self.map_pub = self.create_publisher(PointCloud2, "height_map", latched)
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)

    def _keep(self, key):
        def keep(msg):
            with self.lock:
                self.got[key].append(msg)
        return keep

    def states(self) -> list[dict]:
        with self.lock:
            return [conv.status_values(m) for m in self.got["status"]]

    def call(self, kind, service: str, request, timeout: float = 10.0):
        client = self.create_client(kind, service)
        assert client.wait_for_service(timeout), service
        future = client.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.01)
        return future.result()

    def set_param(self, node: str, name: str, value: Any):
        kind, field = ((ParameterType.PARAMETER_INTEGER, "integer_value") if isinstance(value, int)
                       else (ParameterType.PARAMETER_STRING, "string_value") if isinstance(value, str)
                       else (ParameterType.PARAMETER_DOUBLE, "double_value"))
        pv = ParameterValue(type=kind, **{field: value})
        result = self.call(SetParameters, f"/{node}/set_parameters",
                           SetParameters.Request(parameters=[ParameterMsg(name=name, value=pv)]))
        return result.results[0]

    def goal(self, y: float, frame: str = "map") -> str:
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=frame)
        msg = PoseStamped(header=header)
        msg.pose.position.y, msg.pose.orientation.w = y, 1.0
        self.goal_pub.publish(msg)
        return "{}.{:09d}".format(*conv.stamp_key(header.stamp))


def wait(predicate, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.02)
    return False


def start_up_checks() -> dict[str, Any]:
    """Items 1 (integer at start-up) and 2 (an invalid value's exit status)."""
    out = {}
    bad = subprocess.run([str(BIN / "planner_node"), "--ros-args", "-p", "robot.mass:=-1.0"],
                         env=env(), capture_output=True, text=True, timeout=60)
    out["2_invalid_mass_exit_status"] = bad.returncode
    out["2_message"] = (bad.stdout + bad.stderr).strip().splitlines()[-1]
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args()
    results = start_up_checks()
    bags = Path(tempfile.mkdtemp(prefix="hopper_bags_"))
    logs = {}
    planner = subprocess.Popen([str(BIN / "planner_node"), "--ros-args", "-p", "robot.mass:=80",
                                "-p", f"record_dir:={bags}"], env=env(), text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    simulator = subprocess.Popen([str(BIN / "simulator_node")], env=env(), text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=DOMAIN)
    client = Client(context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        assert wait(lambda: client.goal_pub.get_subscription_count() > 0, 30.0), "no planner"
        assert wait(lambda: client.count_subscribers("/planner_node/plan") > 0, 30.0), "no simulator"
        results["1_integer_mass_at_start_up"] = "started" if planner.poll() is None else "exited"
        r = client.set_param("planner_node", "robot.mass", 80)
        results["1_integer_mass_at_runtime"] = f"successful={r.successful} {r.reason}".strip()
        r = client.set_param("planner_node", "frame_id", "odom")
        results["3_frame_id_at_runtime"] = f"successful={r.successful}: {r.reason}"
        r = client.set_param("simulator_node", "plan_topic", "/elsewhere")
        results["4_simulator_plan_topic_at_runtime"] = f"successful={r.successful}: {r.reason}"
        described = client.call(DescribeParameters, "/planner_node/describe_parameters",
                                DescribeParameters.Request(names=["robot.mass",
                                                                  "formulation.impulse_split"]))
        mass, split = described.descriptors
        results["11_robot_mass_descriptor"] = {
            "description": mass.description,
            "range": [mass.floating_point_range[0].from_value, mass.floating_point_range[0].to_value]
            if mass.floating_point_range else None}
        results["11_formulation_impulse_split"] = split.description
        # 6, 7: a goal without a map
        stamp = client.goal(0.9)
        assert wait(lambda: any(s.get("goal_stamp") == stamp and s["state"] in ("succeeded", "failed")
                                for s in client.states()), TIMEOUT)
        final = [s for s in client.states() if s.get("goal_stamp") == stamp][-1]
        results["6_terrain_without_map"] = final.get("terrain")
        results["7_statuses_with_goal_stamp"] = sum(s.get("goal_stamp") == stamp
                                                    for s in client.states())
        # 10: odometry in odom, its child frame checked
        for child in ("base_link", "wheel"):
            odom = Odometry(header=Header(stamp=client.get_clock().now().to_msg(), frame_id="odom"),
                            child_frame_id=child)
            odom.pose.pose.position.y, odom.pose.pose.position.z = -1.3, 1.1
            odom.pose.pose.orientation.w = 1.0
            before = len(client.states())
            client.odom_pub.publish(odom)
            wait(lambda: len(client.states()) > before, 3.0)
            news = [s for s in client.states()[before:] if s.get("input") == "odom"]
            results[f"10_odometry_odom_child_{child}"] = news[-1]["state"] if news else "accepted (no status)"
        # 5, 12: a map and a goal
        xs, ys = np.arange(-0.8, 0.8 + 1e-9, 0.02), np.arange(-2.2, 1.8 + 1e-9, 0.02)
        heights = np.where((ys[:, None] > -0.1) & (ys[:, None] < 0.1), 0.3, 0.0) * np.ones((1, xs.size))
        client.map_pub.publish(conv.grid_to_pointcloud(
            HeightGrid(heights, 0.02, (float(xs[0]), float(ys[0]))),
            Header(stamp=client.get_clock().now().to_msg(), frame_id="map")))
        time.sleep(1.0)
        stamp = client.goal(0.9)
        assert wait(lambda: any(s.get("goal_stamp") == stamp and s["state"] in ("succeeded", "failed")
                                for s in client.states()), TIMEOUT)
        final = [s for s in client.states() if s.get("goal_stamp") == stamp][-1]
        assert final["state"] == "succeeded", final
        key = tuple(int(v) for v in final["plan_stamp"].split("."))
        assert wait(lambda: any(conv.stamp_key(v.header.stamp) == key for v in client.got["verdict"]),
                    TIMEOUT)
        markers = client.got["markers"][-1]
        terrain = sum(len(m.points) for m in markers.markers if m.ns == "terrain")
        results["5_terrain_marker_points"] = f"{terrain} (max_terrain_points 3000)"
        plan, dense_plan = client.got["plan"][-1], client.got["dense"][-1]
        results["12_plan_points_with_accelerations"] = sum(len(p.accelerations) == 2 for p in plan.points)
        results["12_dense_points"] = len(dense_plan.points)
        verdict = [conv.status_values(v) for v in client.got["verdict"]
                   if conv.stamp_key(v.header.stamp) == key][-1]
        results["12_dense_check"] = verdict.get("dense_check")
    finally:
        for process, name in ((planner, "planner_node"), (simulator, "simulator_node")):
            process.send_signal(2)
            try:
                logs[name], _ = process.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
                logs[name], _ = process.communicate()
        executor.shutdown()
        client.destroy_node()
        rclpy.shutdown(context=context)
    for name, text in logs.items():
        lines = [line for line in text.splitlines() if "]: " in line]
        results[f"8_{name}_console"] = [line.split("]: ", 1)[1][:140] for line in lines[:8]]
    from mcap_ros2.reader import read_ros2_messages
    (bag,) = bags.iterdir()
    counts: dict[str, int] = {}
    for m in read_ros2_messages(str(next(bag.glob("*.mcap")))):
        counts[f"{m.channel.topic} [{m.schema.name}]"] = counts.get(f"{m.channel.topic} [{m.schema.name}]", 0) + 1
    results["13_bag"] = {"path": str(bag), "messages": counts}
    for key, value in results.items():
        print(f"{key}: {json.dumps(value, indent=2) if isinstance(value, (dict, list)) else value}")
    args.json.write_text(json.dumps(results, indent=2))
    print(f"written {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
