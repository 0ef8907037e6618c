"""Unit quaternions and the Cayley map: the Lie-group side of the rotational dynamics.

Conventions (used everywhere in the package):
- Hamilton quaternions ordered [w, x, y, z]; a quaternion maps body to world coordinates.
- The orientation advances by a *body-frame* increment: q_{k+1} = q_k ⊗ α_k with α_k = cay(β_k),
  eq. (15) of the paper, so that |β| = tan(θ/4) for a turn of θ.
Functions accept numpy arrays of shape (..., 4) / (..., 3) or CasADi column vectors.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from hopper_planner import backend as B


def multiply(p: Any, q: Any) -> Any:
    """Hamilton product p ⊗ q; shapes (..., 4) -> (..., 4)."""
    pw, px, py, pz = B.split(p, 4)
    qw, qx, qy, qz = B.split(q, 4)
    return B.stack([
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    ])


def conjugate(q: Any) -> Any:
    """Inverse of a unit quaternion; shape (..., 4)."""
    w, x, y, z = B.split(q, 4)
    return B.stack([w, -x, -y, -z])


def rotate(q: Any, v: Any) -> Any:
    """R(q) v: a body-frame 3-vector expressed in the world frame; q (..., 4), v (..., 3)."""
    w, x, y, z = B.split(q, 4)
    u = B.stack([x, y, z])
    t = B.scale(B.cross(u, v), 2.0, 3)
    return B.stack([a + w * b + c for a, b, c in zip(B.split(v, 3), B.split(t, 3),
                                                     B.split(B.cross(u, t), 3))])


def rotate_inverse(q: Any, v: Any) -> Any:
    """R(q)ᵀ v: a world-frame 3-vector expressed in the body frame."""
    return rotate(conjugate(q), v)


def cayley(beta: Any) -> Any:
    """Cayley map, eq. (15): β ∈ R³ -> unit quaternion [2/(1+βᵀβ) - 1, 2β/(1+βᵀβ)]."""
    b1, b2, b3 = B.split(beta, 3)
    s = 2.0 / (1.0 + b1 * b1 + b2 * b2 + b3 * b3)
    return B.stack([s - 1.0, s * b1, s * b2, s * b3])


def cayley_inverse(alpha: Any) -> Any:
    """β with cay(β) = α, defined for α_s > -1 (turns under π): β = α_v / (1 + α_s)."""
    w, x, y, z = B.split(alpha, 4)
    return B.stack([x / (1.0 + w), y / (1.0 + w), z / (1.0 + w)])


def half_turn(alpha: Any) -> Any:
    """The quaternion of half the rotation of unit quaternion α (α_s > -1): (1 + α)/|1 + α|,
    i.e. the slerp midpoint of the identity and α."""
    w, x, y, z = B.split(alpha, 4)
    norm = B.sqrt((1.0 + w) ** 2 + x * x + y * y + z * z)
    return B.stack([(1.0 + w) / norm, x / norm, y / norm, z / norm])


def from_axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Unit quaternion of a turn by `angle` (rad) about `axis` (3,), returned with shape (4,)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2.0)], np.sin(angle / 2.0) * axis])


def angle_between(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Orientation error of eq. (17), θ = 2 arccos(|q1 · q2|); shapes (..., 4) -> (...)."""
    d = np.abs(np.sum(np.asarray(q1) * np.asarray(q2), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


def rotation_angle(q: np.ndarray) -> np.ndarray:
    """Angle of the turn a unit quaternion represents, in [0, π]; (..., 4) -> (...)."""
    return angle_between(q, np.array([1.0, 0.0, 0.0, 0.0]))


def normalize(q: np.ndarray) -> np.ndarray:
    """Numpy quaternion(s) (..., 4) scaled to unit norm."""
    q = np.asarray(q, dtype=float)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def log(q: np.ndarray) -> np.ndarray:
    """Rotation vector (axis * angle) of unit quaternion(s) (..., 4) -> (..., 3), angle in [-π, π]."""
    q = normalize(q)
    q = np.where(q[..., :1] < 0.0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(s > 1e-12, angle / s, 2.0)
    return v * factor


def exp(rotvec: np.ndarray) -> np.ndarray:
    """Unit quaternion(s) of rotation vector(s) (..., 3) -> (..., 4)."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(rotvec, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(angle > 1e-12, np.sin(angle / 2.0) / angle, 0.5)
    return np.concatenate([np.cos(angle / 2.0), rotvec * factor], axis=-1)


def slerp(q1: np.ndarray, q2: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Geodesic interpolation q1 ⊗ exp(s log(q1⁻¹ ⊗ q2)); q1, q2 (4,), s (M,) -> (M, 4)."""
    relative = log(multiply(conjugate(q1), q2))
    steps = np.asarray(s, dtype=float)[:, None] * relative[None, :]
    return multiply(np.broadcast_to(q1, steps.shape[:-1] + (4,)), exp(steps))


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix R(q) (..., 3, 3) of numpy quaternion(s) (..., 4)."""
    eye = np.eye(3)
    columns = [rotate(q, np.broadcast_to(eye[i], np.shape(q)[:-1] + (3,))) for i in range(3)]
    return np.stack(columns, axis=-1)
