"""Conversions between ROS messages and the core's plain types. No node logic here.

Frames and units: every pose, point and force is in the planning frame (``frame_id``, z up),
metres, newtons, seconds. See msg_docs/ for the topic-level contract.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import (Point, Pose, PoseStamped, Quaternion, Transform, Twist, Vector3)
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory,
                                 MultiDOFJointTrajectoryPoint)
from visualization_msgs.msg import Marker, MarkerArray

from hopper_planner.terrain.height_map import HeightGrid  # noqa: F401  (the core's grid)
from hopper_planner import dense
from hopper_planner import quaternion as Q
from hopper_planner.model import RobotModel
from hopper_planner.plan import Plan, SolverStats

PLAN_JOINTS = ("com", "foot")
FORCE_JOINTS = ("foot_fx", "foot_fy", "foot_fz")
_FLOAT_TYPES = {PointField.FLOAT32: np.float32, PointField.FLOAT64: np.float64}
_GRID_TOLERANCE = 0.1  # of a cell: how far a point may sit from its regular-grid place


class MessageError(ValueError):
    """A message cannot be used; the text says why (it goes into a status message)."""


# -- time -----------------------------------------------------------------------------------

def duration(seconds: float) -> Duration:
    whole = int(np.floor(seconds))
    return Duration(sec=whole, nanosec=int(round((seconds - whole) * 1e9)) % 1_000_000_000)


def seconds(d: Duration) -> float:
    return float(d.sec) + float(d.nanosec) * 1e-9


def stamp_plus(stamp: Time, dt: float) -> Time:
    total = stamp.sec + stamp.nanosec * 1e-9 + dt
    whole = int(np.floor(total))
    return Time(sec=whole, nanosec=int(round((total - whole) * 1e9)) % 1_000_000_000)


def stamp_key(stamp: Time) -> tuple[int, int]:
    return (int(stamp.sec), int(stamp.nanosec))


def key_ns(key: tuple[int, int]) -> int:
    """A stamp key (sec, nanosec) in nanoseconds."""
    return key[0] * 1_000_000_000 + key[1]


# -- height map <-> PointCloud2 ---------------------------------------------------------------

def grid_to_pointcloud(grid: HeightGrid, header: Header) -> PointCloud2:
    """An organised cloud (rows along y, columns along x) of float32 x, y, z; NaN = unknown."""
    rows, cols = grid.heights.shape
    xs = grid.origin[0] + np.arange(cols) * grid.resolution
    ys = grid.origin[1] + np.arange(rows) * grid.resolution
    gx, gy = np.meshgrid(xs, ys)
    points = np.stack([gx, gy, grid.heights], axis=-1).astype(np.float32)
    fields = [PointField(name=n, offset=4 * i, datatype=PointField.FLOAT32, count=1)
              for i, n in enumerate("xyz")]
    return PointCloud2(header=header, height=rows, width=cols, fields=fields,
                       is_bigendian=False, point_step=12, row_step=12 * cols,
                       data=points.tobytes(), is_dense=bool(np.all(np.isfinite(grid.heights))))


def _field_array(msg: PointCloud2, name: str) -> np.ndarray:
    field = next((f for f in msg.fields if f.name == name), None)
    if field is None:
        raise MessageError(f"height map has no '{name}' field (fields: "
                           f"{', '.join(f.name for f in msg.fields) or 'none'})")
    if field.datatype not in _FLOAT_TYPES or field.count not in (0, 1):
        raise MessageError(f"height map field '{name}' must be one float32 or float64")
    dtype = np.dtype(_FLOAT_TYPES[field.datatype]).newbyteorder(">" if msg.is_bigendian else "<")
    if field.offset + dtype.itemsize > msg.point_step:
        raise MessageError(f"height map field '{name}' (offset {field.offset}, "
                           f"{dtype.itemsize} bytes) does not fit in point_step {msg.point_step}")
    buffer = np.frombuffer(bytes(msg.data), dtype=np.uint8)[:msg.height * msg.row_step]
    rows = buffer.reshape(msg.height, msg.row_step)[:, :msg.width * msg.point_step]
    cells = rows.reshape(msg.height, msg.width, msg.point_step)
    raw = cells[:, :, field.offset:field.offset + dtype.itemsize].copy()
    return raw.view(dtype).reshape(msg.height, msg.width).astype(float)


def pointcloud_to_grid(msg: PointCloud2, max_cells: int,
                       max_point_step: Optional[int] = None) -> HeightGrid:
    """Read an organised, regular, axis-aligned grid cloud; raise MessageError saying why not."""
    if msg.width == 0 or msg.height == 0 or len(msg.data) == 0:
        raise MessageError("height map is empty")
    if max_point_step is not None and msg.point_step > max_point_step:
        raise MessageError(f"height map points are {msg.point_step} bytes each, more than the "
                           f"limit of {max_point_step} (formulation.height_map.max_point_step)")
    if msg.height == 1 or msg.width == 1:
        raise MessageError(f"height map is not organised ({msg.height} x {msg.width}): send "
                           f"rows x cols of grid cells")
    if msg.height * msg.width > max_cells:
        raise MessageError(f"height map has {msg.height * msg.width} cells, more than the limit "
                           f"of {max_cells}")
    if msg.point_step <= 0 or msg.row_step < msg.width * msg.point_step or \
            len(msg.data) < msg.row_step * msg.height:
        raise MessageError("height map data is shorter than height x row_step")
    x, y, z = (_field_array(msg, n) for n in "xyz")
    known = np.isfinite(x) & np.isfinite(y)
    if not np.any(np.isfinite(z) & known):
        raise MessageError("height map has no known cell (all NaN)")
    with np.errstate(invalid="ignore"):
        dx = np.nanmedian(np.where(known[:, 1:] & known[:, :-1], np.diff(x, axis=1), np.nan))
        dy = np.nanmedian(np.where(known[1:, :] & known[:-1, :], np.diff(y, axis=0), np.nan))
    if not (np.isfinite(dx) and np.isfinite(dy)) or abs(dx) <= 0 or abs(dy) <= 0 or \
            abs(abs(dx) - abs(dy)) > 0.01 * abs(dx):
        raise MessageError("height map is not a regular grid with square cells along x (columns) "
                           "and y (rows)")
    if dx < 0:
        x, y, z, known = x[:, ::-1], y[:, ::-1], z[:, ::-1], known[:, ::-1]
    if dy < 0:
        x, y, z, known = x[::-1], y[::-1], z[::-1], known[::-1]
    res = float(abs(dx))
    iy, ix = np.mgrid[0:msg.height, 0:msg.width]
    x0 = float(np.median((x - ix * res)[known]))
    y0 = float(np.median((y - iy * res)[known]))
    off = np.maximum(np.abs(x - (x0 + ix * res)), np.abs(y - (y0 + iy * res)))[known]
    if off.max() > _GRID_TOLERANCE * res:
        raise MessageError(f"height map points are off a regular grid by up to {off.max():.3g} m "
                           f"(resolution {res:.3g} m)")
    heights = np.where(known, z, np.nan)
    return HeightGrid(heights=heights, resolution=res, origin=(x0, y0))


# -- goal, odometry ---------------------------------------------------------------------------

def _finite(values: Sequence[float], what: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise MessageError(f"{what} contains NaN or infinity")
    return array


def quaternion_wxyz(q: Quaternion, what: str, tolerance: float) -> np.ndarray:
    """A geometry_msgs Quaternion (x, y, z, w) as a unit [w, x, y, z]; rejects non-unit ones."""
    wxyz = _finite([q.w, q.x, q.y, q.z], what)
    with np.errstate(over="ignore"):
        norm = float(np.linalg.norm(wxyz))
    if abs(norm - 1.0) > tolerance:
        raise MessageError(f"{what} is not a unit quaternion (norm {norm:.4g})")
    return wxyz / norm


def ros_quaternion(wxyz: np.ndarray) -> Quaternion:
    return Quaternion(w=float(wxyz[0]), x=float(wxyz[1]), y=float(wxyz[2]), z=float(wxyz[3]))


def goal_from_pose(msg: PoseStamped, quaternion_tolerance: float) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), orientation [w, x, y, z]) of a goal pose, validated."""
    p = msg.pose.position
    position = _finite([p.x, p.y, p.z], "goal position")
    orientation = quaternion_wxyz(msg.pose.orientation, "goal orientation", quaternion_tolerance)
    return position, orientation


