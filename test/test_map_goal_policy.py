"""planner_node's map and goal policies, the simulator's robot check and the input limits, with
both nodes in one process and a test client on their own ROS domain (msg_docs/planner_node.md
"Map and goal policy")."""
import copy
import time

import numpy as np
import pytest

from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.planner_node import PlannerNode
from hopper_planner.ros.simulator_node import SimulatorNode
from ros_helpers import Client, flat_grid, latched_publisher, ros_context, spinning, wait_for

DOMAIN = 68
TIMEOUT = 90.0


@pytest.fixture(scope="module")
def system():
    with ros_context(DOMAIN) as context:
        planner = PlannerNode(context=context)
        simulator = SimulatorNode(context=context)
        client = Client(context)
        with spinning(context, [planner, simulator, client]):
            yield planner, simulator, client, context
        for node in (planner, simulator, client):
            node.destroy_node()


def _stamp(header) -> str:
    return "{}.{:09d}".format(*conv.stamp_key(header.stamp))


def _send_map(client, grid) -> str:
    header = client.header()
    client.map_pub.publish(conv.grid_to_pointcloud(grid, header))
    return _stamp(header)


def _send_goal(client, x, y, z=0.0) -> str:
    from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
    header = client.header()
    client.goal_pub.publish(PoseStamped(header=header, pose=Pose(
        position=Point(x=float(x), y=float(y), z=float(z)), orientation=Quaternion(w=1.0))))
    return _stamp(header)


def _about(client, goal_stamp):
    """Every status about the goal stamped `goal_stamp`."""
    return [s for s in client.states() if s.get("goal_stamp") == goal_stamp]


def _statuses(client):
    """(values with the message under "message") of every status so far."""
    with client.lock:
        return [dict(conv.status_values(m), message=m.status[0].message)
                for m in client.got["status"]]


def _final(client, request):
    finals = [s for s in _statuses(client) if s.get("request") == str(request)
              and s["state"] != "solving" and "input" not in s]
    return finals[-1] if finals else None


def _accepted(client, map_stamp):
    return any(s.get("map_stamp") == map_stamp and s["state"] == "accepted"
               and s.get("input") == "height_map" for s in client.states())


def _solving(client, goal_stamp):
    return next((s for s in _about(client, goal_stamp) if s["state"] == "solving"), None)


def test_a_map_that_changes_the_terrain_under_a_running_goal_replans_it(system):
    """Map A (flat, a new window: the first request compiles), a goal, then map B with a
    0.3 m ridge across the way while it runs: the request on A is stopped, the goal is
    replanned on B, and the one plan published is B's, clearing the ridge."""
    planner, _, client, _ = system
    a = flat_grid(x=(-0.9, 0.9))
    a_stamp = _send_map(client, a)
    assert wait_for(lambda: _accepted(client, a_stamp), 10.0)
    plans = client.count("plan")
    goal = _send_goal(client, 0.0, 0.9)
    assert wait_for(lambda: _solving(client, goal) is not None, 30.0), client.states()
    first = int(_solving(client, goal)["request"])
    b = copy.deepcopy(a)
    ys = b.origin[1] + b.resolution * np.arange(b.heights.shape[0])
    b.heights[(ys > -0.25) & (ys < -0.05)] = 0.3
    b_stamp = _send_map(client, b)
    assert wait_for(lambda: _final(client, first + 1) is not None, TIMEOUT), client.states()
    stopped = _final(client, first)
    assert stopped["state"] == "preempted", stopped
    assert f"the height map changed under it (map {b_stamp}" in stopped["message"], stopped
    replan = _final(client, first + 1)
    assert replan["state"] == "succeeded", replan
    assert replan["map_stamp"] == b_stamp and replan["goal_stamp"] == goal
    assert "map_current" not in replan  # solved on the map in use
    assert wait_for(lambda: client.count("plan") == plans + 1, 5.0)
    time.sleep(0.5)
    assert client.count("plan") == plans + 1  # the plan on map A was never published
    foot = np.array([[p.transforms[1].translation.y, p.transforms[1].translation.z]
                     for p in client.last("plan").points])
    over = (foot[:, 0] > -0.25) & (foot[:, 0] < -0.05)
    assert np.all(foot[over, 1] >= 0.3 - 1e-6)  # the foot stays above B's ridge where it is
    key = conv.stamp_key(client.last("plan").header.stamp)
    assert wait_for(lambda: _verdict(client, key) is not None, TIMEOUT)
    verdict = conv.status_values(_verdict(client, key))
    assert verdict["feasible"] == "True", verdict
    assert verdict["robot_check"].startswith("ok"), verdict


