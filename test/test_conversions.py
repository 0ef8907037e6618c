"""Message conversions round-trip and refuse bad messages with a reason (no executor needed)."""
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Quaternion
from nav_msgs.msg import Odometry
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from hopper_planner import quaternion as Q
from hopper_planner.ros import conversions as conv
import independent as ind

HEADER = Header(stamp=Time(sec=12, nanosec=345), frame_id="map")


def test_height_grid_round_trips_through_pointcloud2_with_unknown_cells():
    heights = np.random.default_rng(0).normal(size=(7, 9))
    heights[2, 3] = np.nan
    grid = conv.HeightGrid(heights, 0.05, (-1.0, 2.0))
    msg = conv.grid_to_pointcloud(grid, HEADER)
    assert (msg.height, msg.width, msg.is_dense) == (7, 9, False)
    back = conv.pointcloud_to_grid(msg, 10_000)
    assert back.resolution == pytest.approx(0.05)
    assert np.allclose(back.origin, (-1.0, 2.0), atol=1e-6)
    assert np.allclose(back.heights, heights.astype(np.float32), equal_nan=True)


def test_rows_ordered_top_down_are_accepted():
    grid = conv.HeightGrid(np.arange(20.0).reshape(4, 5), 0.1, (0.0, 0.0))
    msg = conv.grid_to_pointcloud(grid, HEADER)
    cells = np.frombuffer(bytes(msg.data), np.float32).reshape(4, 5, 3)[::-1].copy()
    msg.data = cells.tobytes()
    back = conv.pointcloud_to_grid(msg, 1000)
    assert np.allclose(back.heights, grid.heights)


def test_columns_ordered_right_to_left_are_accepted():
    grid = conv.HeightGrid(np.arange(20.0).reshape(4, 5), 0.1, (0.3, -0.2))
    msg = conv.grid_to_pointcloud(grid, HEADER)
    cells = np.frombuffer(bytes(msg.data), np.float32).reshape(4, 5, 3)[:, ::-1].copy()
    msg.data = cells.tobytes()
    back = conv.pointcloud_to_grid(msg, 1000)
    assert np.allclose(back.heights, grid.heights)
    assert np.allclose(back.origin, (0.3, -0.2), atol=1e-6)


def test_float64_fields_are_read_at_full_precision():
    """x, y, z as float64 (8 bytes each, point_step 24): heights keep digits float32 loses."""
    heights = np.full((4, 6), 1.0) + 1e-9 * np.arange(24).reshape(4, 6)
    xs, ys = 0.05 * np.arange(6) + 100.0, 0.05 * np.arange(4) - 3.0
    gx, gy = np.meshgrid(xs, ys)
    data = np.stack([gx, gy, heights], axis=-1).astype("<f8").tobytes()
    msg = PointCloud2(header=HEADER, height=4, width=6, point_step=24, row_step=24 * 6,
                      fields=[PointField(name=n, offset=8 * i, datatype=PointField.FLOAT64, count=1)
                              for i, n in enumerate("xyz")], data=data)
    back = conv.pointcloud_to_grid(msg, 1000)
    assert np.array_equal(back.heights, heights)
    assert back.resolution == pytest.approx(0.05, rel=1e-9)
    assert np.allclose(back.origin, (100.0, -3.0), atol=1e-9)


def _cloud(height, width, fields="xyz", data=b""):
    return PointCloud2(header=HEADER, height=height, width=width,
                       fields=[PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                               for i, n in enumerate(fields)],
                       point_step=4 * len(fields), row_step=4 * len(fields) * width, data=data)


@pytest.mark.parametrize("msg, reason", [
    (_cloud(0, 0), "empty"),
    (_cloud(1, 50, data=bytes(600)), "not organised"),
    (_cloud(5, 5, fields="xy", data=bytes(200)), "no 'z' field"),
    (_cloud(5, 5, data=bytes(30)), "shorter"),
    (_cloud(2000, 2000, data=b"\0"), "limit"),
])
def test_bad_clouds_are_refused_with_a_reason(msg, reason):
    with pytest.raises(conv.MessageError, match=reason):
        conv.pointcloud_to_grid(msg, 1_000_000)


