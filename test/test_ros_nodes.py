"""Planner and simulator nodes in one process with a test client, on their own ROS domain."""
import time

import numpy as np
import pytest

from hopper_planner import quaternion as Q
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.demo import scenario_grid
from hopper_planner.ros.planner_node import PlannerNode
from hopper_planner.ros.simulator_node import SimulatorNode
from ros_helpers import Client, parameter_for_test, ros_context, spinning, wait_for

DOMAIN = 61
TIMEOUT = 90.0


@pytest.fixture(scope="module")
def system():
    with ros_context(DOMAIN) as context:
        planner = PlannerNode(context=context)
        simulator = SimulatorNode(context=context)
        client = Client(context)
        with spinning(context, [planner, simulator, client]):
            yield planner, simulator, client
        for node in (planner, simulator, client):
            node.destroy_node()


def _finished(client, start):
    return lambda: any(s.get("state") in ("succeeded", "failed") for s in client.states()[start:])


def test_without_a_height_map_it_plans_on_the_default_task_terrain(system):
    planner, _, client = system
    assert planner._grid is None
    client.send_goal(0.0, 0.9, 0.0)
    assert wait_for(_finished(client, 0), TIMEOUT), client.states()
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
    # it says so: planned on the default task's terrain, not on a map
    assert client.states()[-1]["terrain"] == "default_task 'obstacle' (no height map received)"
    # a structure new to the node is handed to the disk cache's worker after it is published:
    # its native library is asked for ("off": the test suite turns libraries off)
    assert client.states()[-1]["library"] == "off", client.states()[-1]
    # the simulator publishes its path and its verdict on two topics: wait for both, so that
    # neither arrives late into the next test's counts
    assert wait_for(lambda: client.count("plan") == 1 and client.count("verdict") == 1
                    and client.count("simulated_path") == 1, TIMEOUT)
    foot = np.array([[p.transforms[1].translation.y, p.transforms[1].translation.z]
                     for p in client.last("plan").points])
    # default_task is the obstacle: the foot passes its 0.55 m ridge at y = 0
    crossing = np.searchsorted(foot[:, 0], 0.0)
    a, b = foot[crossing - 1], foot[crossing]
    assert a[1] + (b[1] - a[1]) * (0.0 - a[0]) / (b[0] - a[0]) >= 0.55
    assert conv.status_values(client.last("verdict"))["feasible"] == "True"


def test_height_map_and_goal_give_plan_forces_paths_markers_and_verdict(system):
    planner, _, client = system
    grid = scenario_grid("obstacle", 0.02, (-0.6, 0.6), (-2.2, 1.7))
    client.send_map(grid)
    assert wait_for(lambda: planner._grid is not None, 10.0)
    start, counts = len(client.states()), {k: client.count(k) for k in client.got}
    client.send_goal(0.0, 0.9, 0.0)  # z = 0: stand there
    assert wait_for(_finished(client, start), TIMEOUT), client.states()
    states = [s for s in client.states()[start:] if "request" in s]
    assert [s["state"] for s in states] == ["solving", "succeeded"], states
    assert float(states[-1]["max_violation"]) <= 5e-5
    outputs = ("plan", "forces", "com_path", "foot_path", "markers", "verdict", "simulated_path")
    assert wait_for(lambda: all(client.count(k) == counts[k] + 1 for k in outputs), TIMEOUT), \
        {k: (counts[k], client.count(k)) for k in outputs}
    plan, forces = client.last("plan"), client.last("forces")
    com_path, foot_path, markers = client.last("com_path"), client.last("foot_path"), client.last("markers")
    # one plan stamp and frame on every output
    stamps = {conv.stamp_key(m.header.stamp) for m in (plan, forces, com_path, foot_path)}
    assert len(stamps) == 1 and plan.header.frame_id == "map"
    assert states[-1]["plan_stamp"] == "{}.{:09d}".format(*stamps.pop())
    steps = int(states[-1]["steps"])
    knots = [int(k) for k in states[-1]["knots_per_phase"].split("/")]  # one, or one per phase
    n = (sum(knots) if len(knots) > 1 else (2 * steps - 1) * knots[0]) + 1  # the node's schedule
    assert plan.joint_names == ["com", "foot"] and len(plan.points) == n
    t = [conv.seconds(p.time_from_start) for p in plan.points]
    assert np.all(np.diff(t) > 0)
    final = plan.points[-1].transforms[0].translation
    assert np.allclose([final.x, final.y, final.z], [0.0, 0.9, 1.1], atol=1e-6)  # terrain + h_b
    assert forces.joint_names == ["foot_fx", "foot_fy", "foot_fz"]
    assert max(p.effort[2] for p in forces.points) > 80 * 9.81  # it pushes off
    assert len(com_path.poses) == n and len(foot_path.poses) == n
    end = plan.points[-1].velocities[0]  # goals end at rest by default (goal.rest)
    assert np.allclose([end.linear.x, end.linear.y, end.linear.z, end.angular.x, end.angular.y,
                        end.angular.z], 0.0, atol=1e-6)
    namespaces = {m.ns for m in markers.markers}
    assert {"body", "foot", "force", "terrain"} <= namespaces
    verdict = conv.status_values(client.last("verdict"))
    assert verdict["state"] == "OK" and verdict["feasible"] == "True", verdict
    assert float(verdict["com_rmse_z"]) < 1e-3 and float(verdict["max_theta_rad"]) < 0.35
    # the foot clears the ridge between knots on the published plan
    foot = np.array([[p.transforms[1].translation.y, p.transforms[1].translation.z] for p in plan.points])
    crossing = np.searchsorted(foot[:, 0], 0.0)
    a, b = foot[crossing - 1], foot[crossing]
    assert a[1] + (b[1] - a[1]) * (0.0 - a[0]) / (b[0] - a[0]) >= 0.55