def _verdict(client, key):
    with client.lock:
        for m in client.got["verdict"]:
            if conv.stamp_key(m.header.stamp) == key:
                return m
    return None


def test_a_small_change_lets_the_running_goal_go_on_and_an_identical_map_costs_nothing(system):
    planner, _, client, _ = system
    d = flat_grid(x=(-1.0, 1.0), y=(-2.2, 4.0))  # a new window: the request compiles first
    d.heights[40:45, 0:5] = 0.05  # off the way; not flat, so every map below has one structure
    d_stamp = _send_map(client, d)
    assert wait_for(lambda: _accepted(client, d_stamp), 10.0)
    goal = _send_goal(client, 0.0, 2.6)  # 4 m: a few hops
    assert wait_for(lambda: _solving(client, goal) is not None, 30.0), client.states()
    request = int(_solving(client, goal)["request"])
    bumped = copy.deepcopy(d)
    bumped.heights[40:45, 0:5] += 0.01  # 1 cm, below height_map.replan_threshold (2 cm)
    e_stamp = _send_map(client, bumped)
    assert wait_for(lambda: _final(client, request) is not None, TIMEOUT), client.states()
    final = _final(client, request)
    assert final["state"] == "succeeded", final
    assert final["map_stamp"] == d_stamp and final["map_current"] == e_stamp
    assert float(final["terrain_change_m"]) == pytest.approx(0.01, abs=1e-6)
    goes_on = [s for s in _statuses(client) if s.get("map_stamp") == e_stamp
               and s.get("request") == str(request)]
    assert len(goes_on) == 1 and goes_on[0]["message"].endswith("it goes on"), goes_on
    # the same map again (new stamp): recognised, nothing rebuilt or replanned
    grid_before = planner._grid
    again = _send_map(client, bumped)
    assert wait_for(lambda: _accepted(client, again), 10.0)
    status = next(s for s in _statuses(client) if s.get("map_stamp") == again)
    assert planner._grid is grid_before
    assert "identical to the map in use" in status["message"], status
    goal = _send_goal(client, 0.0, 2.6)  # finished before: a new request, same structure
    assert wait_for(lambda: any(s["state"] == "succeeded" for s in _about(client, goal)), TIMEOUT)
    done = next(s for s in _about(client, goal) if s["state"] == "succeeded")
    assert float(done["build_time_s"]) == 0.0 and done["map_stamp"] == again


def test_the_same_goal_again_does_not_restart_the_running_solve_nor_redo_its_plan(system):
    planner, _, client, _ = system
    f_stamp = _send_map(client, flat_grid(x=(-1.1, 1.1)))  # a new window: compiles first
    assert wait_for(lambda: _accepted(client, f_stamp), 10.0)
    first = _send_goal(client, 0.0, 1.0)
    assert wait_for(lambda: _solving(client, first) is not None, 30.0)
    request = int(_solving(client, first)["request"])
    repeat = _send_goal(client, 0.0, 1.0)
    assert wait_for(lambda: _final(client, request) is not None, TIMEOUT), client.states()
    assert _final(client, request)["state"] == "succeeded"
    ignored = _about(client, repeat)
    assert [s["state"] for s in ignored] == ["ignored"], ignored
    assert ignored[0]["same_as"] == str(request) and "request" not in ignored[0]
    assert not [s for s in client.states() if s.get("request") == str(request + 1)]  # no new request
    # once its plan is published, the same goal again is answered by that plan
    plan_stamp = _final(client, request)["plan_stamp"]
    later = _send_goal(client, 0.0, 1.0)
    assert wait_for(lambda: _about(client, later), 10.0)
    time.sleep(0.3)
    assert [(s["state"], s.get("plan_stamp")) for s in _about(client, later)] == \
        [("ignored", plan_stamp)]


