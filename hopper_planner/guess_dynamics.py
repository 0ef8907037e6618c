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

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from hopper_planner.integrators import impulse_weights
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


def translational_system(task: Task, dt: np.ndarray) -> tuple[sparse.csr_matrix, np.ndarray]:
    """Eqs. (12)-(13) and the goal rows as the affine map A z + r0 of z = (c_1..c_N, f at the
    contact-set knots), each vector (3,) in turn: A (3R, 3(N+M)) and r0 (3R,) for R vector
    rows. The three axes do not couple, so A = A₁ ⊗ I₃ with A₁ the one-axis coefficients."""
    ph, r = task.phases, task.robot
    n, m, g = ph.n_intervals, r.mass, r.gravity
    contact = list(ph.contact_set)
    column = {k: n + i for i, k in enumerate(contact)}  # force columns of A₁ by knot
    a, b, a2, b2 = impulse_weights(np.asarray(dt, float), task.formulation.impulse_split)
    up = np.array([0.0, 0.0, 1.0])
    rows: list[dict[int, float]] = []
    consts: list[np.ndarray] = []

    def position(row: dict[int, float], const: np.ndarray, k: int, weight: float) -> np.ndarray:
        if k == 0:  # c_0 is the initial state, not a variable
            return const + weight * np.asarray(task.initial.com, float)
        row[k - 1] = row.get(k - 1, 0.0) + weight
        return const

    def force(row: dict[int, float], k: int, weight: float) -> None:
        if k in column:  # no force off the contact set
            row[column[k]] = row.get(column[k], 0.0) + weight

    def after(row, const, k, sign):  # sign * p⁺_k / m
        const = position(row, const, k + 1, sign / dt[k])
        const = position(row, const, k, -sign / dt[k])
        force(row, k, -sign * a[k] / m)
        force(row, k + 1, -sign * b[k] / m)
        return const + sign * dt[k] / 2.0 * g * up

    def before(row, const, k, sign):  # sign * p⁻_k / m
        const = position(row, const, k, sign / dt[k - 1])
        const = position(row, const, k - 1, -sign / dt[k - 1])
        force(row, k - 1, sign * a2[k - 1] / m)
        force(row, k, sign * b2[k - 1] / m)
        return const - sign * dt[k - 1] / 2.0 * g * up

    row: dict[int, float] = {}  # eq. (13): v_0 - p⁺_0 / m
    consts.append(after(row, np.asarray(task.initial.velocity, float), 0, -1.0))
    rows.append(row)
    for k in range(1, n):  # eq. (12): (p⁻_k - p⁺_k) / m
        row = {}
        const = before(row, np.zeros(3), k, 1.0)
        consts.append(after(row, const, k, -1.0))
        rows.append(row)
    row = {}
    consts.append(position(row, -np.asarray(task.goal.com, float), n, 1.0))
    rows.append(row)
    if task.goal.final_velocity is not None:
        row = {}
        consts.append(before(row, -np.asarray(task.goal.final_velocity, float), n, 1.0))
        rows.append(row)
    if task.goal.rest:  # f_N = m g e_z
        row = {}
        force(row, n, 1.0 / r.weight)
        consts.append(-up)
        rows.append(row)
    i = [j for j, row in enumerate(rows) for _ in row]
    cols = [c for row in rows for c in row]
    vals = [v for row in rows for v in row.values()]
    one_axis = sparse.csr_matrix((vals, (i, cols)), shape=(len(rows), n + len(contact)))
    return sparse.kron(one_axis, sparse.identity(3), format="csr"), np.concatenate(consts)


def _solve(task: Task, sketch: np.ndarray, dt: np.ndarray, force_weight: float,
           legs) -> tuple[np.ndarray, np.ndarray]:
    ph, r = task.phases, task.robot
    n = ph.n_intervals
    contact = list(ph.contact_set)
    a, r0 = translational_system(task, dt)
    b = -r0
    # objective 1/2 zᵀ H z - zᵀ h: positions to the sketch, forces (in m g) to the weight and,
    # given legs, their component across the leg to zero (heavily: no torque)
    blocks = [sparse.identity(3 * n)]
    for k in contact:
        across = np.zeros((3, 3)) if legs is None else np.eye(3) - np.outer(legs[k], legs[k])
        blocks.append((force_weight * np.eye(3) + 100.0 * force_weight * across) / r.weight ** 2)
    h_mat = sparse.block_diag(blocks, format="csc")
    h_vec = np.concatenate([sketch[1:].ravel()] + [force_weight * np.array([0.0, 0.0, 1.0])
                                                   / r.weight for _ in contact])
    kkt = sparse.bmat([[h_mat, a.T], [a, None]], format="csc")
    size = a.shape[1]
    solution = spsolve(kkt, np.concatenate([h_vec, b]))[:size]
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