def test_second_goal_preempts_the_running_solve(system):
    planner, _, client = system
    # a map of a new window is a new problem for the node: the first goal must compile its
    # NLP (about a second), so the second goal certainly arrives while the first one runs
    stamp = planner._grid_stamp
    client.send_map(scenario_grid("obstacle", 0.02, (-0.7, 0.7), (-2.2, 1.7)))
    assert wait_for(lambda: planner._grid_stamp != stamp, 10.0)
    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, 0.5, 0.0)
    assert wait_for(lambda: any(s["state"] == "solving" for s in client.states()[start:]), 30.0)
    client.send_goal(0.0, 0.9, 1.15)
    assert wait_for(lambda: any(s.get("state") == "succeeded" for s in client.states()[start:]), TIMEOUT)
    assert wait_for(lambda: client.count("plan") > plans, 5.0)
    states = [s for s in client.states()[start:] if "request" in s]
    finals = [s for s in states if s["state"] != "solving"]
    assert [s["state"] for s in finals] == ["preempted", "succeeded"], states
    assert client.count("plan") == plans + 1  # the preempted solve published nothing
    final = client.last("plan").points[-1].transforms[0].translation
    assert np.allclose([final.x, final.y, final.z], [0.0, 0.9, 1.15], atol=1e-6)


def test_goal_orientation_is_used_when_asked(system):
    planner, _, client = system
    from rclpy.parameter import Parameter
    assert planner.set_parameters([Parameter("use_goal_orientation", value=True)])[0].successful
    try:
        start, plans = len(client.states()), client.count("plan")
        yaw = Q.from_axis_angle([0, 0, 1], np.pi / 2 + 0.3)
        client.send_goal(0.0, 0.9, 0.0, q=yaw)
        assert wait_for(_finished(client, start), TIMEOUT)
        assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
        assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
        r = client.last("plan").points[-1].transforms[0].rotation
        assert Q.angle_between(np.array([r.w, r.x, r.y, r.z]), yaw) < 1e-3
    finally:
        planner.set_parameters([Parameter("use_goal_orientation", value=False)])


def test_invalid_parameter_is_refused_with_a_reason(system):
    planner, _, _ = system
    from rclpy.parameter import Parameter
    result = planner.set_parameters([Parameter("robot.mass", value=-3.0)])[0]
    # the descriptor's range (config/limits.yaml) refuses it before the node's own checks
    assert not result.successful and "robot.mass" in result.reason and "range" in result.reason
    assert planner.get_parameter("robot.mass").value == 80.0
    # in range, but no rigid body has these principal moments: the model's own check refuses
    result = planner.set_parameters([Parameter("robot.inertia", value=[1.0, 1.0, 5.0])])[0]
    assert not result.successful and "triangle" in result.reason, result.reason
    assert list(planner.get_parameter("robot.inertia").value) != [1.0, 1.0, 5.0]
    result = planner.set_parameters([Parameter("schedule.knots_per_phase", value=1)])[0]
    assert not result.successful and "knots_per_phase" in result.reason
    result = planner.set_parameters([Parameter("default_task", value="volcano")])[0]
    assert not result.successful and "volcano" in result.reason


