"""Discrete variational mechanics of the single rigid body (Section II-C).

Translation: the forced discrete Euler-Lagrange equations (8) with the discrete Lagrangian
L_d = h [m/2 |(c_{k+1} - c_k)/h|² - (V(c_k) + V(c_{k+1}))/2], giving eq. (12) at interior knots
and eq. (13) at knot 0, with non-constant steps h_k.

Rotation: the Lie-group variational integrator on unit quaternions, q_{k+1} = q_k ⊗ α_k with
α_k = cay(β_k) (eq. 15), written with the body momenta
    P⁺(α, h) = (2/h)(α_s I α_v + α_v × I α_v)   (momentum at the start of the interval)
    P⁻(α, h) = (2/h)(α_s I α_v - α_v × I α_v)   (momentum at its end, in the end frame).
Eq. (14), corrected as ../shared/reference/NOTES.md (trap 1) says and test_integrators shows:
both half-interval impulses add to the momentum, like the translational eq. (12):
    P⁺(α_k, h_k) = P⁻(α_{k-1}, h_{k-1}) + F⁺_{k-1} + F⁻_k,
and eq. (16) at knot 0: I ω_0 + F⁻_0 = P⁺(α_0, h_0).

Discrete forces (the split of an interval's impulse between its two knots):
- ``paper``: eq. (11), F⁻ = F⁺ = h/4 (f_k + f_{k+1}); torques likewise from the knot torques
  τ_k = R_kᵀ((p_k - c_k) × f_k) in the body frame.
- ``linear``: exact when the force varies linearly in time over the interval (NOTES trap 3):
  F⁻ = h (f_k/3 + f_{k+1}/6), F⁺ = h (f_k/6 + f_{k+1}/3); torque impulses integrate the
  world torque (p - c(t)) × f(t) by Simpson's rule with the interval-midpoint CoM of that
  motion (NOTES trap 4), split the same way and expressed in the frame of the knot they act at.
  This departs from the paper's eq. (11); it is an option (``formulation.impulse_split``).
All functions take numpy arrays or CasADi symbols (see :mod:`hopper_planner.backend`).
"""
from __future__ import annotations

from typing import Any, Callable, Literal, Sequence

import numpy as np

from hopper_planner import backend as B
from hopper_planner import quaternion as Q

ImpulseSplit = Literal["paper", "linear"]
_UP = np.array([0.0, 0.0, 1.0])


def gravity_gradient(mass: float, gravity: float) -> np.ndarray:
    """∂V/∂c for V = m g z, shape (3,)."""
    return mass * gravity * _UP


def impulse_weights(h: Any, split: ImpulseSplit) -> tuple[Any, Any, Any, Any]:
    """Weights (a⁻, b⁻, a⁺, b⁺) of an interval's split, F⁻ = a⁻ f_k + b⁻ f_{k+1} and
    F⁺ = a⁺ f_k + b⁺ f_{k+1}: eq. (11) (all h/4) or the linear split (h/3, h/6; h/6, h/3).
    h is a number, an array of steps (n,) or a symbol; the one place the split's numbers live
    (the force impulses below and the initial guess's linear system use them)."""
    if split == "paper":
        quarter = h / 4.0
        return quarter, quarter, quarter, quarter
    return h / 3.0, h / 6.0, h / 6.0, h / 3.0


def force_impulses(f_a: Any, f_b: Any, h: Any, split: ImpulseSplit) -> tuple[Any, Any]:
    """Left and right discrete forces (F⁻_k, F⁺_k) of one interval from its knot forces (3,)."""
    a_l, b_l, a_r, b_r = impulse_weights(h, split)
    if split == "paper":  # eq. (11): one impulse (f_k + f_{k+1}) h/4 on both sides
        half = B.scale(B.stack([a + b for a, b in zip(B.split(f_a, 3), B.split(f_b, 3))]),
                       a_l, 3)
        return half, half
    left = B.stack([a_l * a + b_l * b for a, b in zip(B.split(f_a, 3), B.split(f_b, 3))])
    right = B.stack([a_r * a + b_r * b for a, b in zip(B.split(f_a, 3), B.split(f_b, 3))])
    return left, right


def _sub(a: Any, b: Any) -> Any:
    return B.stack([x - y for x, y in zip(B.split(a, 3), B.split(b, 3))])


def _add(*vectors: Any) -> Any:
    return B.stack([sum(parts) for parts in zip(*[B.split(v, 3) for v in vectors])])