def test_a_stand_there_goal_inside_a_3_m_pit_is_refused_before_any_solve(system):
    planner, _, client, _ = system
    pit = flat_grid(x=(-0.9, 0.9))
    ys = pit.origin[1] + pit.resolution * np.arange(pit.heights.shape[0])
    pit.heights[np.abs(ys) < 0.5] = -3.0
    stamp = _send_map(client, pit)
    assert wait_for(lambda: _accepted(client, stamp), 10.0)
    goal = _send_goal(client, 0.0, 0.0)
    assert wait_for(lambda: any(s["state"] == "failed" for s in _about(client, goal)), 30.0)
    failed = next(s for s in _statuses(client) if s.get("goal_stamp") == goal)
    assert "goal.com: no landable ground within the foot's reach" in failed["message"], failed
    assert "iterations" not in failed  # refused by the prechecks: no solve ran


def test_a_plan_made_for_another_robot_is_not_validated(system):
    from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
    from diagnostic_msgs.msg import DiagnosticArray
    from hopper_planner.model import RobotModel
    import dataclasses

    planner, simulator, client, _ = system
    assert wait_for(lambda: client.count("plan") > 0, TIMEOUT)
    plan, forces = copy.deepcopy(client.last("plan")), copy.deepcopy(client.last("forces"))
    stamp = client.get_clock().now().to_msg()
    plan.header.stamp = forces.header.stamp = stamp
    light = dataclasses.replace(simulator._settings.trial.robot, mass=60.0)
    assert isinstance(light, RobotModel)
    info = conv.status_array(copy.deepcopy(plan.header), "hopper_planner: plan info",
                             "succeeded", "plan made for", conv.robot_values(light))
    latched_publisher(client, DiagnosticArray, "/planner_node/plan_info").publish(info)
    time.sleep(0.2)
    latched_publisher(client, MultiDOFJointTrajectory, "/planner_node/plan").publish(plan)
    latched_publisher(client, JointTrajectory, "/planner_node/contact_forces").publish(forces)
    key = conv.stamp_key(stamp)
    assert wait_for(lambda: _verdict(client, key) is not None, TIMEOUT)
    verdict = _verdict(client, key)
    assert verdict.status[0].message.startswith(
        "ERROR: cannot validate: the plan was made for another robot: robot.mass 60.0 (plan) "
        "vs 80.0 (ours)"), verdict.status[0].message


def test_topics_and_frame_cannot_change_at_runtime(system):
    from rclpy.parameter import Parameter

    planner, simulator, _, _ = system
    result = planner.set_parameters([Parameter("frame_id", value="odom")])[0]
    assert not result.successful and "read-only" in result.reason
    assert planner._settings["frame_id"] == "map"
    result = simulator.set_parameters([Parameter("plan_topic", value="/elsewhere")])[0]
    assert not result.successful and "read-only" in result.reason


def test_heavy_height_maps_are_refused_by_size(system):
    """A cloud whose points are padded beyond formulation.height_map.max_point_step is refused
    with the reason; a message beyond the byte limit is refused before it is deserialised."""
    planner, _, client, context = system
    msg = conv.grid_to_pointcloud(flat_grid(), client.header())
    padded = 128
    raw = np.frombuffer(bytes(msg.data), np.uint8).reshape(-1, msg.point_step)
    wide = np.zeros((raw.shape[0], padded), np.uint8)
    wide[:, :msg.point_step] = raw
    msg.point_step, msg.row_step = padded, padded * msg.width
    msg.data = wide.tobytes()
    stamp = _stamp(msg.header)
    client.map_pub.publish(msg)
    assert wait_for(lambda: any(s.get("map_stamp") == stamp for s in client.states()), 10.0)
    status = next(s for s in _statuses(client) if s.get("map_stamp") == stamp)
    assert status["state"] == "failed"
    assert "points are 128 bytes each, more than the limit of 64" in status["message"], status
    # the byte limit, checked on the serialised message (a small limit for the test)
    refused, maps = [], []
    from rclpy.node import Node
    probe = Node("size_probe", context=context)
    common.subscribe_height_map(probe, maps.append, refused.append, lambda: 10_000)
    from rclpy.executors import SingleThreadedExecutor
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(probe)
    client.map_pub.publish(conv.grid_to_pointcloud(flat_grid(), client.header()))  # 41 x 101 x 12 B
    end = time.monotonic() + 10.0
    while not refused and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    executor.shutdown()
    probe.destroy_node()
    assert refused and not maps
    assert "bytes, more than the limit of 10000" in refused[0]


