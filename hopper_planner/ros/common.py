"""What both nodes share: parameters from config/planner.yaml, QoS, frames, height maps."""
from __future__ import annotations

import hashlib
import logging
import os
import sys
import threading
import time
from typing import Any, Callable, Optional

import numpy as np

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from hopper_planner import resources
from hopper_planner.errors import HopperPlannerError, TaskError
from hopper_planner.limits import check_twist, load_limits
from hopper_planner.lru import LruCache
from hopper_planner.ros import conversions as conv
from hopper_planner.ros.conversions import HeightGrid
from hopper_planner.terrain.height_map import crop_grid, require_on_map  # noqa: F401 (used by the nodes)
from hopper_planner.schema import merge
from hopper_planner.terrain import GridTerrain, Terrain
from hopper_planner.terrain.base import GapDetection
from hopper_planner.terrain.grid import GridOptions, check_heights

DESCRIPTIONS = {
    "frame_id": "planning frame; height maps, goals and odometry must use it",
    "default_task": "shipped task name or task file giving the terrain used without a height "
                    "map and the formulation, guess and validation settings",
    "use_goal_orientation": "constrain the final orientation to the goal pose's orientation",
    "quaternion_tolerance": "largest |norm - 1| accepted in goal and odometry quaternions",
    "cache_size": "compiled NLPs (and terrains) kept in memory, one per problem structure; a "
                  "change takes effect at once",
    "max_preemptions": "progress guarantee: after this many solves in a row were stopped by newer "
                       "goals or maps, the running one is allowed to finish (0: every one finishes)",
    "queues": "subscription queue depths: goal (a burst of goals during a build is queued, each "
              "gets its status) and odometry; set at start-up",
    "robot": "rigid-body model (Table I of the paper)",
    "schedule": "phase schedule: steps = contact phases (or auto), knots_per_phase (or auto), "
                "dt bounds",
    "goal": "how goals end: rest (stop upright at the goal) and max_tilt (rad)",
    "solver": "IPOPT options: tolerance, iteration and wall-time limits",
    "cost": "objective weights (0 = feasibility problem)",
    "initial": "start state used until an Odometry message arrives",
    "height_map": "limits and cropping of incoming height maps",
    "markers": "RViz marker appearance",
    "odometry": "which odometry may replace the start: max_future (s ahead of the node's clock); "
                "older stamps than the one in use and twists beyond config/limits.yaml are "
                "refused",
    "odometry.frame_id": "a second frame odometry may be in ('' = only frame_id); its pose in "
                         "frame_id is odometry.transform",
    "odometry.transform": "static pose of odometry.frame_id in frame_id: x, y, z (m), qw, qx, qy, "
                          "qz",
    "odometry.child_frame_id": "body frame the odometry twist must be in ('' = not checked)",
    "plan_topic": "topic of the planner's MultiDOFJointTrajectory",
    "forces_topic": "topic of the planner's contact-force JointTrajectory",
    "plan_info_topic": "topic of the planner's plan info (the robot each plan was made for)",
    "log_throttle": "s: refused odometry and height maps log at most one line per this period "
                    "(every refusal still gets its status)",
    "record_dir": "folder for a rosbag2 MCAP bag of everything this node publishes, with the "
                  "accepted maps, goals and verdicts ('' = no recording; set at start-up)",
    "verdict_topic": "the simulator's verdict topic, recorded with the plans when record_dir is set",
    "plan_dense_topic": "topic of the planner's dense plan, compared with the re-integrated motion",
    "dense": "~/plan_dense: rate (Hz) at which the plan is sampled between knots",
    "warm_start": "true: a goal's or replan's solve starts from the latest plan's solution when "
                  "its schedule has that plan's structure (else from the task's guess); a warm "
                  "solve that fails is solved again from the guess",
    "replan": "replanning the latest goal: on_odometry (from each accepted odometry), on_map "
              "(on each new height map), at most max_rate (Hz) replans a second, the latest "
              "input winning",
    "plan_info_wait": "s to wait for a plan's plan info and dense plan; without them the robot "
                      "and the dense plan are not checked",
    "robot_tolerance": "relative difference of robot parameters above which a plan counts as made "
                       "for another robot",
    "contact_speed": "foot speed (m/s) below which a knot counts as in contact",
    "rest_speed": "final CoM speed (m/s) and body rate (rad/s) below which a plan claims to stop "
                  "and is checked at rest",
    "crop_margin": "metres of height map kept around a plan for its checks",
    "budget": "s per verdict: longer re-integrations are stopped (cannot validate: budget "
              "exceeded)",
    "spin_period": "s: the executor spins in slices this long; signals are handled between them",
    "duplicate_check_period": "s between checks for another node with this node's name",
    "shutdown_timeout": "s: on SIGINT, SIGTERM or SIGHUP the work in progress is stopped and the "
                        "process exits within this",
}
TASK_SECTIONS = ("robot", "schedule", "solver", "cost", "initial", "goal")
DYNAMIC = ("schedule.steps", "schedule.knots_per_phase")  # an integer or "auto"
# set at start-up only (ROS refuses runtime changes with a reason): topics are created once,
# the spin slice is fixed, and a frame changed under accepted maps and odometry would mix frames
READ_ONLY = ("frame_id", "plan_topic", "forces_topic", "plan_info_topic", "plan_dense_topic",
             "spin_period", "duplicate_check_period", "record_dir", "verdict_topic",
             "queues.goal", "queues.odometry")