def test_all_nan_and_irregular_clouds_are_refused():
    nan = conv.grid_to_pointcloud(conv.HeightGrid(np.full((5, 5), np.nan), 0.1, (0, 0)), HEADER)
    with pytest.raises(conv.MessageError, match="no known cell"):
        conv.pointcloud_to_grid(nan, 1000)
    msg = conv.grid_to_pointcloud(conv.HeightGrid(np.zeros((5, 5)), 0.1, (0, 0)), HEADER)
    cells = np.frombuffer(bytes(msg.data), np.float32).reshape(5, 5, 3).copy()
    cells[2, 2, 0] += 0.04
    msg.data = cells.tobytes()
    with pytest.raises(conv.MessageError, match="off a regular grid"):
        conv.pointcloud_to_grid(msg, 1000)


def test_plan_round_trips_through_trajectory_messages(solved):
    task, plan = solved["obstacle"]
    traj = conv.plan_to_trajectory(plan, HEADER)
    forces = conv.forces_to_trajectory(plan, HEADER)
    assert traj.joint_names == ["com", "foot"] and forces.joint_names == ["foot_fx", "foot_fy", "foot_fz"]
    back = conv.plan_from_messages(traj, forces, contact_speed=1e-6)
    assert np.allclose(back.t, plan.t, atol=1e-9)
    for name in ("com", "foot", "force", "velocity"):
        assert np.allclose(getattr(back, name), getattr(plan, name), atol=1e-9), name
    assert np.allclose(back.quat_wxyz, Q.normalize(plan.quat_wxyz), atol=1e-12)
    assert np.allclose(back.omega_body, plan.omega_body, atol=1e-9)
    assert np.array_equal(back.contact, plan.contact)


def _message_arrays(traj):
    """Times, CoM positions, quaternions [w, x, y, z], linear and angular twists of the com
    joint, and foot positions and twists, read straight off the message fields."""
    def vec(v):
        return [v.x, v.y, v.z]
    pts = traj.points
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in pts])
    c = np.array([vec(p.transforms[0].translation) for p in pts])
    r = [p.transforms[0].rotation for p in pts]
    q = np.array([[x.w, x.x, x.y, x.z] for x in r])
    v = np.array([vec(p.velocities[0].linear) for p in pts])
    w = np.array([vec(p.velocities[0].angular) for p in pts])
    foot = np.array([vec(p.transforms[1].translation) for p in pts])
    foot_v = np.array([vec(p.velocities[1].linear) for p in pts])
    return t, c, q, v, w, foot, foot_v


def test_published_twists_are_world_frame_velocities(solved):
    """Independent of the conversion code: the angular twist of ``com`` matches the world-frame
    rate of the published orientations (central differences of log(q_{k+1} q_k⁻¹) / h) in
    flight, where a body-frame twist would be off by ~1 rad/s during the somersault; the
    linear twist matches central differences of the CoM; the foot twist is the foot's
    displacement over the interval that starts at the knot."""
    task, plan = solved["somersault"]
    t, c, q, v, w, foot, foot_v = _message_arrays(conv.plan_to_trajectory(plan, HEADER))
    rates = np.array([ind.rotation_vector(ind.qmul(q[k + 1], ind.qconj(q[k]))) / (t[k + 1] - t[k])
                      for k in range(t.size - 1)])
    central = (rates[:-1] + rates[1:]) / 2
    flight = ~plan.contact[1:-1]
    world_error = np.linalg.norm(w[1:-1] - central, axis=1)[flight]
    body = np.array([ind.rotmat(q[k]).T @ w[k] for k in range(t.size)])[1:-1]
    body_error = np.linalg.norm(body - central, axis=1)[flight]
    assert body_error.max() > 0.5  # the check can tell the two frames apart here
    assert world_error.max() < 0.5, world_error.max()
    v_central = (c[2:] - c[:-2]) / (t[2:] - t[:-2])[:, None]
    assert np.linalg.norm(v[1:-1] - v_central, axis=1)[flight].max() < 0.2
    assert np.allclose(foot_v[:-1], np.diff(foot, axis=0) / np.diff(t)[:, None], atol=1e-9)
    assert np.allclose(foot_v[-1], 0.0)


