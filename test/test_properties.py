"""Property-based tests (hypothesis) of the task-file parser and the message conversions:
random valid inputs round-trip; random invalid inputs give the documented error (TaskError or
MessageError), never an unexpected exception."""
import copy
import dataclasses
import math

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from hopper_planner import quaternion as Q
from hopper_planner import resources
from hopper_planner.errors import TaskError
from hopper_planner.plan import Plan, SolverStats
from hopper_planner.ros import conversions as conv
from hopper_planner.schema import to_dict
from hopper_planner.task import TaskFile, task_from_dict

SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
HEADER = Header(stamp=Time(sec=5, nanosec=7), frame_id="map")
BASE = resources.load_yaml(resources.task_path("obstacle"))

finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=1e-2, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def valid_tasks(draw):
    """Task dictionaries a person could write, all of them valid."""
    a, b = draw(positive), draw(positive)
    c = draw(st.floats(min_value=abs(a - b) + 1e-3, max_value=a + b))
    height = draw(st.floats(min_value=0.3, max_value=2.0))
    box_z = draw(st.floats(min_value=0.05, max_value=0.4))
    body_z = draw(st.floats(min_value=0.1, max_value=2 * (height - box_z / 2) - 0.05))
    data = copy.deepcopy(BASE)
    data["robot"] = {
        "mass": draw(positive), "inertia": [a, b, c],
        "friction_coefficient": draw(st.floats(min_value=0.05, max_value=2.0)),
        "nominal_height": height,
        "kinematic_box_size": [draw(st.floats(0.05, 1.0)), draw(st.floats(0.05, 1.0)), box_z],
        "body_size": [draw(st.floats(0.05, 1.0)), draw(st.floats(0.05, 1.0)), body_z],
    }
    data["schedule"] = {"steps": draw(st.integers(1, 6)), "knots_per_phase": draw(st.integers(2, 30)),
                        "dt_min": 0.02, "dt_max": draw(st.floats(0.02, 0.2))}
    ground = draw(st.floats(-5.0, 5.0))
    data["terrain"] = {"ground_height": ground, "features": []}
    x, y = draw(finite), draw(finite)
    data["initial"]["com"] = [x, y, ground + height]
    data["goal"] = {"com": [x + draw(st.floats(-0.5, 0.5)), y + draw(st.floats(-0.5, 0.5)),
                            ground + height]}
    angle = draw(st.floats(-math.pi, math.pi))
    data["initial"]["orientation"] = Q.from_axis_angle([0.0, 0.0, 1.0], angle).tolist()
    return data


@SETTINGS
@given(valid_tasks())
def test_valid_task_files_round_trip(data):
    task = task_from_dict(data)
    again = {name: to_dict(getattr(task, name)) for name in
             ("robot", "initial", "goal", "schedule", "constraints", "cost", "solver",
              "formulation", "guess", "validation")}
    again["terrain"] = data["terrain"]
    task2 = task_from_dict(again)
    for name in again:
        if name != "terrain":
            assert getattr(task2, name) == getattr(task, name), name