def latched(depth: int = 1) -> QoSProfile:
    """Reliable + transient local: late subscribers get the last message(s)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def publish_unless_shut_down(node: Node, publisher: Any, msg: Any) -> bool:
    """Publish from a worker thread; a context shut down meanwhile (Ctrl-C) drops the message
    instead of raising in the worker. Returns whether it was published."""
    if not node.context.ok():
        return False
    try:
        publisher.publish(msg)
    except Exception:  # rclpy raises RCLError when the context died between check and publish
        if node.context.ok():
            raise
        return False
    return True


def _flatten(data: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


# task sections a node also exposes key by key, with config/defaults.yaml's values as defaults
EXTRA_SECTIONS = {"planner_node": ("formulation", "solver")}
UNITS = {"robot.body_size": "m", "robot.mass": "kg", "robot.inertia": "kg m^2",
         "robot.nominal_height": "m", "robot.kinematic_box_size": "m",
         "robot.force_gain_max": "m g per cone ray", "robot.gravity": "m/s^2",
         "robot.friction_coefficient": "1", "goal.max_tilt": "rad", "schedule.dt_min": "s",
         "schedule.dt_max": "s", "schedule.max_turn_per_interval": "rad",
         "schedule.max_stance_tilt_per_interval": "rad",
         "schedule.max_hop_length": "m", "solver.max_wall_time": "s",
         "initial.com": "m", "initial.velocity": "m/s", "initial.angular_velocity": "rad/s",
         "markers.force_scale": "m/N", "height_map.crop_margin": "m",
         "height_map.crop_quantum": "m", "height_map.replan_threshold": "m",
         "odometry.max_future": "s", "quaternion_tolerance": "1", "budget": "s",
         "contact_speed": "m/s", "rest_speed": "m/s, rad/s", "crop_margin": "m",
         "plan_info_wait": "s", "spin_period": "s", "shutdown_timeout": "s",
         "duplicate_check_period": "s", "dense.rate": "Hz", "replan.max_rate": "Hz",
         "log_throttle": "s", "queues.goal": "messages", "queues.odometry": "messages"}


def extra_defaults(node_name: str) -> dict[str, Any]:
    """The task keys of EXTRA_SECTIONS not in the node's planner.yaml section, with their
    config/defaults.yaml values (formulation.*, solver.linear_solver, ...)."""
    sections = EXTRA_SECTIONS.get(node_name, ())
    if not sections:
        return {}
    data = resources.load_yaml(resources.config_dir() / "defaults.yaml")
    own = _node_defaults(node_name)
    flat = _flatten({s: data[s] for s in sections})
    return {k: v for k, v in flat.items() if k not in own}


def _node_defaults(node_name: str) -> dict[str, Any]:
    data = resources.load_yaml(resources.config_dir() / "planner.yaml")
    return _flatten(data[node_name]["ros__parameters"])


def config_defaults(node_name: str) -> dict[str, Any]:
    """Dotted parameter names and defaults of `node_name`: its config/planner.yaml section,
    then the task keys it exposes from config/defaults.yaml (extra_defaults)."""
    return {**_node_defaults(node_name), **extra_defaults(node_name)}


def parameter_range(name: str, value: Any, limits: dict[str, Any]) -> dict[str, Any]:
    """ParameterDescriptor range fields for a scalar real parameter bounded in
    config/limits.yaml (rqt offers a slider); {} otherwise."""
    from rcl_interfaces.msg import FloatingPointRange
    section, _, key = name.partition(".")
    bounds = limits.get(section, {}).get(key) if isinstance(limits.get(section), dict) else None
    if not isinstance(value, float) or not isinstance(bounds, list) or len(bounds) != 2:
        return {}
    return {"floating_point_range": [FloatingPointRange(from_value=float(bounds[0]),
                                                        to_value=float(bounds[1]), step=0.0)]}


def describe(name: str, node_name: str) -> str:
    """A parameter's description with its unit."""
    section = name.split(".")[0]
    text = DESCRIPTIONS.get(name, DESCRIPTIONS.get(section, ""))
    if name in extra_defaults(node_name):
        text = (f"task key {name} (docs/task_files.md, default from config/defaults.yaml); "
                "overrides default_task's value when set to another value")
    unit = UNITS.get(name)
    return f"{text} [{unit}]" if unit else text