def test_an_identical_map_costs_nothing_and_the_status_names_the_map_used(system):
    """The same map republished: the map in use is kept; the same goal again is answered by
    the plan already published; a nudged goal is solved on the compiled problem (build 0),
    starting from the published plan's solution (warm_start), and its status names the map
    stamp it planned on; with the parameter warm_start off, the next one starts cold."""
    planner, _, client = system
    grid = scenario_grid("obstacle", 0.02, (-0.66, 0.66), (-2.2, 1.7))  # a window of its own
    finals = []

    def goal_on_the_map(x: float) -> None:
        stamp, kept = planner._grid_stamp, planner._grid
        client.send_map(grid)
        assert wait_for(lambda: planner._grid_stamp != stamp, 10.0)
        if finals:
            assert planner._grid is kept  # identical: nothing replaced
        start = len(client.states())
        client.send_goal(x, 0.9, 0.0)
        assert wait_for(lambda: any(s.get("state") in ("succeeded", "failed", "ignored")
                                    for s in client.states()[start:]), TIMEOUT), client.states()
        finals.append(client.states()[-1])

    for x in (0.0, 0.0, 0.02):
        goal_on_the_map(x)
    with parameter_for_test(planner, "warm_start", False):
        goal_on_the_map(0.04)
    first, again, nudged, cold = finals
    assert first["state"] == "succeeded" and float(first["build_time_s"]) > 0.0, first
    assert first["warm_start"] == "false"                        # a new window: nothing to start from
    assert again["state"] == "ignored" and again["plan_stamp"] == first["plan_stamp"], again
    assert nudged["state"] == "succeeded", nudged
    assert float(nudged["build_time_s"]) == 0.0                  # republished: nothing rebuilt
    assert nudged["warm_start"] == "true", nudged
    assert cold["state"] == "succeeded" and cold["warm_start"] == "false", cold
    # each status names the map stamp it planned on (republished: a new stamp each time)
    assert cold["map_stamp"] == planner._grid_stamp != nudged["map_stamp"] != first["map_stamp"]


def test_gap_in_a_height_map_is_found_and_leapt(system):
    """The paper models the gap in the formulation; on a height map the node finds it itself
    (terrain far below the ground on both sides along the way) and keeps footholds out."""
    planner, _, client = system
    stamp = planner._grid_stamp
    client.send_map(scenario_grid("gap", 0.02, (-0.6, 0.6), (-2.2, 1.7)))
    assert wait_for(lambda: planner._grid_stamp != stamp, 10.0)
    start, plans = len(client.states()), client.count("plan")
    # the automatic schedule's first candidate (4 steps) stalls after 37 iterations and the
    # second (5 steps) converges in 10; its build is skipped when the budget left is below
    # its expected build time, which happened in a loaded CI run (builds of 7-9 s there)
    with parameter_for_test(planner, "solver.max_wall_time", 120.0):
        client.send_goal(0.0, 0.9, 0.0)
        assert wait_for(_finished(client, start), TIMEOUT)
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
    assert wait_for(lambda: client.count("plan") == plans + 1, TIMEOUT)
    key = conv.stamp_key(client.last("plan").header.stamp)
    # this plan's forces and verdict (topics have no order between them)
    assert wait_for(lambda: conv.stamp_key(client.last("forces").header.stamp) == key
                    and _verdict_for(client, key) is not None, TIMEOUT)
    plan = conv.plan_from_messages(client.last("plan"), client.last("forces"), 1e-6)
    holds = plan.foot[plan.contact, 1]
    assert np.all((holds < -0.5) | (holds > 0.5)) and holds.min() < -0.5 < 0.5 < holds.max()
    assert plan.foot[:, 2].min() > -1e-6  # never below the ground, let alone in the gap
    assert conv.status_values(_verdict_for(client, key))["feasible"] == "True"