@dataclass
class StartState:
    com: np.ndarray               # (3,) world
    velocity: np.ndarray          # (3,) world
    orientation: np.ndarray       # (4,) w, x, y, z
    angular_velocity: np.ndarray  # (3,) body


def start_from_odometry(msg: Odometry, quaternion_tolerance: float) -> StartState:
    """Odometry pose is in header.frame_id, its twist in child_frame_id (the body), per REP 105."""
    p = msg.pose.pose.position
    com = _finite([p.x, p.y, p.z], "odometry position")
    q = quaternion_wxyz(msg.pose.pose.orientation, "odometry orientation", quaternion_tolerance)
    t = msg.twist.twist
    v_body = _finite([t.linear.x, t.linear.y, t.linear.z], "odometry linear velocity")
    w_body = _finite([t.angular.x, t.angular.y, t.angular.z], "odometry angular velocity")
    return StartState(com=com, velocity=Q.rotate(q, v_body), orientation=q, angular_velocity=w_body)


def odometry_along(plan: MultiDOFJointTrajectory, along: float, child_frame_id: str
                   ) -> Odometry:
    """The state of `plan` (as :func:`plan_to_trajectory` writes it) at its point nearest
    `along` s after its start, as Odometry (the inverse of :func:`start_from_odometry`): pose
    in the plan's frame, twist in the body frame, stamped with that point's time."""
    times = np.array([seconds(p.time_from_start) for p in plan.points])
    point = plan.points[int(np.argmin(np.abs(times - along)))]
    pose, twist = point.transforms[0], point.velocities[0]
    q = np.array([pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z])
    v = Q.rotate_inverse(q, np.array([twist.linear.x, twist.linear.y, twist.linear.z]))
    w = Q.rotate_inverse(q, np.array([twist.angular.x, twist.angular.y, twist.angular.z]))
    header = Header(stamp=stamp_plus(plan.header.stamp, seconds(point.time_from_start)),
                    frame_id=plan.header.frame_id)
    odom = Odometry(header=header, child_frame_id=child_frame_id)
    odom.pose.pose.position = Point(x=pose.translation.x, y=pose.translation.y,
                                    z=pose.translation.z)
    odom.pose.pose.orientation = pose.rotation
    odom.twist.twist = Twist(linear=_vector3(v), angular=_vector3(w))
    return odom


