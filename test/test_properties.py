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

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
HEADER = Header(stamp=Time(sec=5, nanosec=7), frame_id="map")
BASE = resources.load_yaml(resources.task_path("obstacle"))

finite = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=1e-2, max_value=1e3, allow_nan=False, allow_infinity=False)


@st.composite
def valid_tasks(draw):
    """Task dictionaries a person could write, all of them valid (inside config/limits.yaml)."""
    a, b = draw(positive), draw(positive)
    c = draw(st.floats(min_value=abs(a - b) + 1e-3, max_value=min(a + b, 1e3)))
    height = draw(st.floats(min_value=0.3, max_value=2.0))
    box_z = draw(st.floats(min_value=0.05, max_value=0.4))
    body_z = draw(st.floats(min_value=0.1, max_value=2 * (height - box_z / 2) - 0.05))
    data = copy.deepcopy(BASE)
    data["robot"] = {
        "mass": draw(st.floats(min_value=0.5, max_value=1e3)), "inertia": [a, b, c],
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


def _lookup(task, path):
    """The parsed value at a task-file path (None when the path is a whole section)."""
    from hopper_planner.schema import to_dict
    node = {name: to_dict(getattr(task, name)) for name in KNOWN if name != "terrain"}
    node["terrain"] = BASE["terrain"]
    for key in path:
        node = node[key]
    return node


def test_invalid_values_give_task_errors_only():
    """Junk at every key: refused with a TaskError naming that key (or a parent), or accepted
    only when it is a legitimate value, which then appears in the parsed task unchanged."""
    counts = {"refused": 0, "accepted": 0}

    @SETTINGS
    @given(st.sampled_from(ALL_PATHS), junk)
    def check(path, value):
        data = copy.deepcopy(BASE)
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        try:
            task = task_from_dict(data)
        except TaskError as error:
            counts["refused"] += 1
            # the message names a key of the file: this one, or the one a cross-check is about
            assert str(error) and (not error.key or error.key.split(".")[0].split("[")[0]
                                   in KNOWN | {"(top level)"}), error
            return
        counts["accepted"] += 1
        if path[0] in ("terrain", "name"):
            return  # the terrain section is parsed into a Terrain object, the name is free text
        if value is None and isinstance(_lookup(task, path), (dict, type(None))):
            return  # an empty section keeps the defaults; an optional key stays unset
        parsed = _lookup(task, path)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            assert isinstance(parsed, (int, float)) and parsed == value, (path, value, parsed)
        elif isinstance(value, list):
            assert list(parsed) == value, (path, value, parsed)
        else:
            assert parsed == value, (path, value, parsed)

    check()
    assert counts["refused"] >= 0.5 * sum(counts.values()), counts
    assert counts["accepted"] >= 1, counts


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


CORRUPTIONS = ("none", "truncate", "point_step", "missing_field", "datatype", "nan_xy",
               "irregular", "flat", "unorganised")


@st.composite
def clouds(draw):
    """An organised height-map cloud laid out in any legal way (field order, padding, float64,
    big-endian, rows top-down, columns right-left), then with one corruption (or none)."""
    grid = draw(grids())
    rows, cols = grid.heights.shape
    dtype = draw(st.sampled_from([np.float32, np.float64]))
    big = draw(st.booleans())
    order = draw(st.permutations(["x", "y", "z"]))
    pad = draw(st.integers(0, 8))
    size = np.dtype(dtype).itemsize
    xs = grid.origin[0] + np.arange(cols) * grid.resolution
    ys = grid.origin[1] + np.arange(rows) * grid.resolution
    gx, gy = np.meshgrid(xs, ys)
    values = {"x": gx, "y": gy, "z": grid.heights}
    if draw(st.booleans()):
        values = {k: v[::-1] for k, v in values.items()}
    if draw(st.booleans()):
        values = {k: v[:, ::-1] for k, v in values.items()}
    step = 3 * size + pad
    layout = np.dtype({"names": order, "formats": [np.dtype(dtype).newbyteorder(">" if big else "<")] * 3,
                       "offsets": [i * size for i in range(3)], "itemsize": step})
    cells = np.zeros((rows, cols), dtype=layout)
    for name in order:
        cells[name] = values[name]
    fields = [PointField(name=n, offset=i * size, count=1,
                         datatype=PointField.FLOAT32 if dtype == np.float32 else PointField.FLOAT64)
              for i, n in enumerate(order)]
    msg = PointCloud2(header=HEADER, height=rows, width=cols, fields=fields, point_step=step,
                      row_step=step * cols, data=cells.tobytes(), is_bigendian=big)
    kind = draw(st.sampled_from(CORRUPTIONS))
    if kind == "truncate":
        msg.data = bytes(msg.data)[:draw(st.integers(0, max(0, len(msg.data) - 1)))]
    elif kind == "point_step":
        msg.point_step = draw(st.integers(0, 3 * size - 1))
    elif kind == "missing_field":
        gone = draw(st.sampled_from(["x", "y", "z"]))
        msg.fields = [f for f in msg.fields if f.name != gone]
    elif kind == "datatype":
        msg.fields[0].datatype = draw(st.sampled_from([1, 2, 3, 4, 5, 6]))
    elif kind == "nan_xy":
        cells["x"] = np.nan
        msg.data = cells.tobytes()
    elif kind == "irregular":
        cells["x"][rows // 2, cols // 2] += 0.4 * grid.resolution
        msg.data = cells.tobytes()
    elif kind == "flat":
        msg.height, msg.width = 1, rows * cols
    elif kind == "unorganised":
        msg.height, msg.width = 0, 0
    return grid, msg, kind


def test_clouds_parse_exactly_when_valid_and_never_raise_unexpected_errors():
    counts = {kind: [0, 0] for kind in CORRUPTIONS}  # [parsed, refused]

    @SETTINGS
    @given(clouds())
    def check(case):  # (the failing example's repr is the whole cloud; read `kind` in it)
        grid, msg, kind = case
        try:
            back = conv.pointcloud_to_grid(msg, 10_000)
        except conv.MessageError as error:
            assert str(error)
            counts[kind][1] += 1
            assert kind != "none", f"a valid cloud was refused: {error}"
            return
        counts[kind][0] += 1
        assert kind in ("none", "truncate", "irregular"), f"{kind} cloud accepted"
        if kind == "none":
            expected = grid.heights.astype(msg.fields[0].datatype == PointField.FLOAT32
                                           and np.float32 or np.float64)
            assert np.allclose(back.heights, expected, equal_nan=True, atol=1e-6)
            assert math.isclose(back.resolution, grid.resolution, rel_tol=1e-4, abs_tol=1e-5)

    check()
    assert counts["none"][0] >= 10 and counts["none"][1] == 0, counts
    refused = sum(v[1] for k, v in counts.items() if k != "none")
    assert refused >= 40, counts


@SETTINGS
@given(height=st.integers(0, 12), width=st.integers(0, 12), point_step=st.integers(0, 24),
       extra=st.integers(-8, 8), names=st.lists(st.sampled_from("xyzq"), max_size=4),
       offsets=st.lists(st.integers(0, 30), max_size=4),
       datatype=st.sampled_from([1, 2, 7, 8]), data=st.binary(max_size=3000),
       bigendian=st.booleans())
def test_random_bytes_as_clouds_never_raise_unexpected_errors(height, width, point_step, extra,
                                                              names, offsets, datatype, data,
                                                              bigendian):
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


@st.composite
def goal_poses(draw):
    """Half of them valid (finite position, unit quaternion within 1e-3), half anything."""
    if draw(st.booleans()):
        position = tuple(draw(st.floats(-1e4, 1e4)) for _ in range(3))
        q = np.array([draw(st.floats(-1, 1)) for _ in range(4)]) + np.array([2.0, 0, 0, 0])
        q = q / np.linalg.norm(q) * (1.0 + draw(st.floats(-1e-3, 1e-3)))
        return position, tuple(float(v) for v in q), True
    position = (draw(anything), draw(anything), draw(anything))
    return position, (draw(anything), draw(anything), draw(anything), draw(anything)), False


def test_random_goals_are_accepted_only_when_finite_and_unit():
    counts = {"accepted": 0, "refused": 0}

    @SETTINGS
    @given(goal_poses())
    def check(case):
        position, q, valid = case
        msg = PoseStamped(header=HEADER, pose=Pose(
            position=Point(x=position[0], y=position[1], z=position[2]),
            orientation=Quaternion(w=q[0], x=q[1], y=q[2], z=q[3])))
        finite = np.all(np.isfinite(position)) and np.all(np.isfinite(q))
        with np.errstate(over="ignore"):
            unit = finite and abs(np.linalg.norm(q) - 1.0) <= 0.01
        try:
            goal, orientation = conv.goal_from_pose(msg, 0.01)
        except conv.MessageError as error:
            counts["refused"] += 1
            assert not (finite and unit) and not valid, error
            return
        counts["accepted"] += 1
        assert finite and unit
        assert np.array_equal(goal, np.asarray(position, float))
        assert abs(np.linalg.norm(orientation) - 1.0) < 1e-12
        assert np.allclose(orientation, np.asarray(q) / np.linalg.norm(q), atol=1e-12)

    check()
    assert counts["accepted"] >= 30 and counts["refused"] >= 30, counts