def test_start_state_comes_from_the_latest_odometry(system):
    planner, _, client = system
    from nav_msgs.msg import Odometry

    odom = Odometry(header=client.header(), child_frame_id="base_link")
    odom.pose.pose.position.y, odom.pose.pose.position.z = -1.2, 1.1
    odom.pose.pose.orientation = conv.ros_quaternion(Q.from_axis_angle([0, 0, 1], np.pi / 2))
    client.odom_pub.publish(odom)
    assert wait_for(lambda: planner._start is not None, 10.0)
    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, 0.9, 0.0)
    assert wait_for(_finished(client, start), TIMEOUT)
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
    assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
    first = client.last("plan").points[0].transforms[0]
    assert np.allclose([first.translation.x, first.translation.y, first.translation.z],
                       [0.0, -1.2, 1.1], atol=1e-9)
    q = first.rotation
    assert Q.angle_between(np.array([q.w, q.x, q.y, q.z]),
                           Q.from_axis_angle([0, 0, 1], np.pi / 2)) < 1e-9
    # the plan is stamped with the time of the start state it was planned from, not when it
    # was published (issue 10); a second goal from the same start gets a distinct stamp
    plan_stamp = conv.stamp_key(client.last("plan").header.stamp)
    assert plan_stamp == conv.stamp_key(odom.header.stamp)
    assert client.states()[-1]["plan_stamp"] == "{}.{:09d}".format(*plan_stamp)
    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, 0.8, 0.0)
    assert wait_for(_finished(client, start), TIMEOUT)
    assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
    second = conv.stamp_key(client.last("plan").header.stamp)
    assert second != plan_stamp and abs((second[0] - plan_stamp[0]) * 1e9
                                        + second[1] - plan_stamp[1]) < 1e3  # ns, nudged


def _levels(client):
    with client.lock:
        return [(conv.status_values(m)["state"], m.status[0].level) for m in client.got["status"]]


def test_markers_forces_and_status_levels_keep_msg_docs_promises(system):
    """~/markers starts with DELETEALL and sends at most markers.max_terrain_points terrain
    cubes; ~/contact_forces is exactly zero wherever the foot moves (flight); every status
    state has the documented level (solving/succeeded OK, preempted WARN, failed ERROR)."""
    from diagnostic_msgs.msg import DiagnosticStatus

    planner, _, client = system
    assert wait_for(lambda: client.count("markers") > 0 and client.count("plan") > 0, TIMEOUT)
    markers = client.last("markers").markers
    assert markers[0].action == markers[0].DELETEALL
    limit = planner.get_parameter("markers.max_terrain_points").value
    terrain = [m for m in markers if m.ns == "terrain"]
    assert terrain and all(len(m.points) <= limit for m in terrain)
    plan, forces = client.last("plan"), client.last("forces")
    moving = [k for k, p in enumerate(plan.points)
              if np.linalg.norm([p.velocities[1].linear.x, p.velocities[1].linear.y,
                                 p.velocities[1].linear.z]) > 0.0]
    assert moving, "the plan has flight intervals"
    for k in moving:  # the interval from k to k+1 is in flight: both ends carry no force
        assert list(forces.points[k].effort) == [0.0, 0.0, 0.0]
        assert list(forces.points[k + 1].effort) == [0.0, 0.0, 0.0]
    expected = {"solving": DiagnosticStatus.OK, "succeeded": DiagnosticStatus.OK,
                "accepted": DiagnosticStatus.OK, "ignored": DiagnosticStatus.OK,
                "warning": DiagnosticStatus.WARN,
                "preempted": DiagnosticStatus.WARN, "failed": DiagnosticStatus.ERROR}
    seen = _levels(client)
    assert {s for s, _ in seen} >= {"solving", "succeeded", "preempted"}
    for state, level in seen:
        assert level == expected[state], (state, level)


def _republished(client, change):
    """The last plan and forces with a new stamp, after change(plan, forces) edits them."""
    import copy

    plan, forces = (copy.deepcopy(m) for m in client.planners_last())
    stamp = client.get_clock().now().to_msg()
    plan.header.stamp = forces.header.stamp = stamp
    change(plan, forces)
    return plan, forces, client.mark_republished(stamp)


def _verdict_for(client, key):
    with client.lock:
        for m in client.got["verdict"]:
            if conv.stamp_key(m.header.stamp) == key:
                return m
    return None


