"""Bad input through every door of the planner node, and failing solves. The planner node runs
on a single-threaded executor, as in its main()."""
import time

import numpy as np
import pytest
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from sensor_msgs.msg import PointCloud2, PointField

from hopper_planner.ros import conversions as conv
from hopper_planner.ros.planner_node import PlannerNode
from hopper_planner.ros.simulator_node import SimulatorNode
from ros_helpers import Client, flat_grid, ros_context, spinning, wait_for

DOMAIN = 63
TIMEOUT = 90.0
GOOD_HEIGHT = 0.0  # the last good map; the refused ones sit at 0.5 m


@pytest.fixture(scope="module")
def system():
    with ros_context(DOMAIN) as context:
        planner = PlannerNode(context=context)
        simulator = SimulatorNode(context=context)
        client = Client(context)
        with spinning(context, [planner], threads=1), spinning(context, [simulator, client]):
            client.send_map(flat_grid(height=GOOD_HEIGHT))
            assert wait_for(lambda: planner._grid is not None, 10.0)
            client.send_goal(0.0, 0.9, 0.0)  # warm-up: compiles the NLP for this map
            assert wait_for(lambda: any(s["state"] == "succeeded" for s in client.states()), TIMEOUT)
            assert wait_for(lambda: client.count("verdict") >= 1, TIMEOUT)
            yield planner, client
        for node in (planner, simulator, client):
            node.destroy_node()


def _cloud(height, width, fields="xyz", data=b"", frame="map"):
    return PointCloud2(header=conv.Header(frame_id=frame), height=height, width=width,
                       fields=[PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                               for i, n in enumerate(fields)],
                       point_step=4 * len(fields), row_step=4 * len(fields) * width, data=data)


def _nan_grid(fraction):
    grid = flat_grid(height=0.5)
    mask = np.random.default_rng(0).random(grid.heights.shape) < fraction
    grid.heights[mask] = np.nan
    return grid


def _odometry(client, x=np.nan, frame="map", q=Quaternion(w=1.0)):
    msg = Odometry(header=client.header(frame), child_frame_id="base_link")
    msg.pose.pose.position.x = x
    msg.pose.pose.orientation = q
    return msg


BAD_INPUTS = {
    "empty map": (lambda c: c.map_pub.publish(_cloud(0, 0)), "height map refused: height map is empty"),
    "unorganised map": (lambda c: c.map_pub.publish(_cloud(1, 64, data=bytes(768))), "not organised"),
    "map without z": (lambda c: c.map_pub.publish(_cloud(8, 8, "xy", bytes(512))), "no 'z' field"),
    "all-NaN map": (lambda c: c.send_map(_nan_grid(1.0)), "no known cell"),
    "mostly unknown map": (lambda c: c.send_map(_nan_grid(0.8)), "unknown, more than 50%"),
    "oversized map": (lambda c: c.send_map(conv.HeightGrid(np.zeros((1001, 1000)), 0.01, (-5.0, -5.0))),
                      "more than the limit"),
    "map in another frame": (lambda c: c.send_map(flat_grid(height=0.5), frame="odom"),
                             "height map is in frame 'odom'"),
    "goal in another frame": (lambda c: c.send_goal(0.0, 0.9, frame="base_link"),
                              "goal is in frame 'base_link'"),
    "NaN goal": (lambda c: c.send_goal(np.nan, 0.9), "goal position contains NaN"),
    "non-unit goal quaternion": (lambda c: c.send_goal(0.0, 0.9, q=(2.0, 0.0, 0.0, 0.0)),
                                 "not a unit quaternion"),
    "goal off the map": (lambda c: c.send_goal(0.0, 25.0), "goal.com: (0.000, 25.000) is off the height map"),
    "unreachable goal": (lambda c: c.send_goal(0.0, 1.2, 6.0), "goal.com: the nearest terrain is"),
    "NaN odometry": (lambda c: c.odom_pub.publish(_odometry(c)), "odometry refused: odometry position contains NaN"),
    "odometry in another frame": (lambda c: c.odom_pub.publish(_odometry(c, x=0.0, frame="world")),
                                  "odometry is in frame 'world', but the planner accepts 'map' "
                                  "or 'odom'"),
}