def _is_real(value: Any) -> bool:
    """A float default, or a list of them: whole numbers are accepted for it (80 for 80.0)."""
    items = value if isinstance(value, list) else [value]
    return bool(items) and all(isinstance(v, float) for v in items)


def declare_from_config(node: Node, node_name: str) -> None:
    limits = load_limits()
    for name, value in config_defaults(node_name).items():
        # real-valued parameters take any type at declaration and are checked by
        # parameter_values: ROS would refuse `-p robot.mass:=80` (an integer) with a traceback.
        # Scalars bounded in config/limits.yaml carry that range (rqt sliders; ROS checks it)
        span = parameter_range(name, value, limits)
        text = describe(name, node_name)
        if span:
            r = span["floating_point_range"][0]
            text += f" (range {r.from_value:g} to {r.to_value:g}, config/limits.yaml)"
        try:
            node.declare_parameter(name, value, ParameterDescriptor(
                name=name, description=text, dynamic_typing=name in DYNAMIC or _is_real(value),
                read_only=name in READ_ONLY, **span))
        except InvalidParameterValueException:  # an override outside the range
            r = span["floating_point_range"][0]
            raise HopperPlannerError(f"{name}: outside the plausible range [{r.from_value:g}, "
                                     f"{r.to_value:g}] (config/limits.yaml)") from None


def _as_real(name: str, value: Any, default: Any) -> Any:
    """`value` as the float (or float list) its default is; HopperPlannerError otherwise."""
    def one(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise HopperPlannerError(f"{name}: expected a number, got {v!r}")
        return float(v)
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)) and not hasattr(value, "tolist"):
            raise HopperPlannerError(f"{name}: expected a list of {len(default)} numbers, got "
                                     f"{value!r}")
        return [one(v) for v in (value.tolist() if hasattr(value, "tolist") else value)]
    return one(value)


def parameter_values(node: Node, node_name: str, changes: Optional[list] = None) -> dict[str, Any]:
    """Current parameter values (with pending `changes` applied), dotted names; whole numbers
    given for real-valued parameters become floats, other types are refused."""
    defaults = config_defaults(node_name)
    values = {name: node.get_parameter(name).value for name in defaults}
    for parameter in changes or []:
        values[parameter.name] = parameter.value
    out = {}
    for k, v in values.items():
        if _is_real(defaults[k]):
            v = _as_real(k, v, defaults[k])
        out[k] = list(v) if isinstance(v, (tuple, list)) or hasattr(v, "tolist") else v
    return out


def nested(values: dict[str, Any], sections: tuple[str, ...]) -> dict[str, Any]:
    """{'robot.mass': 80} -> {'robot': {'mass': 80}} for the given top-level sections."""
    out: dict[str, Any] = {}
    for name, value in values.items():
        parts = name.split(".")
        if parts[0] not in sections:
            continue
        node = out
        for part in parts[:-1]:
            node = node.setdefault(part, {})
        node[parts[-1]] = list(value) if isinstance(value, (list, tuple)) else value
    return out


def validating_callback(apply: Callable[[dict[str, Any]], None], node: Node,
                        node_name: str) -> Callable[[list], SetParametersResult]:
    """A parameter callback that builds the new settings first and refuses them with the
    reason when they are invalid; side effects happen only after validation."""
    def callback(changes: list) -> SetParametersResult:
        try:
            apply(parameter_values(node, node_name, changes))
        except (HopperPlannerError, ValueError, KeyError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)
    return callback


