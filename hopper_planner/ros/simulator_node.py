"""simulator_node: re-integrates the planner's published plan and forces and says whether the
plan is physically right. It knows only the messages (plan, forces, height map) and its own
robot parameters; the start state is the plan's first point. See msg_docs/simulator_node.md.
"""
from __future__ import annotations

import threading
import time
import traceback
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from hopper_planner import dense
from hopper_planner.errors import BudgetExceeded, HopperPlannerError, TerrainError
from hopper_planner.ros import common
from hopper_planner.ros import conversions as conv
from hopper_planner.ros import outputs
from hopper_planner.ros.stamped import StampedStore
from hopper_planner.ros.worker import LatestWorker, Request
from hopper_planner.task import Task, task_from_dict
from hopper_planner.simulation import Budget
from hopper_planner.validation import validate

NODE = "simulator_node"
KEPT = outputs.PLANS_REMEMBERED  # plan_info and dense messages remembered (by plan stamp)


@dataclass
class Settings:
    values: dict[str, Any]
    base: dict[str, Any]
    trial: Task

    def __getitem__(self, name: str) -> Any:
        return self.values[name]


def load_settings(values: dict[str, Any]) -> Settings:
    if not values["frame_id"]:
        raise HopperPlannerError("frame_id: must not be empty")
    for name in ("contact_speed", "rest_speed", "crop_margin", "budget", "plan_info_wait",
                 "robot_tolerance") + common.PROCESS_PARAMETERS:
        if not values[name] > 0:
            raise HopperPlannerError(f"{name}: must be > 0")
    base = common.task_data(common.base_task_data(values["default_task"]), values)
    return Settings(values=values, base=base, trial=task_from_dict(base, name="default"))


