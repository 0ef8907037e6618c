"""planner_node: height map + goal (+ odometry) in, plan / forces / paths / markers / status out.
With --lifecycle it is a managed node (configure, activate, deactivate, cleanup, shutdown).

The node converts messages and schedules work; planning happens in the core, on one worker
thread, latest request first. See msg_docs/planner_node.md for the topics.
"""
from __future__ import annotations

import sys
import traceback
from collections import deque
from dataclasses import dataclass, replace
from typing import Any, Optional

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn

from hopper_planner import resources
from hopper_planner.errors import HopperPlannerError, TerrainError
from hopper_planner.plan import Plan
from hopper_planner.planner import Planner
from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros import outputs, recording
from hopper_planner.ros.worker import LatestWorker, Request
from hopper_planner.task import Task, task_from_dict
from hopper_planner.terrain import Terrain
from hopper_planner.terrain.height_map import same_grid, terrain_change

NODE = "planner_node"
REPLAN_CHECK_PERIOD = 0.05  # s: a due replan starts within this (replan.max_rate is at most 20 Hz)


@dataclass
class Settings:
    """Validated parameters; replaced as a whole when parameters change."""

    values: dict[str, Any]
    base: dict[str, Any]           # default task merged with the task-section parameters
    default_terrain: Terrain
    trial: Task                    # the default task itself, parsed (proves the settings valid)

    def __getitem__(self, name: str) -> Any:
        return self.values[name]


def load_settings(values: dict[str, Any]) -> Settings:
    """Validate parameter values by building the default task with them; raises on error."""
    if not values["frame_id"]:
        raise HopperPlannerError("frame_id: must not be empty")
    common.check_transform(values["odometry.transform"], "odometry.transform",
                           values["quaternion_tolerance"])
    for name in ("quaternion_tolerance", "height_map.crop_margin", "height_map.crop_quantum",
                 "markers.force_scale", "odometry.max_future") + common.PROCESS_PARAMETERS:
        if not values[name] > 0:
            raise HopperPlannerError(f"{name}: must be > 0")
    for name in ("cache_size", "markers.snapshots", "markers.max_terrain_points", "queues.goal",
                 "queues.odometry"):
        if not values[name] >= 1:
            raise HopperPlannerError(f"{name}: must be >= 1")
    for name in ("max_preemptions", "height_map.replan_threshold", "log_throttle"):
        if not values[name] >= 0:
            raise HopperPlannerError(f"{name}: must be >= 0")
    base = common.task_data(common.base_task_data(values["default_task"]), values,
                            common.extra_defaults(NODE))
    trial = task_from_dict(base, name="default")
    return Settings(values=values, base=base, default_terrain=trial.terrain, trial=trial)


@dataclass
class Inputs:
    """What a request plans with: a snapshot of the node's latest inputs."""

    settings: Settings
    goal: np.ndarray                 # (3,)
    goal_orientation: np.ndarray     # (4,)
    grid: Optional[conv.HeightGrid]
    grid_stamp: Optional[str]        # header stamp of that map ("sec.nanosec")
    start: Optional[conv.StartState]
    goal_stamp: str                  # header stamp of the goal pose, echoed in its statuses
    start_stamp: Optional[tuple[int, int]] = None  # (sec, nanosec) of the odometry start
    goal_time: tuple[int, int] = (0, 0)            # (sec, nanosec) of the goal pose
    warm: Optional[Plan] = None      # the latest plan, to start from (warm_start; same structure)
    warm_along: float = 0.0          # s from warm's start state to this start (its shift in time)

    def same_request(self, other: "Inputs") -> bool:
        """Whether `other` asks for exactly this plan (same goal, start, map and settings)."""
        return (self.settings is other.settings and self.grid is other.grid
                and self.start is other.start and np.array_equal(self.goal, other.goal)
                and np.array_equal(self.goal_orientation, other.goal_orientation))

    def window_points(self) -> np.ndarray:
        """(2, 2) start and goal xy: the points a request's map window is cropped around."""
        start = (self.start.com[:2] if self.start is not None
                 else np.asarray(self.settings.base["initial"]["com"][:2], float))
        return np.stack([np.asarray(start, float), self.goal[:2]])


