"""The 0.55 m ridge of the obstacle task sent to planner_node as a 2 cm PointCloud2, in one
process (no launch): iterations and solve time the node reports, per setting.

    .venv/bin/python bench/node_ridge.py [--repeats 3] [--json bench/node_ridge.json]

Settings: the node's defaults (goals end at rest, steps chosen automatically), and the paper's
free end (goal.rest false) with its schedule (3 steps x 10). Each repeat sends a new map
version (a new terrain object, a new NLP build) and one goal; the table prints the status
values of each solve and their medians.
"""
from __future__ import annotations

import argparse
import json
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from rclpy.context import Context
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.demo import scenario_grid
from hopper_planner.ros.planner_node import PlannerNode

SETTINGS = {
    "node defaults (rest, auto steps)": [],
    "free end, 3 x 10 (the paper's)": [Parameter("goal.rest", value=False),
                                       Parameter("schedule.steps", value=3),
                                       Parameter("schedule.knots_per_phase", value=10)],
}


class Sender(Node):
    def __init__(self, context: Context):
        super().__init__("ridge_sender", context=context)
        self.map_pub = self.create_publisher(PointCloud2, "height_map", common.latched())
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.finals: list[dict] = []
        self.event = threading.Event()
        self.create_subscription(DiagnosticArray, "/planner_node/status", self._status,
                                 common.latched(100))

    def _status(self, msg: DiagnosticArray) -> None:
        values = conv.status_values(msg)
        if values.get("state") in ("succeeded", "failed"):
            self.finals.append(values)
            self.event.set()

    def header(self) -> Header:
        return Header(stamp=self.get_clock().now().to_msg(), frame_id="map")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args()
    grid = scenario_grid("obstacle", 0.02, (-0.6, 0.6), (-2.2, 1.7))
    context = Context()
    rclpy.init(context=context, domain_id=77)
    planner, sender = PlannerNode(context=context), Sender(context)
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    for node in (planner, sender):
        executor.add_node(node)
    spin = common.BackgroundSpin(executor, period=0.05).start()
    rows = []
    try:
        time.sleep(0.5)
        for name, parameters in SETTINGS.items():
            if parameters:
                assert all(r.successful for r in planner.set_parameters(parameters))
            for repeat in range(args.repeats):
                sender.event.clear()
                heights = grid.heights + 1e-9 * repeat  # a new map version each time
                sender.map_pub.publish(conv.grid_to_pointcloud(
                    conv.HeightGrid(heights, grid.resolution, grid.origin), sender.header()))
                time.sleep(0.3)
                pose = Pose(position=Point(x=0.0, y=0.9, z=0.0), orientation=Quaternion(w=1.0))
                sender.goal_pub.publish(PoseStamped(header=sender.header(), pose=pose))
                if not sender.event.wait(60.0):
                    raise SystemExit(f"{name}: no result within 60 s")
                final = sender.finals[-1]
                rows.append({"setting": name, "repeat": repeat, "state": final["state"],
                             "iterations": int(final.get("iterations", -1)),
                             "solve_s": float(final.get("solve_time_s", "nan")),
                             "build_s": float(final.get("build_time_s", "nan")),
                             "steps": final.get("steps")})
                r = rows[-1]
                print(f"{name:34s} #{repeat}: {r['state']}, {r['steps']} steps, {r['iterations']} "
                      f"iterations, solve {r['solve_s']:.3f} s, build {r['build_s']:.2f} s", flush=True)
    finally:
        spin.stop(timeout=30.0)
        for node in (planner, sender):
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    summary = {}
    for name in SETTINGS:
        mine = [r for r in rows if r["setting"] == name]
        summary[name] = {"median_iterations": float(np.median([r["iterations"] for r in mine])),
                         "median_solve_s": float(np.median([r["solve_s"] for r in mine])),
                         "all_succeeded": all(r["state"] == "succeeded" for r in mine)}
        print(f"{name:34s} median: {summary[name]['median_iterations']:.0f} iterations, "
              f"solve {summary[name]['median_solve_s']:.3f} s")
    args.json.write_text(json.dumps({"summary": summary, "runs": rows}, indent=1))
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
