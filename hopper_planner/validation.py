"""Independent validation of a plan: re-integration metrics and feasibility checks.

Metrics (the paper's, Section III): CoM RMSE per axis between simulation and plan at the knots,
the orientation error θ = 2 arccos(|q1 · q2|) of eq. (17) at every knot and its maximum, and the
final-position error against the goal. Both torque models of :mod:`hopper_planner.simulation`
are reported; the verdict uses the physical one (forces applied at the foot).

Checks, each with its worst value and where it happens, on the plan interpolated between knots
(CoM and foot linear, orientation by slerp, force linear) at ``samples_per_interval`` points:
unilateral force and friction cone about the terrain normal; no force while the foot is off
the ground and no foot motion while it pushes (complementarity); foot on the terrain at contact
and above it in flight; kinematic box in the body frame; body box above the terrain; and the
simulated motion tracking the plan and reaching the goal.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Optional

import numpy as np

from hopper_planner import quaternion as Q
from hopper_planner.plan import Plan
from hopper_planner.options import ValidationOptions
from hopper_planner.simulation import Budget, Trajectory, hold, piecewise_linear, simulate, tilt
from hopper_planner.task import Task

_NORMAL_STEP = 1e-4  # m, central differences of the surface for its normal


@dataclass
class Check:
    """One feasibility check: passed when ``worst`` is within ``tolerance``. ``kind`` is
    ``plan`` (a property of the plan itself) or ``simulation`` (re-integration vs plan)."""

    name: str
    passed: bool
    worst: float
    tolerance: float
    time: Optional[float]
    knot: Optional[int]
    message: str
    kind: str = "plan"


@dataclass
class Metrics:
    com_rmse: np.ndarray              # (3,) m, simulation (forces at the foot) vs plan
    orientation_error: np.ndarray     # (N+1,) rad, eq. (17)
    max_orientation_error: float
    goal_error: float                 # m, simulated final CoM vs goal
    plan_goal_error: float            # m, planned final CoM vs goal
    replay_com_rmse: np.ndarray       # (3,) m, with the plan's own torques replayed
    replay_max_orientation_error: float
    final_speed: float = 0.0          # m/s, simulated CoM speed at the last knot
    final_angular_speed: float = 0.0  # rad/s, simulated body rate at the last knot
    final_tilt: float = 0.0           # rad, simulated body z axis from vertical at the last knot


@dataclass
class Verdict:
    feasible: bool
    metrics: Metrics
    checks: list[Check]
    simulated: Trajectory

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if not c.passed]

    def failed(self, kind: Optional[str] = None) -> set[str]:
        """Names of the failed checks (of one kind, if given)."""
        return {c.name for c in self.failures if kind is None or c.kind == kind}

    def summary(self) -> str:
        m = self.metrics
        head = (f"{'FEASIBLE' if self.feasible else 'INFEASIBLE'}: CoM RMSE "
                f"[{m.com_rmse[0]:.2e}, {m.com_rmse[1]:.2e}, {m.com_rmse[2]:.2e}] m, "
                f"max theta {m.max_orientation_error:.4f} rad, goal error {m.goal_error:.2e} m, "
                f"final speed {m.final_speed:.3f} m/s, angular speed "
                f"{m.final_angular_speed:.3f} rad/s, tilt {np.degrees(m.final_tilt):.2f} deg")
        return "\n".join([head] + [f"  failed {c.name}: {c.message}" for c in self.failures])


# -- interpolation of the plan --------------------------------------------------------------

@dataclass
class DenseMotion:
    """The plan between knots at M sample times."""

    t: np.ndarray         # (M,)
    interval: np.ndarray  # (M,) interval index of each sample
    com: np.ndarray       # (M, 3)
    quat: np.ndarray      # (M, 4)
    foot: np.ndarray      # (M, 3)
    force: np.ndarray     # (M, 3)
    foot_speed: np.ndarray  # (M,)


def interpolate(plan: Plan, samples: int) -> DenseMotion:
    """Sample every interval at `samples` + 1 evenly spaced points (knots included)."""
    ts, intervals, quats = [], [], []
    for k in range(plan.n_knots - 1):
        s = np.linspace(0.0, 1.0, samples + 1)
        ts.append(plan.t[k] + s * (plan.t[k + 1] - plan.t[k]))
        intervals.append(np.full(s.size, k))
        quats.append(Q.slerp(plan.quat_wxyz[k], plan.quat_wxyz[k + 1], s))
    t = np.concatenate(ts)
    interval = np.concatenate(intervals)
    speed = np.linalg.norm(np.diff(plan.foot, axis=0), axis=1) / plan.dt
    return DenseMotion(t=t, interval=interval, com=piecewise_linear(plan.t, plan.com, t),
                       quat=np.concatenate(quats), foot=piecewise_linear(plan.t, plan.foot, t),
                       force=piecewise_linear(plan.t, plan.force, t), foot_speed=speed[interval])


def surface_normals(task: Task, xy: np.ndarray) -> np.ndarray:
    """Unit normals (M, 3) of the terrain's contact surface at points (M, 2)."""
    e = _NORMAL_STEP
    dx = (task.terrain.numeric("surface", xy + [e, 0.0]) - task.terrain.numeric("surface", xy - [e, 0.0])) / (2 * e)
    dy = (task.terrain.numeric("surface", xy + [0.0, e]) - task.terrain.numeric("surface", xy - [0.0, e])) / (2 * e)
    n = np.stack([-dx, -dy, np.ones_like(dx)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


# -- checks ---------------------------------------------------------------------------------

def _check(name: str, values: np.ndarray, tolerance: float, times: np.ndarray,
           knots: Optional[np.ndarray], describe: str, upper: bool = True) -> Check:
    """Generic worst-case check: values <= tolerance (upper) or values >= -tolerance."""
    if values.size == 0:
        return Check(name, True, 0.0, tolerance, None, None, "nothing to check")
    i = int(np.argmax(values) if upper else np.argmin(values))
    worst = float(values[i])
    passed = worst <= tolerance if upper else worst >= -tolerance
    knot = int(knots[i]) if knots is not None else None
    where = f"at t = {times[i]:.3f} s" + (f" (knot {knot})" if knot is not None else "")
    return Check(name, bool(passed), worst, tolerance, float(times[i]), knot,
                 f"{describe}: worst {worst:.3g} {where}, tolerance {tolerance:.3g}")


def friction_checks(task: Task, plan: Plan, opt: ValidationOptions) -> list[Check]:
    mu = task.robot.friction_coefficient
    knots = np.arange(plan.n_knots)
    normals = surface_normals(task, plan.foot[:, :2])
    f_n = np.sum(plan.force * normals, axis=1)
    f_t = np.linalg.norm(plan.force - f_n[:, None] * normals, axis=1)
    return [
        _check("unilateral_force", -f_n, opt.force_tolerance, plan.t, knots,
               "pulling force -f.n (N)"),
        _check("friction_cone", f_t - mu * f_n * (1.0 + opt.friction_tolerance),
               opt.force_tolerance, plan.t, knots, "tangential force beyond mu f_n (N)"),
    ]


def complementarity_checks(task: Task, dense: DenseMotion, opt: ValidationOptions) -> list[Check]:
    clearance = dense.foot[:, 2] - task.terrain.height(dense.foot[:, :2])
    magnitude = np.linalg.norm(dense.force, axis=1)
    airborne = clearance > opt.contact_height_tolerance
    pushing = magnitude > opt.force_tolerance
    return [
        _check("no_force_in_flight", np.where(airborne, magnitude, 0.0), opt.force_tolerance,
               dense.t, None, "force while the foot is off the ground (N)"),
        _check("no_foot_motion_under_force", np.where(pushing, dense.foot_speed, 0.0),
               opt.foot_speed_tolerance, dense.t, None, "foot speed while it pushes (m/s)"),
    ]


def terrain_checks(task: Task, plan: Plan, dense: DenseMotion, opt: ValidationOptions) -> list[Check]:
    terrain = task.terrain
    knots = np.arange(plan.n_knots)
    contact_gap = np.abs(plan.foot[:, 2] - terrain.height(plan.foot[:, :2]))
    clearance = dense.foot[:, 2] - terrain.height(dense.foot[:, :2])
    # a standing foot is on the ground within contact_height_tolerance (foot_on_terrain); the
    # penetration bound is for the foot that moves (a foothold by a smoothed kink sits up to
    # the smoothing's few millimetres below the sharp corner, and the foot leaves from there)
    contact = np.asarray(plan.contact, bool)
    k = dense.interval
    standing = contact[k] & contact[k + 1] & (dense.foot_speed <= opt.foot_speed_tolerance)
    # ... and so is the foot within its own radius of the foothold it leaves or lands on
    radius = task.formulation.clearance.foot_radius
    for end in (k, k + 1):
        near = (np.linalg.norm(dense.foot[:, :2] - plan.foot[end, :2], axis=1) <= radius) \
            & (np.abs(dense.foot[:, 2] - plan.foot[end, 2]) <= opt.contact_height_tolerance)
        standing |= contact[end] & near
    clearance = np.where(standing, np.inf, clearance)
    corners = task.robot.body_surface_points(opt.body_face_samples)  # (P, 3)
    world = dense.com[:, None, :] + Q.rotate(dense.quat[:, None, :], corners[None, :, :])
    body_clearance = np.min(world[..., 2] - terrain.height(world[..., :2]), axis=1)
    return [
        _check("foot_on_terrain", np.where(plan.contact, contact_gap, 0.0),
               opt.contact_height_tolerance, plan.t, knots, "foot off the terrain at contact (m)"),
        _check("foot_above_terrain", clearance, opt.penetration_tolerance, dense.t, None,
               "height of the moving foot above the sharp terrain (m)", upper=False),
        _check("body_above_terrain", body_clearance, opt.penetration_tolerance, dense.t, None,
               "body box height above the sharp terrain (m)", upper=False),
    ]


def kinematic_check(task: Task, dense: DenseMotion, opt: ValidationOptions) -> Check:
    relative = Q.rotate_inverse(dense.quat, dense.foot - dense.com)
    excess = np.maximum(task.robot.box_lower - relative, relative - task.robot.box_upper)
    return _check("kinematic_box", np.max(excess, axis=1), opt.kinematic_tolerance, dense.t,
                  None, "foot outside the leg box (m)")


def tracking_checks(metrics: Metrics, plan: Plan, opt: ValidationOptions) -> list[Check]:
    knots = np.arange(plan.n_knots)
    worst_axis = int(np.argmax(metrics.com_rmse))
    orientation = _check("orientation_tracking", metrics.orientation_error,
                         opt.max_orientation_error, plan.t, knots,
                         "simulated orientation error theta, eq. (17) (rad)")
    orientation.kind = "simulation"
    return [
        Check("com_tracking", bool(np.all(metrics.com_rmse <= opt.max_com_rmse)),
              float(metrics.com_rmse[worst_axis]), opt.max_com_rmse, None, None,
              f"simulated CoM RMSE {metrics.com_rmse[worst_axis]:.3g} m along "
              f"{'xyz'[worst_axis]}, tolerance {opt.max_com_rmse:.3g}", kind="simulation"),
        orientation,
        Check("goal_reached", metrics.goal_error <= opt.max_goal_error, metrics.goal_error,
              opt.max_goal_error, float(plan.t[-1]), plan.n_knots - 1,
              f"simulated final CoM {metrics.goal_error:.3g} m from the goal, tolerance "
              f"{opt.max_goal_error:.3g}", kind="simulation"),
    ]


def compute_metrics(task: Task, plan: Plan, sim: Trajectory, replay: Trajectory) -> Metrics:
    def rmse(traj: Trajectory) -> np.ndarray:
        return np.sqrt(np.mean((traj.com[traj.knot_index] - plan.com) ** 2, axis=0))

    theta = Q.angle_between(sim.quat_wxyz[sim.knot_index], plan.quat_wxyz)
    theta_replay = Q.angle_between(replay.quat_wxyz[replay.knot_index], plan.quat_wxyz)
    goal = np.asarray(task.goal.com)
    return Metrics(com_rmse=rmse(sim), orientation_error=theta,
                   max_orientation_error=float(theta.max()),
                   goal_error=float(np.linalg.norm(sim.com[-1] - goal)),
                   plan_goal_error=float(np.linalg.norm(plan.com[-1] - goal)),
                   replay_com_rmse=rmse(replay),
                   replay_max_orientation_error=float(theta_replay.max()),
                   final_speed=float(np.linalg.norm(sim.velocity[-1])),
                   final_angular_speed=float(np.linalg.norm(sim.omega_body[-1])),
                   final_tilt=float(tilt(sim.quat_wxyz[-1])))


def terminal_checks(task: Task, plan: Plan, sim: Trajectory, opt: ValidationOptions,
                    budget: Budget = Budget()) -> list[Check]:
    """The final state the goal asks for, on the *simulated* motion: velocity and body rate at
    the last knot and, for a rest goal, the tilt and what happens after the plan — simulated on
    for ``rest_hold_time`` with the final force held, the robot must stay where it is."""
    goal, end = task.goal, float(plan.t[-1])
    last = plan.n_knots - 1
    out = []
    if goal.final_velocity is not None:
        error = float(np.linalg.norm(sim.velocity[-1] - goal.final_velocity))
        out.append(Check("final_velocity", error <= opt.max_final_speed_error, error,
                         opt.max_final_speed_error, end, last, f"simulated final CoM velocity "
                         f"{error:.3g} m/s from the goal's, tolerance {opt.max_final_speed_error}",
                         kind="simulation"))
    if goal.final_angular_velocity is not None:
        error = float(np.linalg.norm(sim.omega_body[-1] - goal.final_angular_velocity))
        out.append(Check("final_angular_velocity", error <= opt.max_final_angular_speed_error,
                         error, opt.max_final_angular_speed_error, end, last, f"simulated final "
                         f"body rate {error:.3g} rad/s from the goal's, tolerance "
                         f"{opt.max_final_angular_speed_error}", kind="simulation"))
    if goal.rest:
        lean = float(tilt(sim.quat_wxyz[-1]))
        out.append(Check("final_tilt", lean <= goal.max_tilt, lean, goal.max_tilt, end, last,
                         f"simulated final tilt {np.degrees(lean):.2f} deg, at most "
                         f"{np.degrees(goal.max_tilt):.2f} (goal.max_tilt)", kind="simulation"))
        missed = float(np.linalg.norm(sim.com[-1] - np.asarray(goal.com)))
        if missed > opt.max_goal_error:
            # a simulated end away from the plan's: the held final force then acts on a long
            # lever, spins the body and makes the integrator crawl for a verdict already lost
            out.append(Check("rest_holds", False, missed, opt.max_goal_error,
                             end + opt.rest_hold_time, None, "not simulated: the simulated end "
                             f"is {missed:.3g} m from the goal (goal_reached failed)",
                             kind="simulation"))
            return out
        after = hold(task.robot, sim, plan.foot[-1], plan.force[-1], opt.rest_hold_time,
                     opt.simulation(), budget)
        drift = float(np.max(np.linalg.norm(after.com - after.com[0], axis=1)))
        speed = float(np.max(np.linalg.norm(after.velocity, axis=1)))
        rate = float(np.max(np.linalg.norm(after.omega_body, axis=1)))
        lean = float(np.max(tilt(after.quat_wxyz)))
        held = (drift <= opt.max_rest_drift and speed <= opt.max_final_speed_error
                and rate <= opt.max_final_angular_speed_error and lean <= goal.max_tilt)
        out.append(Check("rest_holds", held, drift, opt.max_rest_drift, end + opt.rest_hold_time,
                         None, f"held {opt.rest_hold_time} s after the plan with its final force: "
                         f"CoM moves {drift:.3g} m (at most {opt.max_rest_drift}), speed up to "
                         f"{speed:.3g} m/s, rate up to {rate:.3g} rad/s, tilt up to "
                         f"{np.degrees(lean):.2f} deg", kind="simulation"))
    return out


def validate(task: Task, plan: Plan, opt: ValidationOptions,
             map_uncertainty: Optional[float] = None, budget: Budget = Budget()) -> Verdict:
    """Re-integrate `plan` from `task`'s initial state and run every check; BudgetExceeded
    when the simulations outrun `budget` (absurd forces make the integrator crawl).

    `map_uncertainty` (m): how well the map the plan was made on knows the ground — a foot
    cannot be placed closer to the truth than that, so the contact and penetration tolerances
    grow by it. Default: the task's terrain's own (zero for analytic terrain, a sensed map's
    noise allowance); a plan made on a grid and checked against the terrain the grid was
    sensed from passes the grid's."""
    if map_uncertainty is None:
        map_uncertainty = task.terrain.height_uncertainty()
    if map_uncertainty > 0.0:
        opt = dataclasses.replace(
            opt, contact_height_tolerance=opt.contact_height_tolerance + map_uncertainty,
            penetration_tolerance=opt.penetration_tolerance + map_uncertainty)
    sim = simulate(task.robot, task.initial, plan, opt.simulation(), torque="foot", budget=budget)
    replay = simulate(task.robot, task.initial, plan, opt.simulation(), torque="replay",
                      budget=budget)
    metrics = compute_metrics(task, plan, sim, replay)
    dense = interpolate(plan, opt.samples_per_interval)
    checks = (friction_checks(task, plan, opt) + complementarity_checks(task, dense, opt)
              + terrain_checks(task, plan, dense, opt) + [kinematic_check(task, dense, opt)]
              + tracking_checks(metrics, plan, opt) + terminal_checks(task, plan, sim, opt, budget))
    return Verdict(feasible=all(c.passed for c in checks), metrics=metrics, checks=checks,
                   simulated=sim)
