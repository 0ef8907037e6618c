"""Dense, time-sampled motion between the knots, for a tracking controller (``~/plan_dense``).

The knots carry the discrete trajectory and, through the discrete Legendre transforms
(integrators.knot_velocities / knot_angular_velocities), the velocity at every knot. Between
knots k and k+1 (step h, s = t - t_k in [0, h]) the motion is sampled as

- CoM: the quintic through (c_k, v_k, a_k) and (c_{k+1}, v_{k+1}, a_{k+1}), a_k = f_k/m - g e_z
  the knot's acceleration under the plan's force. With the ``linear`` impulse split the
  discrete Euler-Lagrange equations (12)-(13) are exact for a force linear in time, whose
  motion is a cubic with these ends: the quintic is then that cubic, and the sampled
  acceleration is f(t)/m - g e_z all along (test_dense checks it).
- Orientation: q(s) = q_k ⊗ Exp(ξ(s)) with ξ a quintic in the rotation vector, ξ(0) = 0,
  ξ(h) = Log(q_k⁻¹ ⊗ q_{k+1}) (the interval's Cayley step α_k of eq. 15), and ξ', ξ'' at both
  ends chosen so that the body rate ω = J_r(ξ) ξ' and its derivative equal the plan's
  discrete Legendre rate ω_k = I⁻¹Π_k and Euler's I⁻¹(τ_k - ω_k × I ω_k) at both knots
  (J_r: the right Jacobian of SO(3)). The Cayley step turns by asin(|ω| h) where the rate says
  |ω| h, a second-order gap of the integrator: in a fast flight (9 rad/s, h = 0.05 s, the
  somersault) the rate between knots bulges up to 6 % above ω_k to turn the step, an angular
  acceleration ripple of about ±36 rad/s² that averages to zero over each interval. Rates
  built from the orientation steps instead miss the knots' rates by 15 % in the stance
  phases, where the torque changes the rate fast; the knots' own values win.
- Foot and force: linear between knots, as the simulator and the validation take them.

Accelerations are the time derivatives of the sampled velocities (the CoM's analytically, the
body's by a central difference of the analytic rate), so positions, velocities and
accelerations are one consistent curve through the knots.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from hopper_planner import quaternion as Q
from hopper_planner.errors import HopperPlannerError
from hopper_planner.model import RobotModel
from hopper_planner.plan import Plan

if TYPE_CHECKING:
    from hopper_planner.simulation import Trajectory
    from hopper_planner.task import Task

# relative step of the central difference that gives the body's angular acceleration
_RATE_STEP = 1e-5
_SMALL_ANGLE = 1e-6  # rad: below it the SO(3) Jacobians use their series


@dataclass
class DenseMotion:
    """A plan sampled at times t; arrays over the M samples, world frame unless said."""

    t: np.ndarray                     # (M,) s from the plan's start
    com: np.ndarray                   # (M, 3) m
    velocity: np.ndarray              # (M, 3) m/s
    acceleration: np.ndarray          # (M, 3) m/s²
    quat_wxyz: np.ndarray             # (M, 4) body to world
    omega_body: np.ndarray            # (M, 3) rad/s, body frame
    angular_acceleration_body: np.ndarray  # (M, 3) rad/s², body frame
    foot: np.ndarray                  # (M, 3) m
    foot_velocity: np.ndarray         # (M, 3) m/s (of the interval the sample lies in)
    force: np.ndarray                 # (M, 3) N, contact force on the robot

    @property
    def omega_world(self) -> np.ndarray:
        """Angular velocity in the world frame, (M, 3)."""
        return Q.rotate(self.quat_wxyz, self.omega_body)

    @property
    def angular_acceleration_world(self) -> np.ndarray:
        """d/dt (R ω_body) = R ω̇_body (the ω × ω term vanishes), (M, 3)."""
        return Q.rotate(self.quat_wxyz, self.angular_acceleration_body)


def _hat(v: np.ndarray) -> np.ndarray:
    """Skew matrices (..., 3, 3) of vectors (..., 3)."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    o = np.zeros_like(x)
    return np.stack([np.stack([o, -z, y], -1), np.stack([z, o, -x], -1),
                     np.stack([-y, x, o], -1)], -2)


def right_jacobian(phi: np.ndarray) -> np.ndarray:
    """J_r(φ) = I - (1 - cos θ)/θ² [φ]× + (θ - sin θ)/θ³ [φ]×², (..., 3) -> (..., 3, 3)."""
    theta = np.linalg.norm(phi, axis=-1)[..., None, None]
    small = theta < _SMALL_ANGLE
    t = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta ** 2 / 24.0, (1.0 - np.cos(t)) / t ** 2)
    b = np.where(small, 1.0 / 6.0 - theta ** 2 / 120.0, (t - np.sin(t)) / t ** 3)
    k = _hat(phi)
    return np.eye(3) - a * k + b * (k @ k)