@pytest.mark.parametrize("name", list(BAD_INPUTS))
def test_bad_input_gets_a_failed_status_saying_why(system, name):
    _, client = system
    send, reason = BAD_INPUTS[name]
    start, plans = len(client.states()), client.count("plan")
    send(client)
    assert wait_for(lambda: any(s["state"] == "failed" for s in client.states()[start:]), 30.0), name
    failed = [s for s in client.states()[start:] if s["state"] == "failed"]
    messages = [m.status[0].message for m in client.got["status"][start:]]
    assert any(reason in m for m in messages), (name, messages)
    assert len(failed) == 1 and client.count("plan") == plans  # nothing published for it


def test_after_bad_input_the_last_good_inputs_still_plan(system):
    planner, client = system
    start, plans = len(client.states()), client.count("plan")
    client.send_goal(0.0, 0.5, 0.0)
    assert wait_for(lambda: any(s["state"] in ("succeeded", "failed") for s in client.states()[start:]),
                    TIMEOUT)
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]
    assert wait_for(lambda: client.count("plan") == plans + 1, 10.0)
    end = client.last("plan").points[-1].transforms[0].translation
    # the plateau of the last good map, not any refused one; the start from parameters
    assert end.z == pytest.approx(GOOD_HEIGHT + 1.1, abs=1e-6)
    assert planner._start is None


def test_partly_unknown_map_is_filled_and_planned(system):
    planner, client = system
    grid = flat_grid(height=GOOD_HEIGHT)
    grid.heights[np.random.default_rng(1).random(grid.heights.shape) < 0.1] = np.nan
    stamp = planner._grid_stamp
    client.send_map(grid)
    assert wait_for(lambda: planner._grid_stamp != stamp, 10.0)
    start = len(client.states())
    client.send_goal(0.0, 0.9, 0.0)
    assert wait_for(lambda: any(s["state"] in ("succeeded", "failed") for s in client.states()[start:]),
                    TIMEOUT)
    assert client.states()[-1]["state"] == "succeeded", client.states()[-1]


@pytest.mark.parametrize("parameter, value, ipopt", [
    ("solver.max_iterations", 3, "Maximum_Iterations_Exceeded"),
    ("solver.max_wall_time", 0.02, "Maximum_WallTime_Exceeded"),
    ("robot.force_gain_max", 0.1, "Infeasible_Problem_Detected"),  # cannot carry its weight
])
def test_failing_solve_reports_ipopt_status_and_publishes_nothing(system, parameter, value, ipopt):
    """With a fixed schedule (3 steps x 10) the one solve's IPOPT status is reported."""
    planner, client = system
    old = planner.get_parameter(parameter).value
    fixed = [Parameter("schedule.steps", value=3), Parameter("schedule.knots_per_phase", value=10)]
    assert all(r.successful for r in planner.set_parameters(fixed))
    assert planner.set_parameters([Parameter(parameter, value=value)])[0].successful
    try:
        start, plans = len(client.states()), client.count("plan")
        last_stamp = conv.stamp_key(client.last("plan").header.stamp)
        client.send_goal(0.0, 0.9, 0.0)
        assert wait_for(lambda: any(s["state"] in ("succeeded", "failed")
                                    for s in client.states()[start:]), TIMEOUT)
        final = client.states()[-1]
        assert final["state"] == "failed" and final["ipopt_status"] == ipopt, final
        assert float(final["max_violation"]) > 5e-5
        message = client.got["status"][-1].status[0].message
        assert ipopt in message and "largest remaining violation" in message
        time.sleep(0.3)
        assert client.count("plan") == plans  # no plan, and the old one is not re-sent as new
        assert conv.stamp_key(client.last("plan").header.stamp) == last_stamp
    finally:
        planner.set_parameters([Parameter(parameter, value=old),
                                Parameter("schedule.steps", value="auto"),
                                Parameter("schedule.knots_per_phase", value="auto")])


def test_an_automatic_schedule_that_fails_says_what_it_tried(system):
    planner, client = system
    assert planner.set_parameters([Parameter("robot.force_gain_max", value=0.1)])[0].successful
    try:
        start = len(client.states())
        client.send_goal(0.0, 0.9, 0.0)
        assert wait_for(lambda: any(s["state"] in ("succeeded", "failed")
                                    for s in client.states()[start:]), TIMEOUT)
        final = client.states()[-1]
        assert final["state"] == "failed" and final["schedule"] == "automatic", final
        assert final["schedule_tries"].count("failed") + final["schedule_tries"].count(
            "not tried") >= 2, final["schedule_tries"]
        assert "tried:" in client.got["status"][-1].status[0].message
    finally:
        planner.set_parameters([Parameter("robot.force_gain_max", value=2.5)])
