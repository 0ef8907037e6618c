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


def _cross(a: tuple, b: tuple) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def body_torque(q: tuple, r: tuple, f: tuple) -> tuple:
    """R(q)ᵀ (r × f): the torque of force f (3,) at lever r (3,), world frame, in the body frame
    of quaternion q (4,) — quaternion.rotate_inverse in plain floats (the right-hand side runs
    thousands of times per verdict; the array-generic version costs ~0.7 ms a call)."""
    tw = _cross(r, f)
    u = (-q[1], -q[2], -q[3])
    t = _cross(u, tw)
    t = (2.0 * t[0], 2.0 * t[1], 2.0 * t[2])
    ut = _cross(u, t)
    return (tw[0] + q[0] * t[0] + ut[0], tw[1] + q[0] * t[1] + ut[1],
            tw[2] + q[0] * t[2] + ut[2])


def rigid_body_rates(y: np.ndarray, force: tuple, torque: tuple, mass: float,
                     inertia: tuple, gravity: float) -> np.ndarray:
    """ẏ of the state y = [c, v, q (wxyz), ω] (13,) under the world force `force` (3,) and the
    body torque `torque` (3,): ċ = v, m v̇ = f - m g e_z, q̇ = ½ q ⊗ (0, ω),
    I ω̇ = τ - ω × I ω (module docstring), in plain floats; returns (13,)."""
    _, _, _, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = y.tolist()
    iw = (inertia[0] * wx, inertia[1] * wy, inertia[2] * wz)
    gyro = _cross((wx, wy, wz), iw)
    return np.array([
        vx, vy, vz,
        force[0] / mass, force[1] / mass, force[2] / mass - gravity,
        -0.5 * (qx * wx + qy * wy + qz * wz),
        0.5 * (qw * wx + qy * wz - qz * wy),
        0.5 * (qw * wy - qx * wz + qz * wx),
        0.5 * (qw * wz + qx * wy - qy * wx),
        (torque[0] - gyro[0]) / inertia[0], (torque[1] - gyro[1]) / inertia[1],
        (torque[2] - gyro[2]) / inertia[2]])


def _constants(robot: RobotModel) -> tuple[float, tuple, float]:
    """(mass, principal inertia (3,), gravity) as plain floats for rigid_body_rates."""
    return (float(robot.mass), tuple(float(i) for i in robot.inertia_diagonal),
            float(robot.gravity))


def _lerp(a: np.ndarray, b: np.ndarray, s: float) -> tuple:
    return tuple(((1.0 - s) * a + s * b).tolist())


def _rhs(robot: RobotModel, plan: Plan, knot: int, torque: TorqueModel,
         knot_torques: np.ndarray, budget: Budget = Budget()):
    mass, inertia, gravity = _constants(robot)
    t0, t1 = plan.t[knot], plan.t[knot + 1]
    f0, f1 = plan.force[knot], plan.force[knot + 1]
    p0, p1 = plan.foot[knot], plan.foot[knot + 1]
    tau0, tau1 = knot_torques[knot], knot_torques[knot + 1]

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        budget.check()  # absurd forces make the adaptive steps tiny: a bounded wait, not a hang
        s = (t - t0) / (t1 - t0)
        f = _lerp(f0, f1, s)
        if torque == "foot":
            p = _lerp(p0, p1, s)
            tau = body_torque(tuple(y[6:10].tolist()), (p[0] - y[0], p[1] - y[1], p[2] - y[2]), f)
        else:
            tau = _lerp(tau0, tau1, s)
        return rigid_body_rates(y, f, tau, mass, inertia, gravity)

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
    mass, inertia, gravity = _constants(robot)
    f = tuple(float(x) for x in force)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        budget.check()
        lever = (foot[0] - y[0], foot[1] - y[1], foot[2] - y[2])
        return rigid_body_rates(y, f, body_torque(tuple(y[6:10].tolist()), lever, f), mass,
                                inertia, gravity)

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