junk = st.one_of(st.none(), st.booleans(), st.text(max_size=5),
                 st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                 st.lists(st.floats(allow_nan=True), max_size=5),
                 st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


def _paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


ALL_PATHS = list(_paths(BASE))
KNOWN = {f.name for f in dataclasses.fields(TaskFile)}


@SETTINGS
@given(st.sampled_from(ALL_PATHS), junk)
def test_invalid_values_give_task_errors_only(path, value):
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    try:
        task_from_dict(data)
    except TaskError as error:
        assert str(error)  # a message, naming the key where there is one
    # anything else propagates and fails the test


@SETTINGS
@given(st.text(min_size=1, max_size=8).filter(lambda k: k not in KNOWN), junk)
def test_unknown_top_level_keys_are_named(key, value):
    data = dict(copy.deepcopy(BASE), **{key: value})
    try:
        task_from_dict(data)
    except TaskError as error:
        assert error.key == key and "unknown key" in error.reason
    else:
        raise AssertionError("unknown key accepted")


@st.composite
def grids(draw):
    rows, cols = draw(st.integers(2, 25)), draw(st.integers(2, 25))
    res = draw(st.floats(0.01, 0.5))
    heights = np.array(draw(st.lists(st.floats(-10, 10), min_size=rows * cols,
                                     max_size=rows * cols))).reshape(rows, cols)
    unknown = np.array(draw(st.lists(st.booleans(), min_size=rows * cols,
                                     max_size=rows * cols))).reshape(rows, cols)
    unknown[draw(st.integers(0, rows - 1)), draw(st.integers(0, cols - 1))] = False
    heights[unknown] = np.nan
    origin = (draw(st.floats(-100, 100)), draw(st.floats(-100, 100)))
    return conv.HeightGrid(heights, res, origin)


@SETTINGS
@given(grids())
def test_height_grids_round_trip_through_pointcloud2(grid):
    back = conv.pointcloud_to_grid(conv.grid_to_pointcloud(grid, HEADER), 10_000)
    assert back.heights.shape == grid.heights.shape
    assert np.allclose(back.heights, grid.heights.astype(np.float32), equal_nan=True)
    assert math.isclose(back.resolution, grid.resolution, rel_tol=1e-4, abs_tol=1e-5)
    assert np.allclose(back.origin, grid.origin, atol=2e-5 * (1 + np.abs(grid.origin).max()))


@SETTINGS
@given(height=st.integers(0, 12), width=st.integers(0, 12), point_step=st.integers(0, 24),
       extra=st.integers(-8, 8), names=st.lists(st.sampled_from("xyzq"), max_size=4),
       offsets=st.lists(st.integers(0, 30), max_size=4),
       datatype=st.sampled_from([1, 2, 7, 8]), data=st.binary(max_size=3000),
       bigendian=st.booleans())
def test_random_clouds_never_raise_unexpected_errors(height, width, point_step, extra, names,
                                                     offsets, datatype, data, bigendian):
    fields = [PointField(name=n, offset=offsets[i] if i < len(offsets) else 4 * i,
                         datatype=datatype, count=1) for i, n in enumerate(names)]
    msg = PointCloud2(header=HEADER, height=height, width=width, fields=fields,
                      point_step=point_step, row_step=max(0, point_step * width + extra),
                      data=data, is_bigendian=bigendian)
    try:
        grid = conv.pointcloud_to_grid(msg, 10_000)
    except conv.MessageError:
        return
    assert grid.heights.shape == (height, width) and grid.resolution > 0


@st.composite
def plans(draw):
    n = draw(st.integers(2, 20))
    dt = np.array(draw(st.lists(st.floats(0.01, 0.2), min_size=n - 1, max_size=n - 1)))
    t = np.concatenate([[0.0], np.cumsum(dt)])
    arr = lambda d: np.array(draw(st.lists(st.floats(-5, 5), min_size=n * d, max_size=n * d))).reshape(n, d)  # noqa: E731
    quat = arr(4) + np.array([6.0, 0, 0, 0])  # away from zero norm
    foot = arr(3)
    contact = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    return Plan("random", t, arr(3), Q.normalize(quat), arr(3), foot, arr(3), contact,
                SolverStats(True, "x", 0, 0.0, 0.0, 0.0), velocity=arr(3))


@SETTINGS
@given(plans())
def test_plans_round_trip_through_trajectory_messages(plan):
    back = conv.plan_from_messages(conv.plan_to_trajectory(plan, HEADER),
                                   conv.forces_to_trajectory(plan, HEADER), 1e-9)
    assert np.allclose(back.t, plan.t, atol=2e-9)
    for name in ("com", "foot", "force", "velocity", "omega_body"):
        assert np.allclose(getattr(back, name), getattr(plan, name), atol=1e-9), name
    assert np.allclose(back.quat_wxyz, plan.quat_wxyz, atol=1e-12)


anything = st.floats(allow_nan=True, allow_infinity=True)


@SETTINGS
@given(st.tuples(anything, anything, anything), st.tuples(anything, anything, anything, anything))
def test_random_goals_are_accepted_only_when_finite_and_unit(position, q):
    msg = PoseStamped(header=HEADER, pose=Pose(position=Point(x=position[0], y=position[1], z=position[2]),
                                               orientation=Quaternion(w=q[0], x=q[1], y=q[2], z=q[3])))
    try:
        goal, orientation = conv.goal_from_pose(msg, 0.01)
    except conv.MessageError:
        return
    assert np.all(np.isfinite(goal)) and abs(np.linalg.norm(orientation) - 1.0) < 1e-12
