"""Tiny array backend shim: the same formula serves numpy arrays and CasADi symbols.

Every function of the mechanics (quaternions, Cayley map, discrete forces, integrator residuals)
is written once on *components*; these helpers split a vector into components and stack them
back, choosing numpy or CasADi by the type of the input. Numpy inputs may carry leading batch
dimensions: a quaternion array of shape (..., 4) gives components of shape (...).
"""
from __future__ import annotations

from typing import Any, Sequence

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def is_symbolic(*values: Any) -> bool:
    """True when any value is a CasADi matrix (SX, MX or DM)."""
    return any(isinstance(v, _CASADI_TYPES) for v in values)


def split(vector: Any, n: int) -> list[Any]:
    """Components of a length-n vector: CasADi (n, 1) or numpy (..., n)."""
    if is_symbolic(vector):
        return [vector[i] for i in range(n)]
    array = np.asarray(vector, dtype=float)
    if array.shape[-1] != n:
        raise ValueError(f"expected a trailing dimension of {n}, got shape {array.shape}")
    return [array[..., i] for i in range(n)]


def stack(components: Sequence[Any]) -> Any:
    """Inverse of :func:`split`: a CasADi column or a numpy array of shape (..., n)."""
    if is_symbolic(*components):
        return ca.vertcat(*components)
    return np.stack(np.broadcast_arrays(*[np.asarray(c, dtype=float) for c in components]), axis=-1)


def sqrt(value: Any) -> Any:
    return ca.sqrt(value) if is_symbolic(value) else np.sqrt(value)


def minimum(a: Any, b: Any) -> Any:
    """Elementwise min of a number/array/CasADi expression and another."""
    return ca.fmin(a, b) if is_symbolic(a, b) else np.minimum(a, b)


def dot(a: Any, b: Any, n: int = 3) -> Any:
    """Inner product of two length-n vectors (batched for numpy)."""
    return sum(x * y for x, y in zip(split(a, n), split(b, n)))


def cross(a: Any, b: Any) -> Any:
    """Cross product of two 3-vectors (batched for numpy)."""
    ax, ay, az = split(a, 3)
    bx, by, bz = split(b, 3)
    return stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def scale(vector: Any, factor: Any, n: int) -> Any:
    """vector * factor, with factor a scalar or a batch of scalars of shape (...)."""
    return stack([c * factor for c in split(vector, n)])


def diag_mul(diagonal: Sequence[float], vector: Any) -> Any:
    """diag(diagonal) @ vector for a 3-vector (principal-axis inertia)."""
    return stack([d * c for d, c in zip(diagonal, split(vector, 3))])