class PlannerNode(common.SettingsNode):
    MANAGED = False  # LifecyclePlannerNode: interfaces made on configure, inputs taken when active

    def __init__(self, **kwargs: Any):
        super().__init__(NODE, load_settings, **kwargs)
        self._worker: Optional[LatestWorker] = None  # kept (shut down) after _close
        self._configured = False  # _open done and not undone
        self._recorder: Optional[recording.BagRecorder] = None
        self._accepting = self._publishing = not self.MANAGED
        if not self.MANAGED:
            self._open()
        else:
            self.get_logger().info("managed node: unconfigured, waiting for configure "
                                   "(~/change_state)")

    def _open(self) -> None:
        """Planner, caches, publishers, subscriptions, worker and recorder (configure)."""
        # the disk cache is read here; its entries and native libraries are written by its
        # background worker process (problem_cache.py), never by a thread beside the solves
        # (the node's own writes went with failures in a CI run of 2026-12-17)
        self._planner = Planner(cache_size=self._settings["cache_size"], write_disk=False)
        self._terrains = common.TerrainCache(self._settings["cache_size"])
        # a new map's terrain (splines, envelope) made ready for the goal that follows it
        self._prefetch = LatestWorker(self._run_prefetch, lambda _: None,
                                      name="terrain-prefetch")  # latest map wins
        self._grid: Optional[conv.HeightGrid] = None
        self._grid_stamp: Optional[str] = None
        self._start: Optional[conv.StartState] = None
        self._odometry_stamp: Optional[tuple[int, int]] = None  # of the start in use
        self._active: Optional[tuple[Request, Inputs]] = None   # the newest request not finished
        self._published: Optional[tuple[Request, Inputs, str]] = None  # last plan: its plan stamp
        self._recent_plan_ns: deque[int] = deque(maxlen=outputs.PLANS_REMEMBERED)  # stamps given (ns)
        self._replan_due: Optional[str] = None   # why the latest goal should be replanned
        self._last_plan: Optional[Plan] = None   # the latest published (warm start of the next)
        self._last_plan_start: Optional[tuple[int, int]] = None  # its stamp: its start's time
        self._last_replan_ns: Optional[int] = None
        self._replan_timer = self.create_timer(REPLAN_CHECK_PERIOD, self._on_replan_timer)
        latched = common.latched()
        kinds = {"plan_info": (DiagnosticArray, common.latched(10)),
                 "plan_dense": (MultiDOFJointTrajectory, latched),
                 "plan": (MultiDOFJointTrajectory, latched),
                 "contact_forces": (JointTrajectory, latched), "com_path": (Path, latched),
                 "foot_path": (Path, latched), "markers": (MarkerArray, latched)}
        self._pubs = {name: self.create_publisher(kinds[name][0], f"~/{name}", kinds[name][1])
                      for name in outputs.ORDER}
        self._pub_status = self.create_publisher(DiagnosticArray, "~/status", common.latched(100))
        self._subs = []
        # record_dir: every plan's messages, the statuses, accepted maps and goals (and the
        # simulator's verdicts) go into one rosbag2 MCAP bag for this run
        self._recorder = recording.open_recorder(self._settings["record_dir"], NODE)
        if self._recorder is not None:
            self._subs.append(self.create_subscription(
                DiagnosticArray, self._settings["verdict_topic"],
                lambda m: self._record(self._settings["verdict_topic"], m), common.latched(10)))
            self.get_logger().info(f"recording to {self._recorder.path}")
        self._subs.append(common.subscribe_height_map(
            self, self._on_height_map, self._refuse_height_map,
            lambda: self._settings.trial.formulation.height_map.max_input_bytes))
        # every goal gets a status (latest wins): with a queue of 10, a 50 Hz burst during a build
        # lost one goal (test_burst under CPU load); queues.goal (100) rides out 2 s of it
        self._subs.append(self.create_subscription(PoseStamped, "goal_pose", self._on_goal,
                                                   self._settings["queues.goal"]))
        # odometry comes at the estimator's rate: queues.odometry rides out the moments the
        # worker holds the interpreter (publishing a plan) without dropping messages
        self._subs.append(self.create_subscription(Odometry, "odom", self._on_odometry,
                                                   self._settings["queues.odometry"]))
        self._map_topic, self._goal_topic = self._subs[-3].topic_name, self._subs[-2].topic_name
        self._worker = LatestWorker(self._solve, self._superseded,
                                    max_preemptions=self._settings["max_preemptions"])
        self._configured = True
        self.get_logger().info(f"planning in frame '{self._settings['frame_id']}' with default "
                               f"task '{self._settings['default_task']}' (config "
                               f"{resources.config_dir()})")

    def _close(self, timeout: float) -> bool:
        """Undo _open (cleanup, shutdown): stop the worker, drop interfaces, close the bag;
        True when the worker ended within `timeout` s."""
        if not self._configured:
            return True
        self._configured = False
        self.destroy_timer(self._replan_timer)
        finished = self._worker.shutdown(timeout)
        finished = self._prefetch.shutdown(timeout) and finished
        for sub in self._subs:
            self.destroy_subscription(sub)
        for pub in (*self._pubs.values(), self._pub_status):
            self.destroy_publisher(pub)
        self._subs, self._pubs = [], {}
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None
        return finished

    def _apply_settings(self, values: dict[str, Any]) -> None:
        super()._apply_settings(values)
        if not self._configured:  # unconfigured: configure builds with these settings
            return
        # every runtime parameter takes effect: the caches too (the worker may be planning
        # meanwhile: a resize only drops entries, the running solve keeps its own reference)
        self._planner.resize(self._settings["cache_size"])
        self._terrains.resize(self._settings["cache_size"])
        self._worker.max_preemptions = self._settings["max_preemptions"]

    def on_duplicate(self, text: str) -> None:
        if self._configured:
            self._status("warning", text, input="graph")

    def _inactive(self, what: str) -> bool:
        """True (and a throttled log line) when a managed node is not active: inputs wait."""
        if self._accepting:
            return False
        self.get_logger().warning(f"{what} ignored: the node is not active (lifecycle)",
                                  throttle_duration_sec=5.0)
        return True

    # -- inputs -------------------------------------------------------------------------------
    def _status(self, state: str, message: str, **values: Any) -> None:
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id=self._settings["frame_id"])
        self._emit(self._pub_status, conv.status_array(header, outputs.STATUS_NAME, state, message, values))

    def _emit(self, publisher: Any, msg: Any) -> None:
        """Publish (unless shutting down or inactive) and record when record_dir is set."""
        if self._publishing and common.publish_unless_shut_down(self, publisher, msg):
            self._record(publisher.topic_name, msg)

    def _record(self, topic: str, msg: Any) -> None:
        if self._recorder is not None:
            self._recorder.write(topic, msg, self.get_clock().now().nanoseconds)

    def _refuse_height_map(self, reason: str, **values: Any) -> None:
        self.get_logger().warning(f"height map refused: {reason}",
                                  throttle_duration_sec=self._settings["log_throttle"])
        self._status("failed", f"height map refused: {reason}; keeping the previous one",
                     input="height_map", **values)

    def _on_height_map(self, msg: PointCloud2) -> None:
        """Map policy (msg_docs "Map policy"): an identical map changes nothing; a map that
        changes the terrain under the newest unfinished goal by more than
        height_map.replan_threshold replans that goal on it."""
        if self._inactive("height map"):
            return
        settings = self._settings
        stamp = "{}.{:09d}".format(*conv.stamp_key(msg.header.stamp))
        try:
            grid = common.read_height_map(msg, settings["frame_id"],
                                          settings.trial.formulation.height_map)
        except (conv.MessageError, TerrainError) as error:
            self._refuse_height_map(str(error), map_stamp=stamp)
            return
        rows, cols = grid.heights.shape
        text = f"height map {rows} x {cols} cells at {grid.resolution:.3g} m"
        with self._lock:
            identical = self._grid is not None and same_grid(self._grid, grid)
            if identical:  # keep the map object: requests on it stay current, nothing rebuilds
                grid = self._grid
            self._grid, self._grid_stamp = grid, stamp
            active = self._active
        if identical:
            self._status("accepted", f"{text}, identical to the map in use: nothing replanned",
                         input="height_map", map_stamp=stamp)
            return
        self.get_logger().info(text)
        self._record(self._map_topic, msg)
        self._status("accepted", text, input="height_map", map_stamp=stamp)
        self._prepare_terrain(grid, active)
        if active is None:
            if settings["replan.on_map"]:
                with self._lock:
                    self._replan_due = f"height map {stamp}"
            return
        request, inputs = active
        change = self._terrain_change(inputs, grid)
        if change <= settings["height_map.replan_threshold"]:
            self._status("accepted", f"the terrain under request {request.id} changed by "
                         f"{change:.3g} m at most (height_map.replan_threshold "
                         f"{settings['height_map.replan_threshold']} m): it goes on",
                         input="height_map", map_stamp=stamp, request=request.id,
                         goal_stamp=inputs.goal_stamp)
            return
        what = "by up to {:.3g} m".format(change) if np.isfinite(change) else "(new window)"
        self.get_logger().info(f"height map {stamp} changed the terrain under request "
                               f"{request.id} {what}: replanning")
        self._submit(replace(inputs, grid=grid, grid_stamp=stamp),
                     why=f"the height map changed under it (map {stamp}, {what})")

    def _prepare_terrain(self, grid: conv.HeightGrid,
                         active: Optional[tuple[Request, Inputs]]) -> None:
        """Make the terrain of `grid` ready in the background for the window of the newest
        goal (the running request's, else the last published plan's): a goal that follows
        on that window finds its splines and envelope made (0.1 s of a new map's plan)."""
        with self._lock:
            latest = active or self._published
        if latest is None:
            return
        points, s = latest[1].window_points(), self._settings

        def prepare() -> None:
            window = common.crop_grid(grid, points, s["height_map.crop_margin"],
                                      s["height_map.crop_quantum"])
            self._terrains.get(window, s.trial.formulation.height_map,
                               s.trial.formulation.gap_detection).prepare()

        self._prefetch.submit(prepare)

    def _run_prefetch(self, request: Request) -> None:
        try:
            request.payload()
        except Exception as error:  # noqa: BLE001 - ahead of time only: the goal will say it
            self.get_logger().debug(f"the new map's terrain was not prepared ahead: {error}")

    def _on_replan_timer(self) -> None:
        """Replan the latest goal (the running request's, else the last published plan's) from
        the latest start and map, when a replan is due and replan.max_rate allows: latest
        wins, since whatever arrived meanwhile is in the node's latest inputs."""
        if not self._accepting or not self._configured:
            return
        settings = self._settings
        now = self.get_clock().now().nanoseconds
        with self._lock:
            why = self._replan_due
            if why is None or (self._last_replan_ns is not None and
                               now - self._last_replan_ns < 1e9 / settings["replan.max_rate"]):
                return
            self._replan_due = None
            base = (self._active[1] if self._active is not None
                    else self._published[1] if self._published is not None else None)
            if base is None:
                return  # no goal yet
            start_stamp = self._odometry_stamp if self._start is not None else None
            warm, along = self._warm(settings, start_stamp)
            inputs = replace(base, settings=settings, grid=self._grid, grid_stamp=self._grid_stamp,
                             start=self._start, start_stamp=start_stamp, warm=warm,
                             warm_along=along)
            if base.same_request(inputs):
                return  # nothing it depends on moved
            self._last_replan_ns = now
        request = self._submit(inputs, why=f"a replan ({why})")
        self._status("replanning", f"request {request.id}: the goal of {inputs.goal_stamp} "
                     f"from {why}", request=request.id, goal_stamp=inputs.goal_stamp)

    def _terrain_change(self, inputs: Inputs, grid: conv.HeightGrid) -> float:
        """The largest terrain change (m) between the request's map and `grid` in the window
        the request plans on (inf if it planned without a map or the window differs)."""
        if inputs.grid is None:
            return float("inf")
        if inputs.grid is grid:
            return 0.0
        s = inputs.settings
        return terrain_change(inputs.grid, grid, inputs.window_points(),
                              s["height_map.crop_margin"], s["height_map.crop_quantum"])

    def _submit(self, inputs: Inputs, why: str) -> Request:
        """Queue a request (latest wins); it becomes the newest unfinished one."""
        with self._lock:
            request = self._worker.submit(inputs, why=why)
            self._active = (request, inputs)
        return request

    def _on_odometry(self, msg: Odometry) -> None:
        if self._inactive("odometry"):
            return
        settings = self._settings
        stamp = conv.stamp_key(msg.header.stamp)
        try:
            start = common.odometry_in_planning_frame(msg, settings)
            common.check_odometry(start, stamp, self._odometry_stamp,
                                  self.get_clock().now().nanoseconds,
                                  settings["odometry.max_future"])
        except conv.MessageError as error:
            self.get_logger().warning(f"odometry refused: {error}",
                                      throttle_duration_sec=settings["log_throttle"])
            self._status("failed", f"odometry refused: {error}; keeping the previous start",
                         input="odom", odom_stamp="{}.{:09d}".format(*stamp))
            return
        with self._lock:
            self._start, self._odometry_stamp = start, stamp
            if settings["replan.on_odometry"]:
                self._replan_due = "odometry {}.{:09d}".format(*stamp)

    def _warm(self, settings: Settings, start_stamp: Optional[tuple[int, int]]
              ) -> tuple[Optional[Plan], float]:
        """The plan a new request starts from (``warm_start``; the planner uses it only for a
        schedule of its structure, else the task's guess) and how far along it (s) a start
        stamped `start_stamp` lies: the time since that plan's stamp (its start state's time,
        :meth:`plan_stamp`), so that its solution is shifted in time (0 without an odometry
        start, or for one stamped before the plan). Called under the lock."""
        if not settings["warm_start"]:
            return None, 0.0
        if start_stamp is None or self._last_plan_start is None:
            return self._last_plan, 0.0
        along = (conv.key_ns(start_stamp) - conv.key_ns(self._last_plan_start)) * 1e-9
        return self._last_plan, max(0.0, along)

    def _on_goal(self, msg: PoseStamped) -> None:
        if self._inactive("goal"):
            return
        settings = self._settings
        self._record(self._goal_topic, msg)
        goal_stamp = "{}.{:09d}".format(*conv.stamp_key(msg.header.stamp))
        try:
            reason = common.check_frame(msg.header.frame_id, settings["frame_id"], "goal")
            if reason:
                raise conv.MessageError(reason)
            goal, orientation = conv.goal_from_pose(msg, settings["quaternion_tolerance"])
        except conv.MessageError as error:
            self.get_logger().warning(f"goal refused: {error}")
            self._status("failed", f"goal refused: {error}", input="goal_pose",
                         goal_stamp=goal_stamp)
            return
        with self._lock:
            start_stamp = self._odometry_stamp if self._start is not None else None
            warm, along = self._warm(settings, start_stamp)
            inputs = Inputs(settings, goal, orientation, self._grid, self._grid_stamp, self._start,
                            goal_stamp, start_stamp, conv.stamp_key(msg.header.stamp), warm,
                            along)
            active = self._active
            published = self._published
        if active is not None and not active[0].stop.is_set() and active[1].same_request(inputs):
            # goal policy: the same goal again does not restart the solve that answers it
            self._status("ignored", f"identical to request {active[0].id}, which is still "
                         "running or waiting: its outcome answers this goal too",
                         input="goal_pose", goal_stamp=goal_stamp, same_as=active[0].id)
            return
        if active is None and published is not None and published[1].same_request(inputs):
            # ... nor re-solve the plan already published for it (nothing it depends on moved)
            self._status("ignored", f"identical to request {published[0].id}, whose plan "
                         f"(plan_stamp {published[2]}) is the latest and answers this goal too",
                         input="goal_pose", goal_stamp=goal_stamp, same_as=published[0].id,
                         plan_stamp=published[2])
            return
        goal_text = ", ".join(f"{v:.3f}" for v in goal)
        request = self._submit(inputs, why="a newer goal")
        terrain = (f"height map {inputs.grid_stamp}" if inputs.grid is not None
                   else f"the terrain of default_task '{settings['default_task']}' (no height map)")
        self.get_logger().info(f"goal ({goal_text}) received: request {request.id} on {terrain}")

    # -- planning (worker thread) ---------------------------------------------------------------
    def _superseded(self, request: Request) -> None:
        self._status("preempted", "superseded by a newer request before it started",
                     request=request.id, goal_stamp=request.payload.goal_stamp)

    def build_task(self, inputs: Inputs) -> Task:
        """The core task of one request: default task + parameters + inputs."""
        s = inputs.settings
        data = dict(s.base)
        if inputs.start is not None:
            data["initial"] = {"com": inputs.start.com.tolist(),
                               "velocity": inputs.start.velocity.tolist(),
                               "orientation": inputs.start.orientation.tolist(),
                               "angular_velocity": inputs.start.angular_velocity.tolist()}
        points = inputs.window_points()
        terrain = s.default_terrain
        if inputs.grid is not None:
            common.require_on_map(inputs.grid, {"initial.com": points[0], "goal.com": points[1]},
                                  s.trial.formulation.height_map.map_margin)
            window = common.crop_grid(inputs.grid, points,
                                      s["height_map.crop_margin"], s["height_map.crop_quantum"])
            terrain = self._terrains.get(window, s.trial.formulation.height_map,
                                         s.trial.formulation.gap_detection)
        goal = inputs.goal.copy()
        if goal[2] == 0.0:  # "stand there": nominal height above the terrain
            goal[2] = float(terrain.height(goal[None, :2])[0]) + s.trial.robot.nominal_height
        data["goal"] = {"com": goal.tolist(), "rest": s["goal.rest"], "max_tilt": s["goal.max_tilt"]}
        if s["use_goal_orientation"]:
            data["goal"]["orientation"] = inputs.goal_orientation.tolist()
        return task_from_dict(data, name="goal", terrain=terrain)

    def _solve(self, request: Request) -> None:
        try:
            self._solve_request(request)
        finally:
            # what a failed or preempted request built goes to the disk cache's worker too
            # (a published plan's structures went before its final status)
            self._planner.store_pending()
            with self._lock:
                if self._active is not None and self._active[0] is request:
                    self._active = None

    def _solve_request(self, request: Request) -> None:
        inputs: Inputs = request.payload
        about = {"request": request.id, "goal_stamp": inputs.goal_stamp, **self._map_used(inputs),
                 "terrain": (f"height map {inputs.grid_stamp}" if inputs.grid is not None else
                             f"default_task '{inputs.settings['default_task']}' (no height map "
                             "received)")}
        if request.protected:
            about["protected"] = (f"true: {self._worker.max_preemptions} requests in a row were "
                                  "preempted, this one finishes (max_preemptions)")
        goal = ", ".join(f"{v:.3f}" for v in inputs.goal)
        try:
            task = self.build_task(inputs)
            goal = ", ".join(f"{v:.3f}" for v in task.goal.com)
            self._status("solving", f"planning to ({goal})", **about)
            plan = self._planner.plan(task, stop=request.stop, store=False,
                                      warm_start=inputs.warm, warm_along=inputs.warm_along)
        except HopperPlannerError as error:
            if request.stop.is_set():  # preempted before anything was solved
                self._status("preempted", f"stopped for {request.stopped_by}", **about)
            else:
                self.get_logger().warning(f"request {request.id} failed: {error}")
                self._status("failed", str(error), **about)
            return
        except Exception as error:  # never let the worker die; say what happened
            self.get_logger().error(traceback.format_exc())
            self._status("failed", f"internal error: {error!r}", **about)
            return
        stats = plan.solver
        values = {**about, "ipopt_status": stats.status,
                  "iterations": stats.iterations, "build_time_s": f"{stats.build_time_s:.4f}",
                  "build_source": stats.build_source,
                  "solve_time_s": f"{stats.solve_time_s:.4f}",
                  "warm_start": "true" if stats.warm_start else "false",
                  "warm_shift_s": f"{stats.warm_shift_s:.4f}",
                  "hessian": stats.hessian,
                  "max_violation": f"{stats.max_violation:.3g}"}
        if plan.schedule is not None:
            report = plan.schedule
            k = report.knots_per_phase
            values.update(steps=report.steps,
                          knots_per_phase=k if isinstance(k, int) else "/".join(map(str, k)),
                          schedule="automatic" if report.automatic else "as given",
                          schedule_tries="; ".join(a.line() for a in report.attempts))
        if request.stop.is_set() and not stats.success:
            self._status("preempted", f"stopped for {request.stopped_by}", **values)
            return
        if request.stop.is_set():
            self._status("preempted", f"finished, but stopped for {request.stopped_by}; not "
                         "published", **values)
            return
        if not stats.success:
            self.get_logger().warning(f"request {request.id} failed: {stats.message}")
            self._status("failed", stats.message, **values)
            return
        note = self._map_note(inputs, values)
        stamp = self.publish_plan(task, plan, inputs)
        values["plan_stamp"] = f"{stamp.sec}.{stamp.nanosec:09d}"
        with self._lock:
            self._published = (request, inputs, values["plan_stamp"])
            self._last_plan, self._last_plan_start = plan, conv.stamp_key(stamp)
        values["duration_s"] = f"{plan.t[-1]:.4f}"
        # a structure new to the disk cache: its worker process is started (returns at once)
        self._planner.store_pending()
        values["library"] = self._planner.library_state
        text = f"plan to ({goal}) over {plan.t[-1]:.3f} s{note}"
        self.get_logger().info(f"request {request.id} solved in {stats.solve_time_s:.3f} s "
                               f"(build {stats.build_time_s:.3f} s, {stats.iterations} "
                               f"iterations): {text}")
        self._status("succeeded", text, **values)

    def _map_note(self, inputs: Inputs, values: dict[str, Any]) -> str:
        """Label a plan whose map was replaced while it was solved (values gain map_current
        and terrain_change_m); the text to append to its status message."""
        with self._lock:
            grid, stamp = self._grid, self._grid_stamp
        if grid is inputs.grid or grid is None:
            return ""
        change = self._terrain_change(inputs, grid)
        values.update(map_current=stamp, terrain_change_m=f"{change:.4g}")
        if change <= inputs.settings["height_map.replan_threshold"]:
            return f" (map {stamp} arrived meanwhile; the terrain under it is unchanged)"
        return (f", solved on map {inputs.grid_stamp}: the terrain under it changed by "
                f"{change:.3g} m on map {stamp} (published under the progress guarantee; "
                "the replan on the new map follows)")

    @staticmethod
    def _map_used(inputs: Inputs) -> dict[str, str]:
        """The status value naming the height map a request plans on (none: default_task)."""
        return {"map_stamp": inputs.grid_stamp} if inputs.grid_stamp is not None else {}

    def plan_stamp(self, inputs: Inputs) -> Time:
        """The time of the start state the plan was made from: the odometry's stamp, else (the
        configured start) the goal's, else now — nudged by nanoseconds past the stamp of a recent
        plan it equals (two goals from one start): the simulator pairs a plan's messages by it."""
        key = inputs.start_stamp or (inputs.goal_time if inputs.goal_time != (0, 0) else None)
        ns = (conv.key_ns(key) if key is not None
              else self.get_clock().now().nanoseconds)
        with self._lock:
            while ns in self._recent_plan_ns:
                ns += 1
            self._recent_plan_ns.append(ns)
        return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def publish_plan(self, task: Task, plan: Plan, inputs: Inputs):
        """Publish every output with one stamp and frame, in outputs.ORDER; returns the stamp
        (:meth:`plan_stamp`)."""
        s = inputs.settings
        header = Header(stamp=self.plan_stamp(inputs), frame_id=s["frame_id"])
        makers = outputs.plan_message_makers(
            task, plan, header, outputs.OutputOptions.from_values(s.values),
            {"goal_stamp": inputs.goal_stamp, **self._map_used(inputs)})
        for name in outputs.ORDER:  # each published as soon as it is made
            self._emit(self._pubs[name], makers[name]())
        return header.stamp

    # -- lifecycle ------------------------------------------------------------------------------
    @property
    def worker(self) -> LatestWorker:
        return self._worker

    def destroy_node(self) -> None:
        self._close(timeout=self._settings["solver.max_wall_time"] + 5.0)
        super().destroy_node()


