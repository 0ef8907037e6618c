"""An independent numpy writing of the paper's constraints, to check plans without the solver.

Everything here is recomputed from a Plan's knot arrays (t, com, quat, foot, force) and the
task's numbers, with its own quaternion and cross-product code and the *sharp* terrain (finite
differences of ``terrain.height`` for slopes): nothing goes through CasADi, the formulation or
:mod:`hopper_planner.integrators`. A mistake made the same way in both places is what a round
trip would hide; this module is the second way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UP = np.array([0.0, 0.0, 1.0])


# -- quaternions, written again --------------------------------------------------------------

def qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product of two (4,) quaternions [w, x, y, z]."""
    w1, v1, w2, v2 = p[0], p[1:], q[0], q[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def qconj(q: np.ndarray) -> np.ndarray:
    return np.concatenate([[q[0]], -q[1:]])


def rotmat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (4,), body to world."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_vector(q: np.ndarray) -> np.ndarray:
    """Axis times angle (3,) of a unit quaternion (4,), angle in [0, π]."""
    q = q if q[0] >= 0 else -q
    s = np.linalg.norm(q[1:])
    return q[1:] * (2 * np.arctan2(s, q[0]) / s if s > 1e-12 else 2.0)


def slerp_half(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """The geodesic midpoint of two unit quaternions (same hemisphere)."""
    if q1 @ q2 < 0:
        q2 = -q2
    m = q1 + q2
    return m / np.linalg.norm(m)


# -- dynamics: eqs. (12)-(16) -----------------------------------------------------------------

def _impulses(task, plan):
    m, g = task.robot.mass, task.robot.gravity
    c, q, p, f, h = plan.com, plan.quat_wxyz, plan.foot, plan.force, plan.dt
    split = task.formulation.impulse_split
    lf, rf, lt, rt = [], [], [], []
    for k in range(h.size):
        if split == "paper":  # eq. (11) for forces and torques alike
            lf.append(h[k] / 4 * (f[k] + f[k + 1]))
            rf.append(lf[-1])
            ta = rotmat(q[k]).T @ np.cross(p[k] - c[k], f[k])
            tb = rotmat(q[k + 1]).T @ np.cross(p[k + 1] - c[k + 1], f[k + 1])
            lt.append(h[k] / 4 * (ta + tb))
            rt.append(lt[-1])
            continue
        lf.append(h[k] * (f[k] / 3 + f[k + 1] / 6))
        rf.append(h[k] * (f[k] / 6 + f[k + 1] / 3))
        acc = (f[k] + f[k + 1]) / m - 2 * g * UP
        c_mid = (c[k] + c[k + 1]) / 2 - h[k] ** 2 / 16 * acc
        tau_mid = np.cross((p[k] + p[k + 1]) / 2 - c_mid, (f[k] + f[k + 1]) / 2)
        tau_a, tau_b = np.cross(p[k] - c[k], f[k]), np.cross(p[k + 1] - c[k + 1], f[k + 1])
        lt.append(rotmat(q[k]).T @ (h[k] / 6 * (tau_a + 2 * tau_mid)))
        rt.append(rotmat(q[k + 1]).T @ (h[k] / 6 * (2 * tau_mid + tau_b)))
    return lf, rf, lt, rt


def _p_plus(inertia, a, h):
    iv = inertia * a[1:]
    return 2.0 / h * (a[0] * iv + np.cross(a[1:], iv))


def _p_minus(inertia, a, h):
    iv = inertia * a[1:]
    return 2.0 / h * (a[0] * iv - np.cross(a[1:], iv))


def relative_rotations(plan) -> np.ndarray:
    """α_k = q_k⁻¹ ⊗ q_{k+1}, (N, 4)."""
    q = plan.quat_wxyz
    return np.array([qmul(qconj(q[k]), q[k + 1]) for k in range(plan.n_knots - 1)])


def dynamics_residuals(task, plan) -> dict[str, float]:
    """Largest residual of eqs. (13), (16), (12), (14) (corrected), scaled as the NLP scales
    them (by m and by the largest principal inertia)."""
    m, g, inertia = task.robot.mass, task.robot.gravity, task.robot.inertia_diagonal
    c, h = plan.com, plan.dt
    n = h.size
    alpha = relative_rotations(plan)
    lf, rf, lt, rt = _impulses(task, plan)
    v0, w0 = np.asarray(task.initial.velocity), np.asarray(task.initial.angular_velocity)
    return {
        "eq13": np.abs(m * v0 + m / h[0] * (c[0] - c[1]) - h[0] / 2 * m * g * UP + lf[0]).max() / m,
        "eq16": np.abs(inertia * w0 + lt[0] - _p_plus(inertia, alpha[0], h[0])).max() / inertia.max(),
        "eq12": max(np.abs(m / h[k - 1] * (c[k] - c[k - 1]) + m / h[k] * (c[k] - c[k + 1])
                           - (h[k - 1] + h[k]) / 2 * m * g * UP + rf[k - 1] + lf[k]).max()
                    for k in range(1, n)) / m,
        "eq14": max(np.abs(_p_minus(inertia, alpha[k - 1], h[k - 1]) + rt[k - 1] + lt[k]
                           - _p_plus(inertia, alpha[k], h[k])).max() for k in range(1, n))
        / inertia.max(),
    }


def final_velocities(task, plan) -> tuple[np.ndarray, np.ndarray]:
    """CoM velocity (world) and body angular velocity at the last knot from the discrete
    Legendre transform: m v_N = m (c_N - c_{N-1})/h - h/2 m g ẑ + F⁺, I ω_N = P⁻(α) + F⁺."""
    m, g, inertia = task.robot.mass, task.robot.gravity, task.robot.inertia_diagonal
    c, h = plan.com, plan.dt
    _, rf, _, rt = _impulses(task, plan)
    alpha = relative_rotations(plan)
    v = (c[-1] - c[-2]) / h[-1] - h[-1] / 2 * g * UP + rf[-1] / m
    w = (_p_minus(inertia, alpha[-1], h[-1]) + rt[-1]) / inertia
    return v, w


# -- contact: eqs. (2), (4), (j) ----------------------------------------------------------------

def terrain_frame(task, xy: np.ndarray, step: float = 1e-4):
    """Normal and tangents (t1 in the x-z plane) of the sharp terrain at xy (2,), by central
    differences (contacts stand on planar parts, where the smooth surface is the terrain)."""
    h = task.terrain.height
    hx = (h(np.array([[xy[0] + step, xy[1]]]))[0] - h(np.array([[xy[0] - step, xy[1]]]))[0]) / (2 * step)
    hy = (h(np.array([[xy[0], xy[1] + step]]))[0] - h(np.array([[xy[0], xy[1] - step]]))[0]) / (2 * step)
    n = np.array([-hx, -hy, 1.0]) / np.sqrt(1 + hx * hx + hy * hy)
    t1 = np.array([1.0, 0.0, hx]) / np.sqrt(1 + hx * hx)
    return n, t1, np.cross(n, t1)


@dataclass
class ConeUse:
    pyramid_violation: float   # max over knots of |f_t1| + |f_t2| - μ f_n, in m g
    bound_violation: float     # max over knots of the shortfall of γ ∈ [0, γ_max], in m g
    friction_use: float        # max (|f_t1| + |f_t2|) / (μ f_n) over loaded knots
    force_use: float           # max over knots of the smallest possible max_i γ_i, / γ_max


def cone_use(task, plan, load: float = 0.05) -> ConeUse:
    """Eq. (4) and bound (j) checked independently: f = m g Σ γ_i (n + μ t_i) with
    0 <= γ_i <= γ_max exists iff, with s = f_n, u = f_t1/μ, v = f_t2/μ (all / m g),
    max(|u|, s - 2γ_max + |v|) <= min(2γ_max - |u|, s - |v|)."""
    mu, w, gmax = task.robot.friction_coefficient, task.robot.weight, task.robot.force_gain_max
    pyramid, bound, friction, force = 0.0, 0.0, 0.0, 0.0
    for k in range(plan.n_knots):
        f = plan.force[k] / w
        n, t1, t2 = terrain_frame(task, plan.foot[k, :2])
        s, u, v = f @ n, f @ t1 / mu, f @ t2 / mu
        pyramid = max(pyramid, abs(f @ t1) + abs(f @ t2) - mu * s)
        bound = max(bound, max(abs(u), s - 2 * gmax + abs(v)) - min(2 * gmax - abs(u), s - abs(v)))
        if s > load:
            friction = max(friction, (abs(u) + abs(v)) / s)
        # the decomposition with the smallest largest gain: γ1,2 = (A ± u)/2, γ3,4 = (B ± v)/2,
        # A + B = s, balanced where the friction pyramid allows
        a = min(max((s + abs(v) - abs(u)) / 2, abs(u)), max(s - abs(v), abs(u)))
        force = max(force, max(a + abs(u), s - a + abs(v)) / 2 / gmax)
    return ConeUse(pyramid, max(bound, 0.0), friction, force)


def foot_on_terrain(task, plan) -> float:
    """Largest |p_z - h(p_xy)| over the knots where the foot is on the ground, eq. (2)."""
    k = plan.contact
    return float(np.max(np.abs(plan.foot[k, 2] - task.terrain.height(plan.foot[k, :2]))))


# -- limb: eqs. (3), (6) ------------------------------------------------------------------------

def box_excess(task, plan) -> tuple[float, float]:
    """(max excess over the leg box at knots, at interval midpoints) in metres; <= 0 inside.
    Midpoints: CoM and foot linear, orientation the geodesic midpoint."""
    lo, hi = task.robot.box_lower, task.robot.box_upper
    q, p, c = plan.quat_wxyz, plan.foot, plan.com

    def excess(qk, rel):
        b = rotmat(qk).T @ rel
        return float(np.max(np.maximum(lo - b, b - hi)))

    knots = max(excess(q[k], p[k] - c[k]) for k in range(plan.n_knots))
    mids = max(excess(slerp_half(q[k], q[k + 1]), (p[k] + p[k + 1] - c[k] - c[k + 1]) / 2)
               for k in range(plan.n_knots - 1))
    return knots, mids


def foot_fixed_in_contact(plan) -> float:
    """Largest foot displacement over an interval whose both ends are in contact."""
    stance = [k for k in range(plan.n_knots - 1) if plan.contact[k] and plan.contact[k + 1]]
    return float(max(np.abs(plan.foot[k + 1] - plan.foot[k]).max() for k in stance))


def force_in_flight(task, plan) -> float:
    """Largest |f| (in m g) at knots where the foot is off the ground."""
    flight = ~plan.contact
    return float(np.abs(plan.force[flight]).max() / task.robot.weight) if flight.any() else 0.0


# -- clearance against the sharp terrain, densely -----------------------------------------------

def _body_points(task, n: int = 5) -> np.ndarray:
    half = task.robot.body_half_extents
    u = np.linspace(-1.0, 1.0, n)
    a, b = np.meshgrid(u, u)
    points = []
    for axis in range(3):
        others = [i for i in range(3) if i != axis]
        for sign in (-1.0, 1.0):
            pts = np.zeros((a.size, 3))
            pts[:, axis] = sign
            pts[:, others[0]], pts[:, others[1]] = a.ravel(), b.ravel()
            points.append(pts * half)
    return np.concatenate(points)


def dense_clearance(task, plan, samples: int = 60, foot_radius: float = 0.0):
    """(min foot clearance, min body clearance, time of the foot's minimum) over `samples`
    points per interval of the interpolated motion (CoM and foot linear, orientation by
    geodesic interpolation), against the sharp terrain; the foot's clearance is measured
    against the terrain dilated horizontally by `foot_radius` (sampled on a ring)."""
    body = _body_points(task)
    ring = [np.zeros(2)] + ([foot_radius * np.array([np.cos(a), np.sin(a)])
                             for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)]
                            if foot_radius > 0 else [])
    foot_min, body_min, when = np.inf, np.inf, 0.0
    for k in range(plan.n_knots - 1):
        s = np.linspace(0.0, 1.0, samples)
        foot = plan.foot[k][None] + s[:, None] * (plan.foot[k + 1] - plan.foot[k])[None]
        com = plan.com[k][None] + s[:, None] * (plan.com[k + 1] - plan.com[k])[None]
        ground = np.max([task.terrain.height(foot[:, :2] + d) for d in ring], axis=0)
        clear = foot[:, 2] - ground
        if clear.min() < foot_min:
            foot_min, when = float(clear.min()), float(plan.t[k] + s[np.argmin(clear)] * plan.dt[k])
        q1, q2 = plan.quat_wxyz[k], plan.quat_wxyz[k + 1]
        q2 = q2 if q1 @ q2 >= 0 else -q2
        for j, sj in enumerate(s):
            qs = q1 * (1 - sj) + q2 * sj  # nlerp: same path as slerp, other parametrisation
            pts = com[j] + (rotmat(qs / np.linalg.norm(qs)) @ body.T).T
            body_min = min(body_min, float(np.min(pts[:, 2] - task.terrain.height(pts[:, :2]))))
    return foot_min, body_min, when


def dt_use(task, plan) -> tuple[float, float]:
    """(min dt - dt_min, dt_max - max dt): both >= 0 when bound (i) holds."""
    return (float(plan.dt.min() - task.schedule.dt_min), float(task.schedule.dt_max - plan.dt.max()))


def torque_magnitudes(task, plan) -> np.ndarray:
    """|(p_k - c_k) x f_k| per knot (N m): the contact torque about the CoM."""
    return np.linalg.norm(np.cross(plan.foot - plan.com, plan.force), axis=1)