def test_plan_dense_is_sampled_at_the_rate_and_agrees_with_the_re_integration(system):
    """~/plan_dense: points every 1/dense.rate s with accelerations, the knot plan's stamp,
    and the simulator's re-integration of the knot plan within micrometres of it; a dense
    plan shifted by 0.1 s in time is caught (dense_check FAILED, verdict ERROR)."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
    from ros_helpers import latched_publisher

    planner, _, client = system
    assert wait_for(lambda: client.count("dense") > 0 and client.count("verdict") > 0, TIMEOUT)
    assert wait_for(lambda: _verdict_for(client, conv.stamp_key(client.last("dense").header.stamp))
                    is not None, TIMEOUT)
    dense_msg, plan = client.last("dense"), client.last("plan")
    assert conv.stamp_key(dense_msg.header.stamp) == conv.stamp_key(plan.header.stamp)
    rate = planner.get_parameter("dense.rate").value
    t = np.array([conv.seconds(p.time_from_start) for p in dense_msg.points])
    end = conv.seconds(plan.points[-1].time_from_start)
    assert dense_msg.joint_names == ["com", "foot"] and abs(t[-1] - end) < 1e-9
    assert np.allclose(np.diff(t)[:-1], 1.0 / rate, atol=1e-8) and np.diff(t)[-1] <= 1.0 / rate
    assert all(len(p.accelerations) == 2 for p in dense_msg.points)
    assert all(len(p.accelerations) == 2 for p in plan.points)  # the knots carry them too
    verdict = conv.status_values(_verdict_for(client, conv.stamp_key(dense_msg.header.stamp)))
    assert verdict["dense_check"].startswith("ok"), verdict
    assert int(verdict["dense_points"]) == len(dense_msg.points)
    assert max(float(v) for v in verdict["dense_com_rmse_m"].split(",")) < 1e-4
    assert float(verdict["dense_orientation_rmse_rad"]) < 0.05

    import copy
    stamp = client.get_clock().now().to_msg()
    client.mark_republished(stamp)
    shifted, plan2, forces2 = (copy.deepcopy(m) for m in (dense_msg, *client.planners_last()))
    for m in (shifted, plan2, forces2):
        m.header.stamp = stamp
    late = [p for p in shifted.points if conv.seconds(p.time_from_start) + 0.1 < end]
    for p in late:  # the same samples, labelled 0.1 s late
        p.time_from_start = conv.duration(conv.seconds(p.time_from_start) + 0.1)
    shifted.points = late
    latched_publisher(client, MultiDOFJointTrajectory, "/planner_node/plan_dense").publish(shifted)
    latched_publisher(client, MultiDOFJointTrajectory, "/planner_node/plan").publish(plan2)
    latched_publisher(client, JointTrajectory, "/planner_node/contact_forces").publish(forces2)
    key = conv.stamp_key(stamp)
    assert wait_for(lambda: _verdict_for(client, key) is not None, TIMEOUT)
    bad = _verdict_for(client, key)
    values = conv.status_values(bad)
    assert values["dense_check"].startswith("FAILED"), values
    assert bad.status[0].level == DiagnosticStatus.ERROR


def test_simulator_says_infeasible_or_cannot_validate(system):
    from diagnostic_msgs.msg import DiagnosticStatus
    from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

    from ros_helpers import latched_publisher

    _, simulator, client = system
    assert wait_for(lambda: client.count("plan") > 0 and client.count("forces") > 0, TIMEOUT)
    plan_pub = latched_publisher(client, MultiDOFJointTrajectory, "/planner_node/plan")
    forces_pub = latched_publisher(client, JointTrajectory, "/planner_node/contact_forces")
    mu = simulator._settings.trial.robot.friction_coefficient

    def outside_the_cone(plan, forces):
        k = int(np.argmax([p.effort[2] for p in forces.points]))
        forces.points[k].effort[0] = 0.0
        forces.points[k].effort[1] = 1.5 * mu * forces.points[k].effort[2]

    def wrong_joints(plan, forces):
        plan.joint_names = ["base", "foot"]

    # a tumbling re-integration took 2 s alone and over the 10 s default budget in a loaded run
    with parameter_for_test(simulator, "budget", 120.0):  # verdict budget
        for change, level, needle in ((outside_the_cone, "ERROR", "INFEASIBLE"),
                                      (wrong_joints, "ERROR", "cannot validate")):
            plan, forces, key = _republished(client, change)
            plan_pub.publish(plan)
            forces_pub.publish(forces)
            assert wait_for(lambda: _verdict_for(client, key) is not None, TIMEOUT), needle
            verdict = _verdict_for(client, key)
            assert needle in verdict.status[0].message
            assert verdict.status[0].level == DiagnosticStatus.ERROR
            values = conv.status_values(verdict)
            assert values["state"] == level
            if needle == "INFEASIBLE":
                assert values["feasible"] == "False"
                assert values["check.friction_cone"].startswith("FAILED")


def test_a_goal_5_m_away_gets_a_rest_plan_with_the_hop_count_chosen(system):
    # the simulator's verdict budget raised: the 6 s plan's verdict took 10.6 s in a loaded
    # full run (before the re-integration's float right-hand side)
    with parameter_for_test(system[1], "budget", 120.0):
        _a_goal_5_m_away(system)


def _a_goal_5_m_away(system):
    from ros_helpers import flat_grid

    planner, _, client = system
    client.send_map(flat_grid(x=(-1.0, 1.0), y=(-2.4, 4.8), res=0.04), wait=30.0)
    start = len(client.states())
    client.send_goal(0.0, 3.6, 0.0)  # the start is (0, -1.4): 5 m away, "stand there"
    assert wait_for(_finished(client, start), TIMEOUT), client.states()
    final = [s for s in client.states()[start:] if "request" in s][-1]
    assert final["state"] == "succeeded", final
    assert final["schedule"] == "automatic" and int(final["steps"]) >= 3, final
    assert "chosen" in final["schedule_tries"]
    # the plan the final status names (a status may overtake its plan: no order across topics)
    assert wait_for(lambda: "{}.{:09d}".format(*conv.stamp_key(client.last("plan").header.stamp))
                    == final["plan_stamp"], 10.0)
    end = client.last("plan").points[-1]
    twist = end.velocities[0]
    assert np.allclose([twist.linear.x, twist.linear.y, twist.linear.z], 0.0, atol=1e-6)
    assert np.allclose([end.transforms[0].translation.y, end.transforms[0].translation.z],
                       [3.6, 1.1], atol=1e-6)
    # the verdict on this plan (a late one on the previous test's republished plans may come
    # first: it is matched by the plan's stamp)
    key = conv.stamp_key(client.last("plan").header.stamp)
    assert wait_for(lambda: _verdict_for(client, key) is not None, TIMEOUT)
    verdict = conv.status_values(_verdict_for(client, key))
    assert verdict["feasible"] == "True", verdict
    assert verdict.get("check.rest_holds", "").startswith("ok"), verdict
    assert verdict["check.rest_holds"].startswith("ok") and float(verdict["final_speed_mps"]) < 0.05


def _messages(client) -> list[str]:
    with client.lock:
        return [m.status[0].message if m.status else "" for m in client.got["status"]]


def test_odometry_out_of_order_from_the_future_or_impossibly_fast_is_refused(system):
    """Each refusal keeps the start in use and says why in a failed status (input odom)."""
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Odometry

    planner, _, client = system

    def odometry(y: float, stamp_shift_s: float = 0.0, vy: float = 0.0, wz: float = 0.0):
        msg = Odometry(header=client.header(), child_frame_id="base_link")
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        ns += int(stamp_shift_s * 1e9)
        msg.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        msg.pose.pose.position.y, msg.pose.pose.position.z = y, 1.1
        msg.pose.pose.orientation.w = 1.0
        msg.twist.twist.linear.y, msg.twist.twist.angular.z = vy, wz
        return msg

    client.odom_pub.publish(odometry(-1.3))
    assert wait_for(lambda: planner._start is not None and abs(planner._start.com[1] + 1.3) < 1e-12,
                    10.0)
    for bad, needle in ((odometry(-1.0, -60.0), "out of order"),
                        (odometry(-1.0, 30.0), "in the future"),
                        (odometry(-1.0, vy=100.0), "speed 100 is beyond 10"),
                        (odometry(-1.0, vy=1e300), "speed inf is beyond 10"),
                        (odometry(-1.0, wz=50.0), "angular speed 50 is beyond 30")):
        count = len(client.states())
        client.odom_pub.publish(bad)
        assert wait_for(lambda: any(needle in m for m in _messages(client)[count:]), 10.0), \
            (needle, _messages(client)[count:])
        assert abs(planner._start.com[1] + 1.3) < 1e-12            # the start in use is kept
    client.odom_pub.publish(odometry(-1.2, 0.5))                     # newer and plausible
    assert wait_for(lambda: abs(planner._start.com[1] + 1.2) < 1e-12, 10.0)


def test_a_verdict_that_outruns_the_simulator_budget_says_so(system):
    from rclpy.parameter import Parameter

    _, simulator, client = system
    assert wait_for(lambda: client.count("plan") > 0 and client.count("forces") > 0, TIMEOUT)
    from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

    from ros_helpers import latched_publisher
    plan_pub = latched_publisher(client, MultiDOFJointTrajectory, "/planner_node/plan")
    forces_pub = latched_publisher(client, JointTrajectory, "/planner_node/contact_forces")
    budget = simulator.get_parameter("budget").value
    assert simulator.set_parameters([Parameter("budget", value=1e-4)])[0].successful
    try:
        plan, forces, key = _republished(client, lambda plan, forces: None)
        plan_pub.publish(plan)
        forces_pub.publish(forces)
        assert wait_for(lambda: _verdict_for(client, key) is not None, TIMEOUT)
        verdict = _verdict_for(client, key)
        assert verdict.status[0].message.endswith("cannot validate: budget exceeded (0.0001 s)")
    finally:
        assert simulator.set_parameters([Parameter("budget", value=budget)])[0].successful


def test_a_plan_from_later_odometry_starts_from_the_last_plan_shifted_in_time(system):
    """warm_start with odometry (issue 10): a goal planned from odometry stamped 0.1 s after
    the plan before (stamped with its own odometry start) starts from that plan's solution
    shifted by 0.1 s (status value warm_shift_s)."""
    planner, _, client = system
    from nav_msgs.msg import Odometry
    from rclpy.time import Duration as RclDuration

    def odometry(t0, seconds, position, rotation):
        odom = Odometry(header=client.header(), child_frame_id="base_link")
        odom.header.stamp = (t0 + RclDuration(nanoseconds=int(seconds * 1e9))).to_msg()
        odom.pose.pose.position.x, odom.pose.pose.position.y, odom.pose.pose.position.z = position
        odom.pose.pose.orientation = rotation
        client.odom_pub.publish(odom)
        time.sleep(0.3)  # taken as the start before the goal that follows

    def plan_goal():
        return _plan_goal(client, 0.8)

    plan_goal()
    knot = client.last("plan").points[0].transforms[0]
    xyz = (knot.translation.x, knot.translation.y, knot.translation.z)
    t0 = planner.get_clock().now() - RclDuration(seconds=0.6)
    odometry(t0, 0.0, xyz, knot.rotation)
    plan_goal()                                          # from odometry at t0
    odometry(t0, 0.1, (xyz[0], xyz[1] + 0.005, xyz[2]), knot.rotation)
    shifted = plan_goal()                                # from odometry at t0 + 0.1 s
    assert float(shifted["warm_shift_s"]) == pytest.approx(0.1, abs=1e-4), shifted
    assert shifted["warm_start"] == "true"


def _plan_goal(client, y: float) -> dict[str, str]:
    """Send the goal (0, y) and wait for its plan: its final status (succeeded)."""
    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, y, 0.0)
    assert wait_for(_finished(client, start), TIMEOUT)
    done = client.states()[-1]
    assert done["state"] == "succeeded", done
    assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
    return done


def test_a_replan_from_odometry_along_the_plan_is_the_plan_projected_and_feasible(system):
    """Odometry at the state 0.1 s along the current plan (its knot nearest 0.1 s, stamped with
    that knot's time): the replan is the plan shifted and projected onto the constraints
    (ipopt_status Warm_Start_Projected, 0 IPOPT iterations, hessian none), starts at that
    state, and the simulator's re-integration finds it feasible."""
    planner, _, client = system
    goal_y = 0.85  # a goal of its own: not the one tests before sent
    _plan_goal(client, goal_y)
    current = client.last("plan")
    odom = conv.odometry_along(current, 0.1, "base_link")
    client.odom_pub.publish(odom)
    time.sleep(0.3)  # taken as the start of the goal that follows
    replan = _plan_goal(client, goal_y)
    assert replan["ipopt_status"] == "Warm_Start_Projected", planner._last_plan.solver.message
    assert replan["iterations"] == "0" and replan["hessian"] == "none", replan
    assert replan["library"] == "", replan  # from memory: nothing asked of the disk cache
    shift = conv.key_ns(conv.stamp_key(odom.header.stamp)) - conv.key_ns(
        conv.stamp_key(current.header.stamp))
    assert float(replan["warm_shift_s"]) == pytest.approx(shift * 1e-9, abs=1e-3), replan
    first = client.last("plan").points[0].transforms[0].translation
    position = odom.pose.pose.position
    assert np.allclose((first.x, first.y, first.z), (position.x, position.y, position.z),
                       atol=1e-6)
    key = conv.stamp_key(client.last("plan").header.stamp)
    assert wait_for(lambda: _verdict_for(client, key) is not None, TIMEOUT)
    assert conv.status_values(_verdict_for(client, key))["feasible"] == "True"


def test_replans_follow_odometry_at_a_bounded_rate_the_latest_state_winning(system):
    """replan.on_odometry: a burst of odometry along the current plan (10 at 50 Hz) replans
    the latest goal at most replan.max_rate times a second, and the plan that stands is the
    one from the latest state, stamped with its time; off again, odometry replans nothing."""
    planner, _, client = system
    from nav_msgs.msg import Odometry
    from rclpy.parameter import Parameter

    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, 0.7, 0.0)
    assert wait_for(_finished(client, start), TIMEOUT)
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
    assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
    along = client.last("plan").points[2].transforms[0]  # a knot about 0.1 s into the plan
    assert planner.set_parameters([Parameter("replan.on_odometry", value=True),
                                   Parameter("replan.max_rate", value=2.0)])[0].successful
    try:
        start = len(client.states())
        sent = []
        for i in range(10):
            odom = Odometry(header=client.header(), child_frame_id="base_link")
            odom.pose.pose.position.x = along.translation.x
            odom.pose.pose.position.y = along.translation.y + 0.001 * i
            odom.pose.pose.position.z = along.translation.z
            odom.pose.pose.orientation = along.rotation
            client.odom_pub.publish(odom)
            sent.append(odom)
            time.sleep(0.02)
        last = conv.stamp_key(sent[-1].header.stamp)
        assert wait_for(lambda: conv.stamp_key(client.last("plan").header.stamp) == last, TIMEOUT)
        first = client.last("plan").points[0].transforms[0].translation
        assert np.allclose([first.x, first.y, first.z], [along.translation.x,
                           along.translation.y + 0.009, along.translation.z], atol=1e-6)
        with client.lock:  # the replans' times: at least 1 / max_rate apart
            times = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
                     for m in client.got["status"][start:]
                     if conv.status_values(m)["state"] == "replanning"]
        assert times and len(times) < len(sent), times
        assert np.all(np.diff(times) >= 0.5 - 1e-3), np.diff(times)
    finally:
        assert planner.set_parameters([Parameter("replan.on_odometry", value=False)])[0].successful
    time.sleep(0.5)
    plans, start = client.count("plan"), len(client.states())
    odom = Odometry(header=client.header(), child_frame_id="base_link")
    odom.pose.pose.position = sent[-1].pose.pose.position
    odom.pose.pose.orientation = along.rotation
    client.odom_pub.publish(odom)
    time.sleep(1.0)
    assert client.count("plan") == plans
    assert not [s for s in client.states()[start:] if s["state"] == "replanning"]