class LifecyclePlannerNode(PlannerNode, LifecycleNode):
    """planner_node as a managed node (``planner_node --lifecycle``), for a lifecycle manager
    such as Nav2's: unconfigured it has only its parameters and lifecycle services;
    configure checks the parameters and makes the planner, publishers and subscriptions;
    activate takes inputs and publishes; deactivate stops the running solve (its final status
    still goes out), then publishes nothing and ignores inputs; cleanup drops everything made
    by configure (map, start, caches); shutdown ends it from any state."""

    MANAGED = True

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._apply_settings(common.parameter_values(self, NODE))
            self._open()
        except HopperPlannerError as error:
            self.get_logger().error(f"configure failed: {error}")
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._accepting = self._publishing = True
        self.get_logger().info("active: taking goals, maps and odometry")
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._accepting = False
        self._worker.cancel("the node was deactivated")
        self._worker.wait_idle(self._settings["shutdown_timeout"])
        self._publishing = False
        self.get_logger().info("inactive: inputs ignored, nothing published")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._close(self._settings["shutdown_timeout"])
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._accepting = False
        self._close(self._settings["shutdown_timeout"])
        return TransitionCallbackReturn.SUCCESS


LIFECYCLE_FLAG = "--lifecycle"


def main(args: Optional[list[str]] = None) -> None:
    """``planner_node [--lifecycle] [--ros-args ...]``."""
    argv = list(sys.argv if args is None else args)
    managed = LIFECYCLE_FLAG in argv
    argv = [a for a in argv if a != LIFECYCLE_FLAG]
    common.run_node(LifecyclePlannerNode if managed else PlannerNode, argv)


if __name__ == "__main__":
    main()
