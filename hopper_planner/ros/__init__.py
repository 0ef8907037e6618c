"""Thin ROS 2 layer: message conversions and the planner and simulator nodes.

Only this sub-package imports rclpy and message types; the core knows nothing of ROS.
"""
