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

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from hopper_planner import quaternion as Q
from hopper_planner.errors import HopperPlannerError
from hopper_planner.model import RobotModel
from hopper_planner.plan import Plan

if TYPE_CHECKING:
    from hopper_planner.simulation import Trajectory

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
    """J_r(φ)⁻¹ = I + ½ [φ]× + (1/θ² - (1 + cos θ)/(2 θ sin θ)) [φ]×², (3,) -> (3, 3)."""
    theta = float(np.linalg.norm(phi))
    k = _hat(phi)
    if theta < _SMALL_ANGLE:
        c = 1.0 / 12.0 + theta ** 2 / 720.0
    else:
        c = 1.0 / theta ** 2 - (1.0 + np.cos(theta)) / (2.0 * theta * np.sin(theta))
    return np.eye(3) + 0.5 * k + c * (k @ k)


def _quintic(p0, v0, a0, p1, v1, a1, h: float, s: np.ndarray):
    """The quintic through position, velocity and acceleration at both ends (each (3,)) at
    s (M,) in [0, h] -> position, velocity, acceleration (M, 3). A cubic or quadratic motion
    with these ends is reproduced exactly (the interpolant is unique)."""
    c0, c1, c2 = p0, h * v0, 0.5 * h * h * a0
    big_a, big_b, big_c = p1 - c0 - c1 - c2, h * v1 - c1 - 2.0 * c2, h * h * a1 - 2.0 * c2
    c3 = 10.0 * big_a - 4.0 * big_b + 0.5 * big_c
    c4 = -15.0 * big_a + 7.0 * big_b - big_c
    c5 = 6.0 * big_a - 3.0 * big_b + 0.5 * big_c
    u = (s / h)[:, None]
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


@dataclass(frozen=True)
class _RotationCurve:
    """ξ(s) on one interval: the quintic in the rotation vector from 0 to the step
    Log(q_k⁻¹ q_{k+1}), its end derivatives mapped from the knot rates through J_r."""

    xi_end: np.ndarray     # (3,)
    ends: tuple            # (ξ'(0), ξ''(0), ξ'(h), ξ''(h)), each (3,)
    h: float

    @classmethod
    def of(cls, q0, q1, w0, w1, dw0, dw1, h: float) -> "_RotationCurve":
        xi_end = Q.log(Q.multiply(Q.conjugate(q0), q1))
        inverse = right_jacobian_inverse(xi_end)
        tangent = inverse @ w1
        # ω̇ = J̇_r ξ' + J_r ξ'' at the end; J̇_r along ξ' by a central difference
        e = _RATE_STEP
        jac_dot = (right_jacobian(xi_end + e * tangent) - right_jacobian(xi_end - e * tangent)) / (2 * e)
        # at s = 0, ξ = 0 and J̇_r ξ' = -½ ξ' × ξ' = 0, so ξ''(0) = ω̇_0
        return cls(xi_end, (w0, dw0, tangent, inverse @ (dw1 - jac_dot @ tangent)), h)

    def rate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ξ(s) (M, 3) and the body rate J_r(ξ) ξ' (M, 3)."""
        d0, dd0, d1, dd1 = self.ends
        xi, xi_dot, _ = _quintic(np.zeros(3), d0, dd0, self.xi_end, d1, dd1, self.h, s)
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
    k_of = np.clip(np.searchsorted(plan.t, t, side="right") - 1, 0, plan.n_knots - 2)
    m = t.size
    out = {name: np.zeros((m, 3)) for name in ("com", "velocity", "acceleration", "omega_body",
                                               "angular_acceleration_body", "foot",
                                               "foot_velocity", "force")}
    quat = np.zeros((m, 4))
    for k in np.unique(k_of):
        idx = np.flatnonzero(k_of == k)
        h = float(plan.t[k + 1] - plan.t[k])
        s = t[idx] - plan.t[k]
        out["com"][idx], out["velocity"][idx], out["acceleration"][idx] = _quintic(
            plan.com[k], plan.velocity[k], accel[k], plan.com[k + 1], plan.velocity[k + 1],
            accel[k + 1], h, s)
        curve = _RotationCurve.of(plan.quat_wxyz[k], plan.quat_wxyz[k + 1], plan.omega_body[k],
                                  plan.omega_body[k + 1], angular[k], angular[k + 1], h)
        xi, rate = curve.rate(s)
        step = _RATE_STEP * h
        _, ahead = curve.rate(s + step)
        _, behind = curve.rate(s - step)
        quat[idx] = Q.multiply(np.broadcast_to(plan.quat_wxyz[k], (idx.size, 4)), Q.exp(xi))
        out["omega_body"][idx] = rate
        out["angular_acceleration_body"][idx] = (ahead - behind) / (2.0 * step)
        u = (s / h)[:, None]
        out["foot"][idx] = (1 - u) * plan.foot[k] + u * plan.foot[k + 1]
        out["foot_velocity"][idx] = (plan.foot[k + 1] - plan.foot[k]) / h
        out["force"][idx] = (1 - u) * plan.force[k] + u * plan.force[k + 1]
    return DenseMotion(t=t, quat_wxyz=Q.normalize(quat), **out)


def sample_at_rate(plan: Plan, robot: RobotModel, rate: float) -> DenseMotion:
    """The plan sampled every 1/rate s from its start, and at its end."""
    return sample(plan, robot, sample_times(float(plan.t[-1]), rate))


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