def right_jacobian_inverse(phi: np.ndarray) -> np.ndarray:
    """J_r(φ)⁻¹ = I + ½ [φ]× + (1/θ² - (1 + cos θ)/(2 θ sin θ)) [φ]×², (..., 3) -> (..., 3, 3)."""
    theta = np.linalg.norm(phi, axis=-1)[..., None, None]
    small = theta < _SMALL_ANGLE
    t = np.where(small, 1.0, theta)
    c = np.where(small, 1.0 / 12.0 + theta ** 2 / 720.0,
                 1.0 / t ** 2 - (1.0 + np.cos(t)) / (2.0 * t * np.sin(t)))
    k = _hat(phi)
    return np.eye(3) + 0.5 * k + c * (k @ k)


def _quintic(p0, v0, a0, p1, v1, a1, h, s: np.ndarray):
    """The quintic through position, velocity and acceleration at both ends ((3,) or one row
    per sample, (M, 3)) over a step h (a number or (M,)) at s (M,) in [0, h] -> position,
    velocity, acceleration (M, 3). A cubic or quadratic motion with these ends is reproduced
    exactly (the interpolant is unique)."""
    h = np.broadcast_to(np.asarray(h, float), np.shape(s))[:, None]
    c0, c1, c2 = p0, h * v0, 0.5 * h * h * a0
    big_a, big_b, big_c = p1 - c0 - c1 - c2, h * v1 - c1 - 2.0 * c2, h * h * a1 - 2.0 * c2
    c3 = 10.0 * big_a - 4.0 * big_b + 0.5 * big_c
    c4 = -15.0 * big_a + 7.0 * big_b - big_c
    c5 = 6.0 * big_a - 3.0 * big_b + 0.5 * big_c
    u = s[:, None] / h
    pos = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))))
    vel = (c1 + u * (2 * c2 + u * (3 * c3 + u * (4 * c4 + u * 5 * c5)))) / h
    acc = (2 * c2 + u * (6 * c3 + u * (12 * c4 + u * 20 * c5))) / h ** 2
    return pos, vel, acc