def test_odometry_in_odom_goes_through_the_static_transform_and_its_child_frame_is_checked(system):
    """odometry.transform = the pose of odom in map: 90 deg about z, then (1, 2, 0). Odometry in
    odom at (0.5, 0, 1.1), upright, moving 1 m/s along its body x: in map the start is at
    (1, 2.5, 1.1), moving along +y, yawed 90 deg; another child frame or frame is refused."""
    from nav_msgs.msg import Odometry
    from rclpy.parameter import Parameter

    planner, _, client, _ = system
    c = float(np.cos(np.pi / 4))
    assert planner.set_parameters([Parameter("odometry.transform",
                                             value=[1.0, 2.0, 0.0, c, 0.0, 0.0, c])])[0].successful
    try:
        def odometry(frame="odom", child="base_link"):
            msg = Odometry(header=client.header(frame), child_frame_id=child)
            msg.pose.pose.position.x, msg.pose.pose.position.z = 0.5, 1.1
            msg.pose.pose.orientation.w = 1.0
            msg.twist.twist.linear.x = 1.0
            return msg

        client.odom_pub.publish(odometry())
        assert wait_for(lambda: planner._start is not None
                        and abs(planner._start.com[1] - 2.5) < 1e-9, 10.0)
        start = planner._start
        assert np.allclose(start.com, [1.0, 2.5, 1.1], atol=1e-9)
        assert np.allclose(start.velocity, [0.0, 1.0, 0.0], atol=1e-9)
        assert np.allclose(start.orientation, [c, 0.0, 0.0, c], atol=1e-9)
        for bad, needle in ((odometry(child="odom"), "child_frame_id 'odom', expected the body "
                             "frame 'base_link'"),
                            (odometry(frame="world"), "frame 'world', but the planner accepts "
                             "'map' or 'odom'")):
            count = len(client.states())
            client.odom_pub.publish(bad)
            assert wait_for(lambda: any(needle in s["message"] for s in _statuses(client)[count:]),
                            10.0), _statuses(client)[count:]
            assert planner._start is start  # kept
        refused = planner.set_parameters([Parameter("odometry.transform",
                                                    value=[0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0])])[0]
        assert not refused.successful and "is not unit" in refused.reason
    finally:
        planner.set_parameters([Parameter("odometry.transform",
                                          value=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])])


def test_a_second_planner_with_the_same_name_is_warned_about(system):
    planner, _, client, context = system
    twin = PlannerNode(context=context)
    try:
        from rclpy.executors import SingleThreadedExecutor
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(twin)
        end = time.monotonic() + 15.0
        while not (planner.duplicates and twin.duplicates) and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.1)
        assert planner.duplicates == 1 and twin.duplicates == 1
        assert wait_for(lambda: any(s["state"] == "warning" and s.get("input") == "graph"
                                    for s in client.states()), 10.0)
        executor.shutdown()
    finally:
        twin.destroy_node()


def test_queue_depths_come_from_the_parameters_and_are_checked(system):
    """queues.goal / queues.odometry set the subscriptions' depths at start-up (a 50 Hz goal
    burst during a build overflowed a queue of 10), are read-only, and must be >= 1."""
    from rclpy.parameter import Parameter

    from hopper_planner.errors import HopperPlannerError

    _, _, _, context = system
    node = PlannerNode(context=context, namespace="/queues_test", parameter_overrides=[
        Parameter("queues.goal", value=7), Parameter("queues.odometry", value=3)])
    try:
        depths = {s.topic_name.rsplit("/", 1)[-1]: s.qos_profile.depth for s in node.subscriptions}
        assert depths["goal_pose"] == 7 and depths["odom"] == 3, depths
        result = node.set_parameters([Parameter("queues.goal", value=10)])[0]
        assert not result.successful and "read-only" in result.reason
    finally:
        node.destroy_node()
    with pytest.raises(HopperPlannerError, match="queues.goal: must be >= 1"):
        PlannerNode(context=context, namespace="/queues_test",
                    parameter_overrides=[Parameter("queues.goal", value=0)]).destroy_node()