class SimulatorNode(common.SettingsNode):
    def __init__(self, **kwargs: Any):
        super().__init__(NODE, load_settings, **kwargs)
        self._plans: dict[tuple[int, int], MultiDOFJointTrajectory] = {}
        self._forces: dict[tuple[int, int], JointTrajectory] = {}
        self._infos: StampedStore[dict[str, str]] = StampedStore(KEPT)  # plan_info values
        self._dense: StampedStore[MultiDOFJointTrajectory] = StampedStore(KEPT)
        self._grid: Optional[conv.HeightGrid] = None
        self._grid_version = 0
        self._terrains = common.TerrainCache(2)
        latched = common.latched()
        self._pub_verdict = self.create_publisher(DiagnosticArray, "~/verdict", common.latched(10))
        self._pub_path = self.create_publisher(Path, "~/simulated_path", latched)
        self.create_subscription(MultiDOFJointTrajectory, self._settings["plan_topic"],
                                 self._on_plan, latched)
        self.create_subscription(JointTrajectory, self._settings["forces_topic"],
                                 self._on_forces, latched)
        self.create_subscription(DiagnosticArray, self._settings["plan_info_topic"],
                                 self._on_info, common.latched(10))
        self.create_subscription(MultiDOFJointTrajectory, self._settings["plan_dense_topic"],
                                 lambda m: self._dense.put(conv.stamp_key(m.header.stamp), m),
                                 latched)
        common.subscribe_height_map(
            self, self._on_height_map,
            lambda reason: self.get_logger().warning(f"height map refused: {reason}"),
            lambda: self._settings.trial.formulation.height_map.max_input_bytes)
        self.get_logger().info(f"validating plans from {self._settings['plan_topic']} with robot "
                               f"mass {self._settings.trial.robot.mass} kg, frame "
                               f"'{self._settings['frame_id']}'")
        self._worker = LatestWorker(self._validate, lambda request: None, name="simulator-worker")

    def _on_height_map(self, msg: Any) -> None:
        settings = self._settings
        try:
            grid = common.read_height_map(msg, settings["frame_id"],
                                          settings.trial.formulation.height_map)
        except (conv.MessageError, TerrainError) as error:
            self.get_logger().warning(f"height map refused: {error}")
            return
        with self._lock:
            self._grid, self._grid_version = grid, self._grid_version + 1

    def _on_info(self, msg: DiagnosticArray) -> None:
        self._infos.put(conv.stamp_key(msg.header.stamp), conv.status_values(msg))

    def _on_plan(self, msg: MultiDOFJointTrajectory) -> None:
        self._pair(conv.stamp_key(msg.header.stamp), plan=msg)

    def _on_forces(self, msg: JointTrajectory) -> None:
        self._pair(conv.stamp_key(msg.header.stamp), forces=msg)

    def _pair(self, key: tuple[int, int], plan=None, forces=None) -> None:
        """Plan and forces of one plan share a stamp; validate when both have arrived."""
        with self._lock:
            if plan is not None:
                self._plans = {key: plan}
            if forces is not None:
                self._forces = {key: forces}
            if key not in self._plans or key not in self._forces:
                return
            payload = (self._plans.pop(key), self._forces.pop(key), self._grid,
                       self._grid_version, self._settings)
        self._worker.submit(payload)

    def _validate(self, request: Request) -> None:
        trajectory, forces, grid, version, settings = request.payload
        header = Header(stamp=trajectory.header.stamp, frame_id=settings["frame_id"])
        info = self._infos.get(conv.stamp_key(header.stamp), settings["plan_info_wait"],
                               request.stop)
        if info is None:
            robot_check = (f"not checked: no plan_info for this plan within "
                           f"{settings['plan_info_wait']} s")
        else:
            mismatch = conv.robot_mismatch(info, settings.trial.robot, settings["robot_tolerance"])
            if mismatch:
                text = "; ".join(mismatch)
                self.get_logger().warning(f"plan made for another robot: {text}")
                self._publish_verdict(header, "ERROR", "cannot validate: the plan was made for "
                                      f"another robot: {text}", {"robot_check": "FAILED: " + text})
                return
            robot_check = "ok: the plan was made for this robot"
        try:
            plan = conv.plan_from_messages(trajectory, forces, settings["contact_speed"])
            task = self._task_for(plan, grid, version, settings)
            if plan.n_knots < 2:
                raise HopperPlannerError("a plan needs at least two knots")
            budget = Budget(time.perf_counter() + settings["budget"], request.stop)
            verdict = validate(task, plan, task.validation, budget=budget)
        except BudgetExceeded as error:
            reason = (f"budget exceeded ({settings['budget']} s)" if "time" in str(error)
                      else "stopped")
            self.get_logger().warning(f"cannot validate the plan stamped "
                                      f"{header.stamp.sec}.{header.stamp.nanosec:09d}: {reason}")
            self._publish_verdict(header, "ERROR", f"cannot validate: {reason}", {})
            return
        except (HopperPlannerError, conv.MessageError, RuntimeError) as error:
            self._publish_verdict(header, "ERROR", f"cannot validate: {error}", {})
            return
        except Exception as error:  # the node keeps running whatever arrives
            self.get_logger().error(traceback.format_exc())
            self._publish_verdict(header, "ERROR", f"internal error: {error!r}", {})
            return
        sim = verdict.simulated
        self._pub_path.publish(conv.path_message(sim.com, sim.quat_wxyz, sim.t, header))
        summary = verdict.summary().splitlines()[0]
        dense_values, dense_ok = self._dense_check(header, sim, task, settings, request.stop)
        self.get_logger().info(f"plan {header.stamp.sec}.{header.stamp.nanosec:09d}: {summary}"
                               f"; dense plan: {dense_values['dense_check']}")
        self._publish_verdict(header, "OK" if verdict.feasible and dense_ok else "ERROR", summary,
                              {**outputs.verdict_values(verdict), "robot_check": robot_check,
                               **dense_values})

    def _dense_check(self, header: Header, sim: Any, task: Task, settings: Settings,
                     stop: threading.Event) -> tuple[dict[str, str], bool]:
        """The plan's ~/plan_dense against the re-integrated motion at the dense times: CoM
        and orientation RMSE, within the task's max_com_rmse and max_orientation_error (the
        knots' own tolerances). Not checked (and not failed) when no dense plan came."""
        msg = self._dense.get(conv.stamp_key(header.stamp), settings["plan_info_wait"], stop)
        if msg is None:
            return {"dense_check": f"not checked: no dense plan within "
                                   f"{settings['plan_info_wait']} s"}, True
        try:
            t, com, quat = conv.dense_from_trajectory(msg)
        except conv.MessageError as error:
            return {"dense_check": f"FAILED: {error}"}, False
        if t[0] < sim.t[0] - 1e-9 or t[-1] > sim.t[-1] + 1e-9:
            return {"dense_check": "FAILED: the dense plan's times leave the plan's"}, False
        com_rmse, angle_rmse = dense.errors_against(t, com, quat, sim)
        opt = task.validation
        ok = bool(np.all(com_rmse <= opt.max_com_rmse)) and angle_rmse <= opt.max_orientation_error
        text = (f"{'ok' if ok else 'FAILED'}: {t.size} points, CoM RMSE "
                f"{np.array2string(com_rmse, precision=3)} m (at most {opt.max_com_rmse}), "
                f"orientation RMSE {angle_rmse:.3g} rad (at most {opt.max_orientation_error})")
        return {"dense_check": text, "dense_points": str(t.size),
                "dense_com_rmse_m": ",".join(f"{v:.6g}" for v in com_rmse),
                "dense_orientation_rmse_rad": f"{angle_rmse:.6g}"}, ok

    def _task_for(self, plan, grid, version, settings: Settings) -> Task:
        data = dict(settings.base)
        data["initial"] = {"com": plan.com[0].tolist(), "velocity": plan.velocity[0].tolist(),
                           "orientation": plan.quat_wxyz[0].tolist(),
                           "angular_velocity": plan.omega_body[0].tolist()}
        # the simulated end must match the end the plan claims; a plan that claims to stop is
        # also simulated on after its end (goal.rest), to see that it stays stopped
        still = max(np.linalg.norm(plan.velocity[-1]), np.linalg.norm(plan.omega_body[-1]))
        data["goal"] = dict(settings.base.get("goal", {}), com=plan.com[-1].tolist())
        if still <= settings["rest_speed"]:
            data["goal"]["rest"] = True
        else:
            data["goal"].update(rest=False, velocity=plan.velocity[-1].tolist(),
                                angular_velocity=plan.omega_body[-1].tolist())
        terrain = settings.trial.terrain
        if grid is not None:
            window = common.crop_grid(grid, np.concatenate([plan.com[:, :2], plan.foot[:, :2]]),
                                      settings["crop_margin"], settings["crop_margin"])
            terrain = self._terrains.get(window, settings.trial.formulation.height_map,
                                         settings.trial.formulation.gap_detection)
        return task_from_dict(data, name="message", terrain=terrain)

    def _publish_verdict(self, header: Header, state: str, message: str, values: dict) -> None:
        common.publish_unless_shut_down(self, self._pub_verdict, conv.status_array(
            header, outputs.VERDICT_NAME, state, message, values))

    def destroy_node(self) -> None:
        self._worker.shutdown(timeout=30.0)
        super().destroy_node()


def main(args: Optional[list[str]] = None) -> None:
    common.run_node(SimulatorNode, args)


if __name__ == "__main__":
    main()