def knot_accelerations(plan: Plan, robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """CoM acceleration f_k/m - g e_z and body angular acceleration
    I⁻¹(τ_k - ω_k × I ω_k), τ_k = R_kᵀ((p_k - c_k) × f_k), at every knot; (N+1, 3) each."""
    gravity = np.array([0.0, 0.0, -robot.gravity])
    inertia = np.asarray(robot.inertia_diagonal, float)
    tau = Q.rotate_inverse(plan.quat_wxyz, np.cross(plan.foot - plan.com, plan.force))
    w = plan.omega_body
    return plan.force / robot.mass + gravity, (tau - np.cross(w, inertia * w)) / inertia


def _rotation_ends(plan: Plan, angular: np.ndarray) -> tuple[np.ndarray, ...]:
    """Per interval (N): the step ξ(h) = Log(q_k⁻¹ q_{k+1}) and ξ'(0), ξ''(0), ξ'(h), ξ''(h),
    each (N, 3), so that ω = J_r(ξ) ξ' and ω̇ take the knots' values at both ends."""
    q = plan.quat_wxyz
    xi_end = Q.log(Q.multiply(Q.conjugate(q[:-1]), q[1:]))
    inverse = right_jacobian_inverse(xi_end)                           # (N, 3, 3)
    tangent = np.einsum("nij,nj->ni", inverse, plan.omega_body[1:])
    # ω̇ = J̇_r ξ' + J_r ξ'' at the end; J̇_r along ξ' by a central difference
    e = _RATE_STEP
    jac_dot = (right_jacobian(xi_end + e * tangent) - right_jacobian(xi_end - e * tangent)) / (2 * e)
    end_accel = np.einsum("nij,nj->ni", inverse,
                          angular[1:] - np.einsum("nij,nj->ni", jac_dot, tangent))
    # at s = 0, ξ = 0 and J̇_r ξ' = -½ ξ' × ξ' = 0, so ξ''(0) = ω̇_0
    return xi_end, plan.omega_body[:-1], angular[:-1], tangent, end_accel


def _body_rate(ends: tuple, k: np.ndarray, h: np.ndarray, s: np.ndarray):
    """ξ(s) and the body rate J_r(ξ) ξ' (each (M, 3)) of the samples in intervals k (M,)."""
    xi_end, d0, dd0, d1, dd1 = (e[k] for e in ends)
    xi, xi_dot, _ = _quintic(np.zeros_like(xi_end), d0, dd0, xi_end, d1, dd1, h, s)
    return xi, np.einsum("mij,mj->mi", right_jacobian(xi), xi_dot)


def sample_times(duration: float, rate: float) -> np.ndarray:
    """Times 0, 1/rate, 2/rate, ... and the end itself (M,)."""
    if not rate > 0.0 or not np.isfinite(rate):
        raise HopperPlannerError(f"dense rate must be a positive number of Hz, got {rate}")
    t = np.arange(0.0, duration, 1.0 / rate)
    return np.append(t[t < duration - 1e-9], duration)


def sample(plan: Plan, robot: RobotModel, t: np.ndarray) -> DenseMotion:
    """The plan at times t (M,) in [0, plan.t[-1]] (knot times give the knots exactly)."""
    if plan.velocity.shape != plan.com.shape:
        raise HopperPlannerError("the plan has no knot velocities (a plan read from JSON): "
                                 "dense samples need the discrete Legendre velocities")
    t = np.asarray(t, float)
    accel, angular = knot_accelerations(plan, robot)
    k = np.clip(np.searchsorted(plan.t, t, side="right") - 1, 0, plan.n_knots - 2)  # (M,)
    h = plan.dt[k]
    s = t - plan.t[k]
    com, velocity, acceleration = _quintic(plan.com[k], plan.velocity[k], accel[k],
                                           plan.com[k + 1], plan.velocity[k + 1], accel[k + 1],
                                           h, s)
    ends = _rotation_ends(plan, angular)
    xi, rate = _body_rate(ends, k, h, s)
    step = _RATE_STEP * h
    _, ahead = _body_rate(ends, k, h, s + step)
    _, behind = _body_rate(ends, k, h, s - step)
    u = (s / h)[:, None]
    return DenseMotion(
        t=t, com=com, velocity=velocity, acceleration=acceleration,
        quat_wxyz=Q.normalize(Q.multiply(plan.quat_wxyz[k], Q.exp(xi))), omega_body=rate,
        angular_acceleration_body=(ahead - behind) / (2.0 * step[:, None]),
        foot=(1 - u) * plan.foot[k] + u * plan.foot[k + 1],
        foot_velocity=(plan.foot[k + 1] - plan.foot[k]) / h[:, None],
        force=(1 - u) * plan.force[k] + u * plan.force[k + 1])


def sample_at_rate(plan: Plan, robot: RobotModel, rate: float) -> DenseMotion:
    """The plan sampled every 1/rate s from its start, and at its end."""
    return sample(plan, robot, sample_times(float(plan.t[-1]), rate))


def start_along(task: "Task", plan: Plan, seconds: float) -> "Task":
    """`task` started from `plan`'s state `seconds` into it — CoM, velocity, orientation and
    body rate of the dense motion — as after the robot moved along the plan: the task of a
    receding-horizon replan (Planner.plan's warm_start then starts it from the plan)."""
    m = sample(plan, task.robot, np.array([float(seconds)]))
    return task.replace(initial=replace(
        task.initial, com=tuple(m.com[0]), velocity=tuple(m.velocity[0]),
        orientation=tuple(Q.normalize(m.quat_wxyz[0])), angular_velocity=tuple(m.omega_body[0])))


def errors_against(t: np.ndarray, com: np.ndarray, quat_wxyz: np.ndarray,
                   reference: "Trajectory") -> tuple[np.ndarray, float]:
    """RMSE of dense CoM samples (M, 3) per axis (3,) and of the orientation angle (rad)
    against a simulated trajectory at the same times t (M,): the reference is evaluated by
    cubic Hermite interpolation of its samples (positions and velocities) and geodesic
    interpolation of its orientations."""
    j = np.clip(np.searchsorted(reference.t, t, side="right") - 1, 0, reference.t.size - 2)
    t0, t1 = reference.t[j], reference.t[j + 1]
    h = (t1 - t0)[:, None]
    u = ((t - t0) / (t1 - t0))[:, None]
    c0, c1 = reference.com[j], reference.com[j + 1]
    v0, v1 = reference.velocity[j], reference.velocity[j + 1]
    ref_com = ((2 * u**3 - 3 * u**2 + 1) * c0 + (u**3 - 2 * u**2 + u) * h * v0
               + (-2 * u**3 + 3 * u**2) * c1 + (u**3 - u**2) * h * v1)
    steps = Q.log(Q.multiply(Q.conjugate(reference.quat_wxyz[j]), reference.quat_wxyz[j + 1]))
    ref_quat = Q.multiply(reference.quat_wxyz[j], Q.exp(u * steps))
    com_rmse = np.sqrt(np.mean((com - ref_com) ** 2, axis=0))
    angle = Q.angle_between(quat_wxyz, ref_quat)
    return com_rmse, float(np.sqrt(np.mean(angle ** 2)))
