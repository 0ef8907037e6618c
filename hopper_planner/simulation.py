"""Continuous-time re-integration of a plan, independent of the optimiser's discrete equations.

The single rigid body under gravity and the plan's contact force:
    ċ = v,   m v̇ = f(t) - m g e_z,
    q̇ = ½ q ⊗ (0, ω),   I ω̇ = τ(t) - ω × I ω   (body frame, Euler's equations).
Interpolation of the plan between knots (consistent with the discretisation): the force f(t)
and the foot p(t) are linear in time between knots (the foot is fixed in contact, the force is
zero at flight and landing knots). Two torque models:
- ``foot``: τ = R(q)ᵀ((p(t) - c(t)) × f(t)) about the *simulated* CoM (the physical check);
- ``replay``: the plan's own knot torques R_kᵀ((p_k - c_k) × f_k), linear between knots.
Integration: scipy solve_ivp on each interval separately (the forcing has kinks at knots), the
quaternion renormalised at every knot, from the task's initial state.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Optional

import numpy as np
from scipy.integrate import solve_ivp

from hopper_planner import quaternion as Q
from hopper_planner.errors import BudgetExceeded
from hopper_planner.model import RobotModel
from hopper_planner.plan import Plan
from hopper_planner.options import SimulationOptions

if TYPE_CHECKING:
    from hopper_planner.task import InitialState

TorqueModel = Literal["foot", "replay"]


@dataclass
class Trajectory:
    """Simulated states at the knots and densely in between; arrays over samples."""

    t: np.ndarray           # (M,)
    com: np.ndarray         # (M, 3)
    velocity: np.ndarray    # (M, 3)
    quat_wxyz: np.ndarray   # (M, 4)
    omega_body: np.ndarray  # (M, 3)
    knot_index: np.ndarray  # (N+1,) index of each knot time in the sample arrays


def piecewise_linear(t_knots: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of knot values (N+1, d) at times t (M,) -> (M, d)."""
    return np.stack([np.interp(t, t_knots, values[:, i]) for i in range(values.shape[1])], -1)


@dataclass(frozen=True)
class Budget:
    """How long a simulation may run: until `deadline` (a time.perf_counter() value) and
    while `stop` (anything with is_set()) is not set; checked at every right-hand side."""

    deadline: Optional[float] = None
    stop: Any = None

    def check(self) -> None:
        if self.stop is not None and self.stop.is_set():
            raise BudgetExceeded("stopped")
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded("time budget exceeded")


def _rhs(robot: RobotModel, plan: Plan, knot: int, torque: TorqueModel,
         knot_torques: np.ndarray, budget: Budget = Budget()):
    inertia = robot.inertia_diagonal
    t0, t1 = plan.t[knot], plan.t[knot + 1]
    f0, f1 = plan.force[knot], plan.force[knot + 1]
    p0, p1 = plan.foot[knot], plan.foot[knot + 1]
    tau0, tau1 = knot_torques[knot], knot_torques[knot + 1]
    gravity = np.array([0.0, 0.0, -robot.gravity])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        budget.check()  # absurd forces make the adaptive steps tiny: a bounded wait, not a hang
        s = (t - t0) / (t1 - t0)
        c, v, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
        f = (1.0 - s) * f0 + s * f1
        if torque == "foot":
            p = (1.0 - s) * p0 + s * p1
            tau = Q.rotate_inverse(q, np.cross(p - c, f))
        else:
            tau = (1.0 - s) * tau0 + s * tau1
        q_dot = 0.5 * Q.multiply(q, np.concatenate([[0.0], w]))
        w_dot = (tau - np.cross(w, inertia * w)) / inertia
        return np.concatenate([v, f / robot.mass + gravity, q_dot, w_dot])

    return rhs


def simulate(robot: RobotModel, initial: "InitialState", plan: Plan, options: SimulationOptions,
             torque: TorqueModel = "foot", budget: Budget = Budget()) -> Trajectory:
    """Integrate the plan's forces from the task's initial state; BudgetExceeded when
    `budget` runs out first."""
    knot_torques = Q.rotate_inverse(plan.quat_wxyz, np.cross(plan.foot - plan.com, plan.force))
    y = np.concatenate([initial.com, initial.velocity, initial.orientation,
                        initial.angular_velocity]).astype(float)
    samples = options.samples_per_interval
    ts, ys, knot_index = [plan.t[:1]], [y[None, :]], [0]
    for k in range(plan.n_knots - 1):
        t_eval = np.linspace(plan.t[k], plan.t[k + 1], samples + 1)[1:]
        sol = solve_ivp(_rhs(robot, plan, k, torque, knot_torques, budget), (plan.t[k], plan.t[k + 1]),
                        y, method=options.method, t_eval=t_eval, rtol=options.rtol,
                        atol=options.atol)
        if not sol.success:
            raise RuntimeError(f"simulation failed on interval {k}: {sol.message}")
        states = sol.y.T
        y = states[-1].copy()
        y[6:10] /= np.linalg.norm(y[6:10])
        states[-1] = y
        ts.append(sol.t)
        ys.append(states)
        knot_index.append(knot_index[-1] + samples)
    t = np.concatenate(ts)
    states = np.concatenate(ys)
    quats = states[:, 6:10] / np.linalg.norm(states[:, 6:10], axis=1, keepdims=True)
    return Trajectory(t=t, com=states[:, 0:3], velocity=states[:, 3:6], quat_wxyz=quats,
                      omega_body=states[:, 10:13], knot_index=np.asarray(knot_index))


def hold(robot: RobotModel, trajectory: Trajectory, foot: np.ndarray, force: np.ndarray,
         duration: float, options: SimulationOptions, budget: Budget = Budget()) -> Trajectory:
    """Continue a simulated trajectory for `duration` seconds with the foot fixed at `foot`
    (3,) and the contact force held at `force` (3,), the torque about the simulated CoM: what
    happens after a plan that ends at rest, if the robot keeps pushing as it ended."""
    inertia = robot.inertia_diagonal
    gravity = np.array([0.0, 0.0, -robot.gravity])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        budget.check()
        c, v, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
        tau = Q.rotate_inverse(q, np.cross(foot - c, force))
        q_dot = 0.5 * Q.multiply(q, np.concatenate([[0.0], w]))
        w_dot = (tau - np.cross(w, inertia * w)) / inertia
        return np.concatenate([v, force / robot.mass + gravity, q_dot, w_dot])

    y0 = np.concatenate([trajectory.com[-1], trajectory.velocity[-1], trajectory.quat_wxyz[-1],
                         trajectory.omega_body[-1]])
    t0 = float(trajectory.t[-1])
    t_eval = np.linspace(t0, t0 + duration, options.samples_per_interval + 1)
    sol = solve_ivp(rhs, (t0, t0 + duration), y0, method=options.method, t_eval=t_eval,
                    rtol=options.rtol, atol=options.atol)
    if not sol.success:
        raise RuntimeError(f"simulation of the hold failed: {sol.message}")
    states = sol.y.T
    quats = states[:, 6:10] / np.linalg.norm(states[:, 6:10], axis=1, keepdims=True)
    return Trajectory(t=sol.t, com=states[:, 0:3], velocity=states[:, 3:6], quat_wxyz=quats,
                      omega_body=states[:, 10:13], knot_index=np.array([0]))


def tilt(quat: np.ndarray) -> np.ndarray:
    """Angle (rad) between the body z axis and the world vertical; (..., 4) -> (...)."""
    q = np.asarray(quat, float)
    zz = 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)
    return np.arccos(np.clip(zz, -1.0, 1.0))