def translational_momentum_before(mass: float, gravity: float, c_prev: Any, c: Any,
                                  h_prev: Any, right_prev: Any) -> Any:
    """p⁻_k = m (c_k - c_{k-1})/h_{k-1} - h_{k-1}/2 ∂V/∂c + F⁺_{k-1}: momentum arriving at k."""
    grad = gravity_gradient(mass, gravity)
    return B.stack([mass * (b - a) / h_prev - h_prev / 2.0 * gz + fp for a, b, gz, fp in
                    zip(B.split(c_prev, 3), B.split(c, 3), grad, B.split(right_prev, 3))])


def translational_momentum_after(mass: float, gravity: float, c: Any, c_next: Any,
                                 h: Any, left: Any) -> Any:
    """p⁺_k = m (c_{k+1} - c_k)/h_k + h_k/2 ∂V/∂c - F⁻_k: momentum leaving k (from eq. 9)."""
    grad = gravity_gradient(mass, gravity)
    return B.stack([mass * (b - a) / h + h / 2.0 * gz - fm for a, b, gz, fm in
                    zip(B.split(c, 3), B.split(c_next, 3), grad, B.split(left, 3))])


def body_momentum_after(inertia: Sequence[float], alpha: Any, h: Any) -> Any:
    """P⁺(α, h) = (2/h)(α_s I α_v + α_v × I α_v), the body momentum at the interval's start."""
    s, x, y, z = B.split(alpha, 4)
    v = B.stack([x, y, z])
    i_v = B.diag_mul(inertia, v)
    return B.scale(_add(B.scale(i_v, s, 3), B.cross(v, i_v)), 2.0 / h, 3)


def body_momentum_before(inertia: Sequence[float], alpha: Any, h: Any) -> Any:
    """P⁻(α, h) = (2/h)(α_s I α_v - α_v × I α_v), the body momentum at the interval's end."""
    s, x, y, z = B.split(alpha, 4)
    v = B.stack([x, y, z])
    i_v = B.diag_mul(inertia, v)
    return B.scale(_sub(B.scale(i_v, s, 3), B.cross(v, i_v)), 2.0 / h, 3)


def midpoint_com(c_a: Any, c_b: Any, f_a: Any, f_b: Any, h: Any, mass: float,
                 gravity: float) -> Any:
    """CoM at the interval midpoint for a force linear in time: chord midpoint - h²/16 (a_a + a_b)."""
    out = []
    for i, (ca_, cb_, fa, fb) in enumerate(zip(B.split(c_a, 3), B.split(c_b, 3),
                                              B.split(f_a, 3), B.split(f_b, 3))):
        accel_sum = (fa + fb) / mass - 2.0 * gravity * _UP[i]
        out.append((ca_ + cb_) / 2.0 - h * h / 16.0 * accel_sum)
    return B.stack(out)


def torque_impulses(q_a: Any, q_b: Any, c_a: Any, c_b: Any, p_a: Any, p_b: Any, f_a: Any,
                    f_b: Any, h: Any, mass: float, gravity: float,
                    split: ImpulseSplit) -> tuple[Any, Any]:
    """Rotational discrete forces of one interval: F⁻ in body frame k, F⁺ in body frame k+1.

    The contact force f acts at the foot p; the torque about the CoM is (p - c) × f.
    """
    tau_a = B.cross(_sub(p_a, c_a), f_a)  # world frame
    tau_b = B.cross(_sub(p_b, c_b), f_b)
    if split == "paper":  # eq. (14) with τ_k = R_kᵀ((p_k - c_k) × f_k), split as eq. (11)
        body_a = Q.rotate_inverse(q_a, tau_a)
        body_b = Q.rotate_inverse(q_b, tau_b)
        half = B.scale(_add(body_a, body_b), impulse_weights(h, split)[0], 3)
        return half, half
    c_mid = midpoint_com(c_a, c_b, f_a, f_b, h, mass, gravity)
    p_mid = B.scale(_add(p_a, p_b), 0.5, 3)
    f_mid = B.scale(_add(f_a, f_b), 0.5, 3)
    tau_mid = B.cross(_sub(p_mid, c_mid), f_mid)
    left = B.scale(_add(tau_a, B.scale(tau_mid, 2.0, 3)), h / 6.0, 3)   # ∫(1 - s/h) τ ds
    right = B.scale(_add(B.scale(tau_mid, 2.0, 3), tau_b), h / 6.0, 3)  # ∫(s/h) τ ds
    return Q.rotate_inverse(q_a, left), Q.rotate_inverse(q_b, right)


# --- numpy helpers: recover knot velocities from a discrete trajectory, march it forward -----