def test_paths_are_stamped_with_time_from_start(solved):
    _, plan = solved["gap"]
    path = conv.path_message(plan.com, plan.quat_wxyz, plan.t, HEADER)
    stamps = [p.header.stamp.sec + p.header.stamp.nanosec * 1e-9 for p in path.poses]
    assert np.allclose(np.array(stamps) - stamps[0], plan.t, atol=1e-8)
    assert all(p.header.frame_id == "map" for p in path.poses)


def test_odometry_twist_is_read_in_the_body_frame():
    q = Q.from_axis_angle([0, 0, 1], np.pi / 2)
    msg = Odometry(header=HEADER)
    msg.pose.pose.orientation = conv.ros_quaternion(q)
    msg.twist.twist.linear.x = 1.0  # forward in the body = +y in the world after a 90° yaw
    msg.twist.twist.angular.z = 0.5
    start = conv.start_from_odometry(msg, 0.01)
    assert np.allclose(start.velocity, [0.0, 1.0, 0.0])
    assert np.allclose(start.angular_velocity, [0.0, 0.0, 0.5])


def test_odometry_along_a_plan_is_the_plan_s_state_at_that_knot(solved):
    """conv.odometry_along (what a robot's odometry would report on the plan): read back by
    start_from_odometry, the knot nearest the time asked for gives the Plan's own CoM,
    world velocity, orientation and body rate there (the somersault in flight, where body and
    world rates differ), stamped the plan's stamp plus that knot's time."""
    _, plan = solved["somersault"]
    traj = conv.plan_to_trajectory(plan, HEADER)
    along = 0.5 * plan.t[-1]
    k = int(np.argmin(np.abs(plan.t - along)))
    odom = conv.odometry_along(traj, along, "base_link")
    start = conv.start_from_odometry(odom, 1e-6)
    assert np.allclose(start.com, plan.com[k], atol=1e-9)
    assert np.allclose(start.velocity, plan.velocity[k], atol=1e-9)
    assert Q.angle_between(start.orientation, plan.quat_wxyz[k]) < 1e-9
    assert np.allclose(start.angular_velocity, plan.omega_body[k], atol=1e-9)
    assert np.linalg.norm(plan.omega_body[k] - Q.rotate(plan.quat_wxyz[k], plan.omega_body[k])) > 0.1
    stamp = conv.key_ns(conv.stamp_key(odom.header.stamp)) - conv.key_ns(conv.stamp_key(HEADER.stamp))
    assert abs(stamp * 1e-9 - plan.t[k]) < 1e-8
    assert odom.header.frame_id == "map" and odom.child_frame_id == "base_link"


@pytest.mark.parametrize("q, reason", [
    (Quaternion(x=0.0, y=0.0, z=0.0, w=2.0), "not a unit quaternion"),
    (Quaternion(x=float("nan"), y=0.0, z=0.0, w=1.0), "NaN"),
])
def test_bad_quaternions_are_refused(q, reason):
    with pytest.raises(conv.MessageError, match=reason):
        conv.quaternion_wxyz(q, "goal orientation", 0.01)


def test_duration_and_stamp_arithmetic():
    d = conv.duration(2.999999999)
    assert conv.seconds(d) == pytest.approx(2.999999999, abs=1e-9)
    s = conv.stamp_plus(Time(sec=1, nanosec=900_000_000), 0.2)
    assert (s.sec, s.nanosec) == (2, 100_000_000)