class SettingsNode(Node):
    """A node whose parameters are declared from config/planner.yaml and validated as a whole:
    `load` turns the parameter values into settings or raises; a refused change leaves the
    node as it was."""

    def __init__(self, name: str, load: Callable[[dict[str, Any]], Any], **kwargs: Any):
        super().__init__(name, **kwargs)
        self._load = load
        self._lock = threading.Lock()
        declare_from_config(self, name)
        self._settings = load(parameter_values(self, name))
        self.add_on_set_parameters_callback(validating_callback(self._apply_settings, self, name))
        self.duplicates = 0  # other nodes seen with this node's full name
        self.create_timer(float(self.get_parameter("duplicate_check_period").value),
                          self._check_duplicates)

    def _check_duplicates(self) -> None:
        """Warn (once per change) when another node on the domain has this node's name and
        namespace: both would answer every request (the graph lists each participant)."""
        me = (self.get_name(), self.get_namespace())
        others = sum(1 for n in self.get_node_names_and_namespaces() if tuple(n) == me) - 1
        if others > 0 and others != self.duplicates:
            text = (f"{others} other node(s) named {self.get_fully_qualified_name()} run on this "
                    "ROS domain: each answers every input; rename one (--ros-args -r __node:=...)")
            self.get_logger().warning(text)
            self.on_duplicate(text)
        self.duplicates = max(others, 0)

    def on_duplicate(self, text: str) -> None:
        """Say more than the log line where the node has a status topic."""

    def _apply_settings(self, values: dict[str, Any]) -> None:
        settings = self._load(values)  # raises before anything changes
        with self._lock:
            self._settings = settings

    def stop_worker(self, timeout: float) -> bool:
        """Stop the node's running work and join it within `timeout` s; True when it ended."""
        worker = getattr(self, "_worker", None)
        return worker is None or worker.shutdown(timeout)


def read_height_map(msg: Any, frame: str, limits: GridOptions) -> HeightGrid:
    """A height-map message as a grid, or MessageError / TerrainError saying why not."""
    reason = check_frame(msg.header.frame_id, frame, "height map")
    if reason:
        raise conv.MessageError(reason)
    grid = conv.pointcloud_to_grid(msg, limits.max_input_cells, limits.max_point_step)
    check_heights(grid.heights, grid.resolution, grid.origin, limits)
    return grid


