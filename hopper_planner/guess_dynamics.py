"""A dynamically consistent CoM motion for the initial guess: the nearest motion to a kinematic
sketch that satisfies the translational equations exactly.

With the knot durations and the contact schedule fixed, eqs. (12)-(13) — with the task's
impulse split — are *linear* in the CoM positions c_1..c_N and the contact forces at the
contact-set knots (zero elsewhere). So is the goal: c_N = c_f, a final velocity by the discrete
Legendre transform, and at rest f_N = m g e_z. The guess is the equality-constrained least
squares problem

    minimise  Σ_k |c_k - sketch_k|²/2 + w Σ_stance (|f_k/mg - e_z|² + 100 |f_k⊥|²)/2
    subject to those equations,

solved through its sparse KKT system. Flights come out ballistic, stances push as needed, and
the NLP starts with its translational residuals at zero instead of metres per second.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from hopper_planner import integrators as I
from hopper_planner.task import Task


def consistent_com(task: Task, sketch: np.ndarray, dt: np.ndarray, feet: np.ndarray,
                   force_weight: float, rounds: int) -> tuple[np.ndarray, np.ndarray]:
    """(com (N+1, 3), force (N+1, 3)) nearest the sketched com (N+1, 3) that satisfy the
    translational dynamics for durations dt (N,); force is zero off the contact set.

    First with the forces only drawn to the weight; then `rounds` times also drawn (strongly)
    to the leg of the previous round — from the foot (feet (N+1, 3)) to the CoM — so that
    they exert as little torque about the CoM as the dynamics allow (a telescopic leg: the
    rotational equations then nearly hold too, unless an orientation target turns the body)."""
    com, force = _solve(task, sketch, dt, force_weight, None)
    for _ in range(rounds):
        legs = com - feet
        legs /= np.maximum(np.linalg.norm(legs, axis=1, keepdims=True), 1e-9)
        com, force = _solve(task, sketch, dt, force_weight, legs)
    return com, force


def _solve(task: Task, sketch: np.ndarray, dt: np.ndarray, force_weight: float,
           legs) -> tuple[np.ndarray, np.ndarray]:
    ph, r = task.phases, task.robot
    n = ph.n_intervals
    contact = list(ph.contact_set)
    c_sym = ca.SX.sym("c", 3, n)
    f_sym = ca.SX.sym("f", 3, len(contact))
    c = [ca.DM(task.initial.com)] + [c_sym[:, k] for k in range(n)]
    index = {k: i for i, k in enumerate(contact)}
    f = [f_sym[:, index[k]] if k in index else ca.DM.zeros(3, 1) for k in range(n + 1)]
    split = task.formulation.impulse_split
    left, right = zip(*[I.force_impulses(f[k], f[k + 1], dt[k], split) for k in range(n)])
    m, g = r.mass, r.gravity
    rows = [ca.DM(task.initial.velocity) - I.translational_momentum_after(
        m, g, c[0], c[1], dt[0], left[0]) / m]
    for k in range(1, n):  # eq. (12)
        rows.append((I.translational_momentum_before(m, g, c[k - 1], c[k], dt[k - 1], right[k - 1])
                     - I.translational_momentum_after(m, g, c[k], c[k + 1], dt[k], left[k])) / m)
    rows.append(c[n] - ca.DM(task.goal.com))
    if task.goal.final_velocity is not None:
        rows.append(I.translational_momentum_before(m, g, c[n - 1], c[n], dt[n - 1], right[n - 1]) / m
                    - ca.DM(task.goal.final_velocity))
    if task.goal.rest:
        rows.append(f[n] / r.weight - ca.DM([0.0, 0.0, 1.0]))
    z = ca.veccat(c_sym, f_sym)
    residual = ca.vertcat(*rows)
    # objective 1/2 zᵀ H z - zᵀ h: positions to the sketch, forces (in m g) to the weight and,
    # given legs, their component across the leg to zero (heavily: no torque)
    blocks, targets = [sparse.identity(3 * n)], [sketch[1:].ravel()]
    for k in contact:
        across = np.zeros((3, 3)) if legs is None else np.eye(3) - np.outer(legs[k], legs[k])
        blocks.append((force_weight * np.eye(3) + 100.0 * force_weight * across) / r.weight ** 2)
        targets.append(np.linalg.solve(blocks[-1], force_weight * np.array([0, 0, 1.0]) / r.weight)
                       if legs is None else None)
    h_mat = sparse.block_diag(blocks, format="csc")
    h_vec = np.concatenate([targets[0]] + [force_weight * np.array([0.0, 0.0, 1.0]) / r.weight
                                           for _ in contact])
    jacobian = ca.Function("jacobian", [z], [ca.jacobian(residual, z), residual])
    a_dm, r0 = jacobian(np.zeros(z.shape[0]))
    a = sparse.csc_matrix(a_dm.sparse())
    b = -np.asarray(r0).ravel()
    kkt = sparse.bmat([[h_mat, a.T], [a, None]], format="csc")
    solution = spsolve(kkt, np.concatenate([h_vec, b]))[:z.shape[0]]
    if not np.all(np.isfinite(solution)):
        return sketch, np.zeros_like(sketch)
    com = np.vstack([task.initial.com, solution[:3 * n].reshape(n, 3)])
    force = np.zeros((n + 1, 3))
    for i, k in enumerate(contact):
        force[k] = solution[3 * n + 3 * i: 3 * n + 3 * i + 3]
    return com, force


def cone_gains(task: Task, force: np.ndarray, normals: np.ndarray, tangents: np.ndarray
               ) -> np.ndarray:
    """Friction-cone gains γ (4,) per force (M, 3) in terrain frames (n (M, 3), t1, t2 stacked
    as tangents (M, 2, 3)): the balanced decomposition f = m g Σ γ_i (n ± μ t), each γ_i in
    [0, γ_max] (a force outside the cone is pulled back into it)."""
    mu, weight, top = task.robot.friction_coefficient, task.robot.weight, task.robot.force_gain_max
    out = np.zeros((force.shape[0], 4))
    for j in range(force.shape[0]):
        fw = force[j] / weight
        s = max(float(fw @ normals[j]), 1e-3)
        u, v = float(fw @ tangents[j, 0]) / mu, float(fw @ tangents[j, 1]) / mu
        scale = min(1.0, s / max(abs(u) + abs(v), 1e-12))  # inside the friction pyramid
        u, v = u * scale, v * scale
        a = min(max((s + abs(v) - abs(u)) / 2, abs(u)), max(s - abs(v), abs(u)))
        out[j] = [(a + u) / 2, (a - u) / 2, (s - a + v) / 2, (s - a - v) / 2]
    return np.clip(out, 0.0, top)