def knot_velocities(mass: float, gravity: float, com: np.ndarray, dt: np.ndarray,
                    left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """CoM velocity at every knot from the discrete Legendre transforms; com (N+1, 3),
    dt (N,), left/right force impulses (N, 3) -> (N+1, 3)."""
    n = dt.shape[0]
    out = np.empty((n + 1, 3))
    # the backend's components carry the knots as a batch dimension: one call for all
    out[:n] = translational_momentum_after(mass, gravity, com[:-1], com[1:], dt, left) / mass
    out[n] = translational_momentum_before(mass, gravity, com[n - 1], com[n], dt[n - 1],
                                           right[n - 1]) / mass
    return out


def knot_angular_velocities(inertia: np.ndarray, alpha: np.ndarray, dt: np.ndarray,
                            left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Body angular velocity at every knot, I⁻¹ Π_k; alpha (N, 4), dt (N,), impulses (N, 3)
    -> (N+1, 3). Π_k = P⁺(α_k) - F⁻_k, and Π_N = P⁻(α_{N-1}) + F⁺_{N-1} at the last knot."""
    n = dt.shape[0]
    out = np.empty((n + 1, 3))
    out[:n] = (body_momentum_after(inertia, alpha, dt) - left) / inertia  # batched over knots
    out[n] = (body_momentum_before(inertia, alpha[n - 1], dt[n - 1]) + right[n - 1]) / inertia
    return out


def march_translation(mass: float, gravity: float, c0: np.ndarray, v0: np.ndarray,
                      dt: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Solve eqs. (13) then (12) forward for c_1..c_N given impulses; -> (N+1, 3)."""
    n = dt.shape[0]
    com = np.empty((n + 1, 3))
    com[0] = c0
    momentum = mass * np.asarray(v0, dtype=float)
    grad = gravity_gradient(mass, gravity)
    for k in range(n):
        # p⁺_k = momentum  =>  c_{k+1} = c_k + h/m (momentum - h/2 ∂V + F⁻_k)
        com[k + 1] = com[k] + dt[k] / mass * (momentum - dt[k] / 2.0 * grad + left[k])
        momentum = translational_momentum_before(mass, gravity, com[k], com[k + 1], dt[k],
                                                 right[k])
    return com


def solve_cayley_step(inertia: np.ndarray, momentum: np.ndarray, h: float,
                      tol: float, max_iter: int) -> np.ndarray:
    """β with P⁺(cay(β), h) = momentum, by Newton's method with a finite-difference Jacobian."""
    beta = h * momentum / inertia / 4.0  # small-angle start: α_v ≈ hω/2, β ≈ α_v/2
    eps = 1e-7
    for _ in range(max_iter):
        residual = body_momentum_after(inertia, Q.cayley(beta), h) - momentum
        if np.max(np.abs(residual)) < tol:
            return beta
        jac = np.empty((3, 3))
        for j in range(3):
            step = np.zeros(3)
            step[j] = eps
            jac[:, j] = (body_momentum_after(inertia, Q.cayley(beta + step), h) - momentum
                         - residual) / eps
        beta = beta - np.linalg.solve(jac, residual)
    raise RuntimeError("solve_cayley_step did not converge")


def march_rotation(inertia: np.ndarray, q0: np.ndarray, omega0: np.ndarray, dt: np.ndarray,
                   left_impulse: Callable[[int, np.ndarray], np.ndarray],
                   right_impulse: Callable[[int, np.ndarray], np.ndarray],
                   tol: float = 1e-13, max_iter: int = 50) -> np.ndarray:
    """March eqs. (16) and corrected (14) forward; -> quaternions (N+1, 4).

    left_impulse(k, q_k) gives F⁻_k in body frame k; right_impulse(k, q_{k+1}) gives F⁺_k in
    body frame k+1.
    """
    n = dt.shape[0]
    quats = np.empty((n + 1, 4))
    quats[0] = q0
    momentum = inertia * np.asarray(omega0, dtype=float)  # Π_0 = I ω_0
    for k in range(n):
        beta = solve_cayley_step(inertia, momentum + left_impulse(k, quats[k]), dt[k], tol,
                                 max_iter)
        alpha = Q.cayley(beta)
        quats[k + 1] = Q.multiply(quats[k], alpha)
        momentum = body_momentum_before(inertia, alpha, dt[k]) + right_impulse(k, quats[k + 1])
    return quats


def energy(mass: float, gravity: float, inertia: np.ndarray, com: np.ndarray,
           velocity: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Total mechanical energy per knot; com, velocity, omega (M, 3) -> (M,)."""
    return (0.5 * mass * np.sum(velocity ** 2, axis=-1) + mass * gravity * com[..., 2]
            + 0.5 * np.sum(inertia * omega ** 2, axis=-1))