def transform_start(start: StartState, transform: Sequence[float]) -> StartState:
    """A start state given in frame A, expressed in the planning frame P, where `transform`
    (7,) = [x, y, z, qw, qx, qy, qz] is the pose of A in P (a static transform). The body
    angular velocity is in the body frame and does not change."""
    t = np.asarray(transform[:3], float)
    q = np.asarray(transform[3:], float)
    q = q / np.linalg.norm(q)
    return StartState(com=t + Q.rotate(q, start.com), velocity=Q.rotate(q, start.velocity),
                      orientation=Q.multiply(q, start.orientation),
                      angular_velocity=start.angular_velocity.copy())


# -- plan -> messages -------------------------------------------------------------------------

def _vector3(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def foot_velocities(plan: Plan) -> np.ndarray:
    """Foot velocity of the interval starting at each knot (the last knot: zero); (N+1, 3)."""
    out = np.zeros((plan.n_knots, 3))
    out[:-1] = np.diff(plan.foot, axis=0) / plan.dt[:, None]
    return out


def plan_to_trajectory(plan: Plan, header: Header,
                       robot: Optional[RobotModel] = None) -> MultiDOFJointTrajectory:
    """Joints ``com`` (pose: CoM position + body orientation; twist: CoM velocity and angular
    velocity, both in the world frame) and ``foot`` (position; twist: foot velocity over the
    interval that starts at the knot). With `robot`, each knot's accelerations too: the CoM's
    f/m - g and the body's Euler I⁻¹(τ - ω × Iω) in the world frame; the foot's zero."""
    foot_v = foot_velocities(plan)
    motion = dense.sample(plan, robot, plan.t) if robot is not None else None
    return _trajectory(header, plan.t, plan.com, plan.quat_wxyz, plan.velocity,
                       Q.rotate(plan.quat_wxyz, plan.omega_body), plan.foot, foot_v, motion)


def dense_to_trajectory(motion: "dense.DenseMotion", header: Header) -> MultiDOFJointTrajectory:
    """The dense samples (dense.sample_at_rate) as ``~/plan_dense``: the joints, frames and
    twists of plan_to_trajectory, with accelerations at every point."""
    return _trajectory(header, motion.t, motion.com, motion.quat_wxyz, motion.velocity,
                       motion.omega_world, motion.foot, motion.foot_velocity, motion)


def _trajectory(header: Header, t, com, quat, velocity, omega_world, foot, foot_v,
                motion: Optional["dense.DenseMotion"]) -> MultiDOFJointTrajectory:
    """Points (M) of joints com and foot; arrays (M, 3) or (M, 4); accelerations from `motion`."""
    if motion is not None:
        accel, angular = motion.acceleration, motion.angular_acceleration_world
    points = []
    for k in range(t.shape[0]):
        point = MultiDOFJointTrajectoryPoint(
            transforms=[Transform(translation=_vector3(com[k]), rotation=ros_quaternion(quat[k])),
                        Transform(translation=_vector3(foot[k]), rotation=Quaternion(w=1.0))],
            velocities=[Twist(linear=_vector3(velocity[k]), angular=_vector3(omega_world[k])),
                        Twist(linear=_vector3(foot_v[k]))],
            time_from_start=duration(float(t[k])))
        if motion is not None:
            point.accelerations = [Twist(linear=_vector3(accel[k]), angular=_vector3(angular[k])),
                                   Twist()]
        points.append(point)
    return MultiDOFJointTrajectory(header=header, joint_names=list(PLAN_JOINTS), points=points)


def dense_from_trajectory(msg: MultiDOFJointTrajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times (M,), CoM positions (M, 3) and orientations (M, 4, wxyz) of a ``~/plan_dense``."""
    if list(msg.joint_names) != list(PLAN_JOINTS) or not msg.points:
        raise MessageError(f"a dense plan needs points of joints {list(PLAN_JOINTS)}")
    t = np.array([seconds(p.time_from_start) for p in msg.points])
    com = np.array([[p.transforms[0].translation.x, p.transforms[0].translation.y,
                     p.transforms[0].translation.z] for p in msg.points])
    quat = np.array([[p.transforms[0].rotation.w, p.transforms[0].rotation.x,
                      p.transforms[0].rotation.y, p.transforms[0].rotation.z] for p in msg.points])
    if not (np.all(np.isfinite(com)) and np.all(np.isfinite(quat)) and np.all(np.diff(t) > 0)):
        raise MessageError("dense plan has NaN, infinity or times that do not increase")
    return t, com, Q.normalize(quat)


def forces_to_trajectory(plan: Plan, header: Header) -> JointTrajectory:
    """Joints foot_fx, foot_fy, foot_fz: the contact force on the robot (N, world) in effort."""
    points = [JointTrajectoryPoint(effort=[float(v) for v in plan.force[k]],
                                   time_from_start=duration(plan.t[k]))
              for k in range(plan.n_knots)]
    return JointTrajectory(header=header, joint_names=list(FORCE_JOINTS), points=points)


def path_message(positions: np.ndarray, quats: Optional[np.ndarray], t: np.ndarray,
                 header: Header) -> Path:
    """A nav_msgs/Path; each pose stamped with the plan stamp + its time from start."""
    poses = []
    for k in range(positions.shape[0]):
        q = quats[k] if quats is not None else np.array([1.0, 0.0, 0.0, 0.0])
        poses.append(PoseStamped(
            header=Header(stamp=stamp_plus(header.stamp, float(t[k])), frame_id=header.frame_id),
            pose=Pose(position=Point(x=float(positions[k, 0]), y=float(positions[k, 1]),
                                     z=float(positions[k, 2])), orientation=ros_quaternion(q))))
    return Path(header=header, poses=poses)


# -- messages -> plan (the simulator's side) --------------------------------------------------

def plan_from_messages(trajectory: MultiDOFJointTrajectory, forces: JointTrajectory,
                       contact_speed: float) -> Plan:
    """Rebuild a Plan from the two trajectory messages. Contact flags are read off the foot
    twists: a knot is in contact when the foot is still on either side of it."""
    if list(trajectory.joint_names) != list(PLAN_JOINTS):
        raise MessageError(f"plan joints must be {list(PLAN_JOINTS)}, got {list(trajectory.joint_names)}")
    if list(forces.joint_names) != list(FORCE_JOINTS):
        raise MessageError(f"force joints must be {list(FORCE_JOINTS)}, got {list(forces.joint_names)}")
    n = len(trajectory.points)
    if n < 2 or len(forces.points) != n:
        raise MessageError(f"plan has {n} points and forces {len(forces.points)}; they must match")
    t = np.array([seconds(p.time_from_start) for p in trajectory.points])
    t_forces = np.array([seconds(p.time_from_start) for p in forces.points])
    if np.any(np.diff(t) <= 0) or np.max(np.abs(t - t_forces)) > 1e-6:
        raise MessageError("plan and force times must increase and agree")
    com, quat, foot, vel, omega_w, foot_v, force = ([] for _ in range(7))
    for p, f in zip(trajectory.points, forces.points):
        if len(p.transforms) != 2 or len(p.velocities) != 2 or len(f.effort) != 3:
            raise MessageError("each plan point needs 2 transforms and 2 twists, each force point 3 efforts")
        c, ft = p.transforms
        com.append([c.translation.x, c.translation.y, c.translation.z])
        quat.append([c.rotation.w, c.rotation.x, c.rotation.y, c.rotation.z])
        foot.append([ft.translation.x, ft.translation.y, ft.translation.z])
        vc, vf = p.velocities
        vel.append([vc.linear.x, vc.linear.y, vc.linear.z])
        omega_w.append([vc.angular.x, vc.angular.y, vc.angular.z])
        foot_v.append([vf.linear.x, vf.linear.y, vf.linear.z])
        force.append(list(f.effort))
    arrays = [np.asarray(a, float) for a in (com, quat, foot, vel, omega_w, foot_v, force)]
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise MessageError("plan or forces contain NaN or infinity")
    com, quat, foot, vel, omega_w, foot_v, force = arrays
    quat = Q.normalize(quat)
    speed = np.linalg.norm(foot_v, axis=1)
    still_after = speed <= contact_speed
    still_before = np.concatenate([[True], still_after[:-1]])
    contact = still_after | still_before
    contact[-1] = bool(still_before[-1])
    stats = SolverStats(success=True, status="from message", iterations=0, build_time_s=0.0,
                        solve_time_s=0.0, max_violation=0.0)
    return Plan(task="message", t=t, com=com, quat_wxyz=quat,
                omega_body=Q.rotate_inverse(quat, omega_w), foot=foot, force=force,
                contact=contact, solver=stats, velocity=vel)


# -- markers ----------------------------------------------------------------------------------

def _color(r: float, g: float, b: float, a: float) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def plan_markers(plan: Plan, header: Header, body_size: Sequence[float], snapshots: int,
                 force_scale: float, terrain_grid: Optional[HeightGrid]) -> MarkerArray:
    """Body box snapshots, foot positions, force arrows and the terrain as a point cloud."""
    markers = [Marker(header=header, ns="hopper_planner", id=0, action=Marker.DELETEALL)]
    knots = np.unique(np.linspace(0, plan.n_knots - 1, snapshots).round().astype(int))
    for i, k in enumerate(knots):
        markers.append(Marker(
            header=header, ns="body", id=i, type=Marker.CUBE, action=Marker.ADD,
            pose=Pose(position=Point(x=float(plan.com[k, 0]), y=float(plan.com[k, 1]),
                                     z=float(plan.com[k, 2])),
                      orientation=ros_quaternion(plan.quat_wxyz[k])),
            scale=_vector3(body_size), color=_color(0.9, 0.1, 0.1, 0.35)))
    markers.append(Marker(header=header, ns="foot", id=0, type=Marker.SPHERE_LIST,
                          action=Marker.ADD, pose=Pose(orientation=Quaternion(w=1.0)),
                          scale=_vector3([0.04, 0.04, 0.04]), color=_color(0.0, 0.0, 0.0, 1.0),
                          points=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                                  for p in plan.foot]))
    for k in range(plan.n_knots):
        if np.linalg.norm(plan.force[k]) <= 0.0:
            continue
        tip = plan.foot[k] + plan.force[k] * force_scale
        markers.append(Marker(
            header=header, ns="force", id=k, type=Marker.ARROW, action=Marker.ADD,
            pose=Pose(orientation=Quaternion(w=1.0)), scale=_vector3([0.01, 0.02, 0.03]),
            color=_color(0.1, 0.3, 0.9, 0.8),
            points=[Point(x=float(plan.foot[k, 0]), y=float(plan.foot[k, 1]), z=float(plan.foot[k, 2])),
                    Point(x=float(tip[0]), y=float(tip[1]), z=float(tip[2]))]))
    if terrain_grid is not None:
        rows, cols = terrain_grid.heights.shape
        iy, ix = np.mgrid[0:rows, 0:cols]
        known = np.isfinite(terrain_grid.heights)
        xs = terrain_grid.origin[0] + ix[known] * terrain_grid.resolution
        ys = terrain_grid.origin[1] + iy[known] * terrain_grid.resolution
        zs = terrain_grid.heights[known]
        res = terrain_grid.resolution
        markers.append(Marker(
            header=header, ns="terrain", id=0, type=Marker.CUBE_LIST, action=Marker.ADD,
            pose=Pose(orientation=Quaternion(w=1.0)), scale=_vector3([res, res, res / 4]),
            color=_color(0.7, 0.6, 0.4, 0.8),
            points=[Point(x=float(a), y=float(b), z=float(c)) for a, b, c in zip(xs, ys, zs)]))
    return MarkerArray(markers=markers)


# -- status -----------------------------------------------------------------------------------

LEVELS = {"solving": DiagnosticStatus.OK, "succeeded": DiagnosticStatus.OK,
          "accepted": DiagnosticStatus.OK, "ignored": DiagnosticStatus.OK,
          "replanning": DiagnosticStatus.OK,
          "warning": DiagnosticStatus.WARN,
          "preempted": DiagnosticStatus.WARN, "failed": DiagnosticStatus.ERROR,
          "rejected": DiagnosticStatus.ERROR, "OK": DiagnosticStatus.OK,
          "ERROR": DiagnosticStatus.ERROR}


def status_array(header: Header, name: str, state: str, message: str,
                 values: dict[str, object]) -> DiagnosticArray:
    """One DiagnosticStatus; ``state`` decides the level, ``values`` become KeyValues."""
    status = DiagnosticStatus(level=LEVELS[state], name=name, message=f"{state}: {message}",
                              hardware_id="hopper_planner",
                              values=[KeyValue(key="state", value=state)]
                              + [KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
    return DiagnosticArray(header=header, status=[status])


def status_values(msg: DiagnosticArray) -> dict[str, str]:
    """The KeyValues of the first status of a DiagnosticArray as a dictionary."""
    if not msg.status:
        return {}
    return {kv.key: kv.value for kv in msg.status[0].values}


# -- plan info: which robot a plan was made for ---------------------------------------------------
ROBOT_PREFIX = "robot."


def robot_values(robot: Any) -> dict[str, str]:
    """A robot model's parameters as KeyValue strings (`robot.mass`: "80.0", vectors joined by
    spaces), for ~/plan_info."""
    out = {}
    for f in dataclasses.fields(robot):
        value = np.atleast_1d(np.asarray(getattr(robot, f.name), float))
        out[ROBOT_PREFIX + f.name] = " ".join(repr(float(v)) for v in value)
    return out


def robot_mismatch(values: dict[str, str], robot: Any, rtol: float) -> list[str]:
    """The robot parameters in plan-info `values` that differ from `robot` by more than `rtol`
    (relative), as "name plan vs ours" lines; a missing or unreadable one counts as differing."""
    out = []
    for key, ours in robot_values(robot).items():
        mine = np.array([float(v) for v in ours.split()])
        text = values.get(key)
        try:
            theirs = np.array([float(v) for v in (text or "").split()])
        except ValueError:
            theirs = np.array([])
        if theirs.shape != mine.shape or not np.allclose(theirs, mine, rtol=rtol, atol=0.0):
            out.append(f"{key} {text if text is not None else 'missing'} (plan) vs {ours} (ours)")
    return out
