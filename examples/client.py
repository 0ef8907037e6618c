"""A minimal rclpy client of planner_node: send a height map (a 2 m x 4 m flat floor with a
0.3 m step, built as a PointCloud2 with hopper_planner's helper) and a goal, wait for the plan.

    .venv/bin/planner_node &            # or: ros2 run hopper_planner planner_node
    .venv/bin/python examples/client.py
"""
from __future__ import annotations

import sys

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import MultiDOFJointTrajectory

from hopper_planner.ros.conversions import HeightGrid, grid_to_pointcloud

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)  # as planner_node's topics


def step_map(resolution: float = 0.02) -> HeightGrid:
    """heights[iy, ix] on x in [-1, 1], y in [-2, 2]: 0 before y = 0.3, 0.3 m after."""
    xs = np.arange(-1.0, 1.0 + 1e-9, resolution)
    ys = np.arange(-2.0, 2.0 + 1e-9, resolution)
    heights = np.where(ys[:, None] >= 0.3, 0.3, 0.0) * np.ones((1, xs.size))
    return HeightGrid(heights=heights, resolution=resolution, origin=(-1.0, -2.0))


def main(timeout: float = 150.0) -> int:  # a new map: builds and tries take 10-60 s on a slow machine
    rclpy.init()
    node = rclpy.create_node("hopper_client")
    plans: list[MultiDOFJointTrajectory] = []
    node.create_subscription(MultiDOFJointTrajectory, "/planner_node/plan", plans.append, LATCHED)
    map_pub = node.create_publisher(PointCloud2, "height_map", LATCHED)
    goal_pub = node.create_publisher(PoseStamped, "goal_pose", 10)
    header = Header(stamp=node.get_clock().now().to_msg(), frame_id="map")
    map_pub.publish(grid_to_pointcloud(step_map(), header))
    goal = PoseStamped(header=header)
    goal.pose.position.y, goal.pose.orientation.w = 1.0, 1.0  # z = 0: stand on the ground there
    while goal_pub.get_subscription_count() == 0:  # a goal sent before discovery is lost
        rclpy.spin_once(node, timeout_sec=0.1)
    goal_pub.publish(goal)
    sent = header.stamp.sec * 10**9 + header.stamp.nanosec

    # a plan is stamped with the time of the start state it was planned from: the latest
    # odometry's, or (none sent here) this goal's; the latched topic also delivers the plan of
    # an earlier goal, stamped earlier: skip it
    def answer():
        fresh = [m for m in plans if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec >= sent]
        return fresh[-1] if fresh else None

    end = node.get_clock().now().nanoseconds + int(timeout * 1e9)
    while answer() is None and node.get_clock().now().nanoseconds < end:
        rclpy.spin_once(node, timeout_sec=0.1)
    plan = answer()
    if plan is not None:
        last = plan.points[-1]
        p = last.transforms[0].translation
        print(f"plan: {len(plan.points)} knots, ends at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}) "
              f"after {last.time_from_start.sec + last.time_from_start.nanosec * 1e-9:.2f} s")
    node.destroy_node()
    rclpy.shutdown()
    return 0 if plan is not None else 1


if __name__ == "__main__":
    sys.exit(main())