def test_a_new_map_s_terrain_is_made_ready_before_the_goal_that_follows(system):
    """After a plan, a new map (another ridge height, the same window): its terrain's surface,
    envelope and floor splines are made in the background before any goal asks; the goal
    that follows plans on that very terrain object."""
    planner, _, client = system
    client.send_map(scenario_grid("obstacle", 0.02, (-0.6, 0.6), (-2.2, 1.7)))
    _plan_goal(client, 0.9)
    grid = scenario_grid("obstacle", 0.02, (-0.6, 0.6), (-2.2, 1.7))
    grid = conv.HeightGrid(heights=grid.heights * (0.45 / grid.heights.max()),
                           resolution=grid.resolution, origin=grid.origin)
    client.send_map(grid)

    def prepared():
        terrains = list(planner._terrains._items._items.values())
        ready = [t for t in terrains if np.isclose(np.nanmax(t.raw), 0.45)
                 and all(k in t._functions for k in ("tensor_surface", "tensor_envelope",
                                                     "tensor_floor"))]
        return ready[0] if ready else None

    assert wait_for(lambda: prepared() is not None, 20.0)
    terrain = prepared()
    _plan_goal(client, 0.9)
    assert planner._last_plan is not None
    used = [t for t in planner._terrains._items._items.values() if np.isclose(np.nanmax(t.raw), 0.45)]
    assert used == [terrain]  # the goal found the prepared terrain, made no other