def subscribe_height_map(node: Node, on_map: Callable[[Any], None],
                         on_refused: Callable[[str], None], max_bytes: Callable[[], int]) -> Any:
    """Subscribe to `height_map` (latched) as serialised bytes: a message longer than
    `max_bytes()` is refused before it is deserialised (a padded 999 x 999 cloud of 511 MB
    held the callback 4.6 s and 2 GB as a Python message); the rest go to `on_map` as
    PointCloud2."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import PointCloud2

    def callback(data: bytes) -> None:
        limit = max_bytes()
        if len(data) > limit:
            on_refused(f"height map message is {len(data)} bytes, more than the limit of {limit} "
                       "(formulation.height_map.max_input_cells x max_point_step)")
            return
        try:
            msg = deserialize_message(data, PointCloud2)
        except Exception as error:  # a malformed buffer is refused, not a crash
            on_refused(f"height map cannot be deserialised: {error}")
            return
        del data
        on_map(msg)

    return node.create_subscription(PointCloud2, "height_map", callback, latched(), raw=True)


def base_task_data(default_task: str) -> dict[str, Any]:
    """The default task file as a dictionary (the base every request is merged onto)."""
    path = resources.task_path(default_task)
    if not path.is_file():
        raise HopperPlannerError(f"default_task: no task file {str(path)!r} (shipped: "
                                 f"{', '.join(resources.task_names())})")
    data = resources.load_yaml(path)
    if not isinstance(data, dict):
        raise HopperPlannerError(f"default_task: {path} is not a mapping")
    return data


def task_data(base: dict[str, Any], values: dict[str, Any],
              extras: Optional[dict[str, Any]] = None) -> dict[str, Any]:
    """The base task with the node's robot/schedule/solver/cost/initial/goal parameters
    applied, and those of `extras` (name -> config/defaults.yaml value) only where they were
    set to another value — so a default_task's own formulation stays unless a parameter
    says otherwise."""
    extras = extras or {}
    chosen = {k: v for k, v in values.items() if k not in extras or v != extras[k]}
    return merge(base, nested(chosen, TASK_SECTIONS + ("formulation",)))


def check_odometry(start: Any, stamp: tuple[int, int], last: Optional[tuple[int, int]],
                   now_ns: int, max_future: float) -> None:
    """MessageError unless an odometry start state may replace the one in use: not older than
    it (out of order), not more than `max_future` s ahead of this node's clock, and within
    the start twists a task allows (config/limits.yaml: beyond any hop, the solve would only
    fail, slowly)."""
    if last is not None and stamp < last:
        raise conv.MessageError(
            f"stamped {(last[0] - stamp[0]) + (last[1] - stamp[1]) * 1e-9:.3f} s before the "
            "odometry in use (out of order)")
    ahead = (conv.key_ns(stamp) - now_ns) * 1e-9
    if ahead > max_future:
        raise conv.MessageError(f"stamped {ahead:.3f} s in the future (odometry.max_future "
                                f"{max_future} s)")
    try:
        check_twist(start.velocity, start.angular_velocity, load_limits())
    except TaskError as error:
        raise conv.MessageError(error.reason) from None


def check_transform(values: Any, name: str, tolerance: float) -> None:
    """HopperPlannerError unless `values` is [x, y, z, qw, qx, qy, qz], finite, unit quaternion."""
    v = np.asarray(values, float)
    if v.shape != (7,) or not np.all(np.isfinite(v)):
        raise HopperPlannerError(f"{name}: expected 7 finite numbers x, y, z, qw, qx, qy, qz, "
                                 f"got {list(values)}")
    if abs(np.linalg.norm(v[3:]) - 1.0) > tolerance:
        raise HopperPlannerError(f"{name}: the quaternion {v[3:].tolist()} is not unit (norm "
                                 f"{np.linalg.norm(v[3:]):.4f})")


def odometry_in_planning_frame(msg: Any, settings: Any) -> Any:
    """The start state of an Odometry message in the planning frame: its header frame must be
    the planning frame or odometry.frame_id (then odometry.transform maps it), its
    child_frame_id odometry.child_frame_id (unless that is empty). MessageError otherwise."""
    frame, planning = msg.header.frame_id, settings["frame_id"]
    second = settings["odometry.frame_id"]
    if frame not in (planning, second) or not frame:
        accepted = f"'{planning}'" + (f" or '{second}'" if second else "")
        raise conv.MessageError(f"odometry is in frame '{frame}', but the planner accepts "
                                f"{accepted} (odometry.frame_id)")
    child = settings["odometry.child_frame_id"]
    if child and msg.child_frame_id != child:
        raise conv.MessageError(f"odometry twist is in child_frame_id '{msg.child_frame_id}', "
                                f"expected the body frame '{child}' (odometry.child_frame_id)")
    start = conv.start_from_odometry(msg, settings["quaternion_tolerance"])
    if frame != planning:
        start = conv.transform_start(start, settings["odometry.transform"])
    return start


def check_frame(frame: str, expected: str, what: str) -> Optional[str]:
    """None if `frame` is the planning frame, else the reason it is refused."""
    if frame != expected:
        return f"{what} is in frame '{frame}', but the planner plans in '{expected}'"
    return None


class TerrainCache:
    """Terrains built from height-map windows, reused while the window's content is unchanged:
    an identical map republished costs nothing (its splines and compiled NLP are reused)."""

    def __init__(self, size: int):
        self._items: LruCache[Terrain] = LruCache(size)

    @property
    def size(self) -> int:
        return self._items.size

    def resize(self, size: int) -> None:
        """Keep at most `size` terrains from now on (the oldest go first)."""
        self._items.resize(size)

    def get(self, grid: HeightGrid, options: GridOptions,
            gap_detection: Optional[GapDetection] = None) -> Terrain:
        content = hashlib.blake2b(np.ascontiguousarray(grid.heights).tobytes(),
                                  digest_size=16).digest()
        key = (grid.origin, grid.heights.shape, grid.resolution, content, repr(options),
               repr(gap_detection))
        return self._items.get_or_make(key, lambda: GridTerrain(
            grid.heights, grid.resolution, grid.origin, options, gap_detection))[0]


class BackgroundSpin:
    """Spin an executor on a thread until :meth:`stop`, then shut it down.

    rclpy's ``Executor.shutdown`` called from another thread while ``spin`` waits destroys the
    guard condition the waiting thread still holds (InvalidHandle in the spin thread). Here the
    thread spins with a short timeout and checks a flag; the executor is shut down only after
    the thread has ended.
    """

    def __init__(self, executor: Any, period: float):
        self.executor = executor
        self._period = period
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="spin", daemon=True)

    def _spin(self) -> None:
        while not self._stop.is_set() and self.executor.context.ok():
            self.executor.spin_once(timeout_sec=self._period)

    def start(self) -> "BackgroundSpin":
        self._thread.start()
        return self

    def stop(self, timeout: float) -> bool:
        """Stop spinning, join the thread, let callbacks already handed to a thread pool
        finish (a MultiThreadedExecutor keeps them in ``_futures``; nodes destroyed under a
        running callback make it fail), then shut the executor down; True when all ended."""
        self._stop.set()
        self._thread.join(timeout)
        if self._thread.is_alive():
            return False
        end = time.monotonic() + timeout
        pending = list(getattr(self.executor, "_futures", []))
        while any(not f.done() for f in pending) and time.monotonic() < end:
            time.sleep(0.005)
        for future in pending:
            if future.done() and future.exception() is not None:
                logging.getLogger(__name__).error("callback failed: %r", future.exception())
        return bool(self.executor.shutdown(timeout_sec=timeout))


HELP_FLAGS = ("-h", "--help")


def wants_help(args: Optional[list[str]]) -> bool:
    """-h or --help before any --ros-args (what follows --ros-args is ROS's)."""
    argv = sys.argv[1:] if args is None else list(args)
    if "--ros-args" in argv:
        argv = argv[:argv.index("--ros-args")]
    return any(a in HELP_FLAGS for a in argv)


def node_help(node_name: str, summary: str, docs: str, program: Optional[str] = None) -> str:
    """The --help text of a node: what it does, how to set parameters, every parameter with
    its default and description."""
    lines = [f"usage: {program or node_name} [--ros-args -p NAME:=VALUE ... | --params-file "
             "FILE.yaml]", "", summary.strip(), "", f"topics: {docs}",
             f"parameters (defaults from {resources.config_dir() / 'planner.yaml'}; "
             "robot.*, initial.* and schedules are bounded by config/limits.yaml):"]
    for name, value in config_defaults(node_name).items():
        text = describe(name, node_name)
        flag = " (read-only)" if name in READ_ONLY else ""
        lines.append(f"  {name} = {value!r}{flag}" + (f"\n      {text}" if text else ""))
    return "\n".join(lines)


PROCESS_PARAMETERS = ("spin_period", "shutdown_timeout", "duplicate_check_period")  # all > 0
EXIT_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")  # what systemd, docker stop, launch and a terminal send


def run_node(node_class: type, args: Optional[list[str]] = None) -> None:
    """The console-script main of a node: spin until SIGINT, SIGTERM or SIGHUP (or an external
    shutdown), then stop its worker and shut rclpy down — within the node's
    ``shutdown_timeout``, exit status 0, no traceback. A configuration error exits with
    status 2 after its message (launch and systemd see it).

    Signals are ours, not rclpy's: the executor spins in short slices, so the main thread
    runs the Python handler at once even while the worker thread solves (with rclpy's
    handlers a SIGTERM during a solve was sometimes noticed only at the next message). A
    worker still inside an uninterruptible NLP build by then is abandoned: the process ends
    with os._exit after rclpy's shutdown, so interpreter finalisation never meets CasADi
    objects in use (which aborted with "pure virtual method called")."""
    import signal

    if wants_help(args):
        module = sys.modules[node_class.__module__]
        name = getattr(module, "NODE", node_class.__name__)
        print(node_help(name, (module.__doc__ or "").split("\n\n")[0],
                        f"msg_docs/{name}.md"))
        return

    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    for name in EXIT_SIGNALS:  # before anything slow: a signal during start-up ends it cleanly too
        signal.signal(getattr(signal, name), lambda *_: stop.set())
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node, status, finished = None, 0, True
    try:
        if stop.is_set():
            return
        node = node_class()
        period = float(node.get_parameter("spin_period").value)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=period)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except HopperPlannerError as error:
        print(f"{node_class.__name__}: error: {error}", flush=True)
        status = 2
    finally:
        if node is not None:
            timeout = float(node.get_parameter("shutdown_timeout").value)
            finished = node.stop_worker(timeout)
            if finished:
                node.destroy_node()
            else:
                node.get_logger().warning(f"work still running after {timeout} s (an NLP "
                                          "build cannot be interrupted): exiting without it")
        rclpy.try_shutdown()
    if not finished:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    if status:
        sys.exit(status)
