"""Discrete variational mechanics (Section II-C): conservation, exactness and convergence order.

Also settles NOTES trap 1: eq. (14) as printed (one impulse with the wrong sign, torque indices
shifted) does not converge; the corrected form converges at second order.
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hopper_planner import integrators as I
from hopper_planner import quaternion as Q

MASS, GRAVITY = 80.0, 9.81
INERTIA = np.array([1.0, 2.0, 3.0])  # asymmetric: tumbling is a real test


def steps(h: float, horizon: float) -> np.ndarray:
    """Non-constant steps around h (the formulation's dt vary per interval)."""
    n = int(round(horizon / h))
    dt = h * (1.0 + 0.3 * np.sin(np.arange(n)))
    return dt * horizon / dt.sum()


def impulses(forces: np.ndarray, dt: np.ndarray, split: str):
    pairs = [I.force_impulses(forces[k], forces[k + 1], dt[k], split) for k in range(dt.size)]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


@pytest.mark.parametrize("split", ["paper", "linear"])
def test_ballistic_flight_is_exact_with_variable_steps(split):
    dt = steps(0.05, 1.0)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    c0, v0 = np.array([0.1, -1.4, 1.1]), np.array([0.5, 1.0, 3.0])
    left, right = impulses(np.zeros((t.size, 3)), dt, split)
    com = I.march_translation(MASS, GRAVITY, c0, v0, dt, left, right)
    exact = c0 + v0 * t[:, None] - 0.5 * GRAVITY * t[:, None] ** 2 * np.array([0, 0, 1])
    assert np.max(np.abs(com - exact)) < 1e-12
    velocity = I.knot_velocities(MASS, GRAVITY, com, dt, left, right)
    assert np.max(np.abs(velocity - (v0 - GRAVITY * t[:, None] * np.array([0, 0, 1])))) < 1e-11


def test_force_free_flight_conserves_linear_momentum():
    dt = steps(0.03, 3.0)
    left, right = impulses(np.zeros((dt.size + 1, 3)), dt, "paper")
    v0 = np.array([0.3, -0.7, 2.0])
    com = I.march_translation(MASS, 0.0, np.zeros(3), v0, dt, left, right)
    velocity = I.knot_velocities(MASS, 0.0, com, dt, left, right)
    assert np.max(np.abs(velocity - v0)) < 1e-12
    with_gravity = I.march_translation(MASS, GRAVITY, np.zeros(3), v0, dt, left, right)
    horizontal = I.knot_velocities(MASS, GRAVITY, with_gravity, dt, left, right)[:, :2]
    assert np.max(np.abs(horizontal - v0[:2])) < 1e-12


def _forced_translation_error(h: float, split: str) -> float:
    """Final-position error under f(t) = A sin(w t) against the analytic solution."""
    amplitude, w, horizon = np.array([200.0, -150.0, 900.0]), 7.0, 1.0
    dt = steps(h, horizon)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    forces = amplitude * np.sin(w * t)[:, None]
    left, right = impulses(forces, dt, split)
    c0, v0 = np.zeros(3), np.array([0.0, 1.0, 0.5])
    com = I.march_translation(MASS, GRAVITY, c0, v0, dt, left, right)
    T = t[-1]
    exact = (c0 + v0 * T - 0.5 * GRAVITY * T ** 2 * np.array([0, 0, 1])
             + amplitude / MASS * (T / w - np.sin(w * T) / w ** 2))
    return float(np.linalg.norm(com[-1] - exact))


@pytest.mark.parametrize("split", ["paper", "linear"])
def test_translation_converges_at_second_order(split):
    errors = [_forced_translation_error(h, split) for h in (0.04, 0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


def test_torque_free_rotation_conserves_spatial_angular_momentum_and_bounds_energy():
    dt = steps(0.02, 40.0)
    zero = lambda k, q: np.zeros(3)  # noqa: E731
    q0 = Q.normalize(np.array([1.0, 0.2, 0.1, 0.0]))
    omega0 = np.array([0.2, 3.0, 0.3])  # near the intermediate axis: it tumbles
    quats = I.march_rotation(INERTIA, q0, omega0, dt, zero, zero)
    alpha = Q.multiply(Q.conjugate(quats[:-1]), quats[1:])
    omega = I.knot_angular_velocities(INERTIA, alpha, dt, np.zeros((dt.size, 3)),
                                      np.zeros((dt.size, 3)))
    spatial = Q.rotate(quats, INERTIA * omega)
    assert np.max(np.abs(spatial - spatial[0])) < 1e-9 * np.linalg.norm(spatial[0])
    assert np.max(np.abs(np.linalg.norm(quats, axis=1) - 1.0)) < 1e-12
    energy = 0.5 * np.sum(INERTIA * omega ** 2, axis=1)
    drift = np.abs(energy - energy[0]) / energy[0]
    assert drift.max() < 0.05  # bounded oscillation ...
    half = drift.size // 2
    assert drift[half:].max() < 2.0 * drift[:half].max() + 1e-12  # ... with no secular drift


def _body_torque(t: float) -> np.ndarray:
    return np.array([3.0 * np.sin(2.0 * t), -2.0 * np.cos(3.0 * t), 1.5])


def _reference_orientation(q0, omega0, horizon, torque_world=None):
    def rhs(t, y):
        q, w = y[:4], y[4:]
        tau = Q.rotate_inverse(q, torque_world(t)) if torque_world else _body_torque(t)
        return np.concatenate([0.5 * Q.multiply(q, np.concatenate([[0.0], w])),
                               (tau - np.cross(w, INERTIA * w)) / INERTIA])
    sol = solve_ivp(rhs, (0.0, horizon), np.concatenate([q0, omega0]), method="DOP853",
                    rtol=1e-12, atol=1e-13)
    return Q.normalize(sol.y[:4, -1])


def _rotation_error(h: float, scheme: str) -> float:
    horizon = 1.5
    q0 = Q.normalize(np.array([0.9, 0.1, -0.3, 0.2]))
    omega0 = np.array([1.0, -0.5, 2.0])
    dt = steps(h, horizon)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    tau = np.array([_body_torque(x) for x in t])
    if scheme == "corrected":  # P⁺(α_k) = P⁻(α_{k-1}) + F⁺_{k-1} + F⁻_k, both h/4 (τ_k + τ_{k+1})
        def left(k, q):
            return dt[k] / 4.0 * (tau[k] + tau[k + 1])
        right = left
    else:  # eq. (14) as printed: P⁺(α_j) = P⁻(α_{j-1}) + h_{j-1}/4 (τ_{j-2}+τ_{j-1}) - h_j/4 (τ_{j-1}+τ_j)
        def left(k, q):
            if k == 0:  # eq. (16) is fine as printed
                return dt[0] / 4.0 * (tau[0] + tau[1])
            return -dt[k] / 4.0 * (tau[k - 1] + tau[k])

        def right(k, q):
            return dt[k] / 4.0 * (tau[max(k - 1, 0)] + tau[k])
    quats = I.march_rotation(INERTIA, q0, omega0, dt, left, right)
    return float(Q.angle_between(quats[-1], _reference_orientation(q0, omega0, t[-1])))


def test_corrected_eq14_converges_at_second_order():
    errors = [_rotation_error(h, "corrected") for h in (0.04, 0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)
    assert errors[-1] < 1e-3


def test_eq14_as_printed_does_not_converge():
    errors = [_rotation_error(h, "printed") for h in (0.02, 0.01, 0.005)]
    assert min(errors) > 0.1, errors  # NOTES trap 1: it stays wrong as h shrinks


def _world_torque(t: float) -> np.ndarray:
    return np.array([2.0 * np.cos(t), 1.0, -3.0 * np.sin(2.0 * t)])


def _linear_split_rotation_error(h: float) -> float:
    """The ``linear`` split: world-frame impulses by Simpson, rotated into the knot frames."""
    horizon = 1.5
    q0 = Q.normalize(np.array([0.9, 0.1, -0.3, 0.2]))
    omega0 = np.array([1.0, -0.5, 2.0])
    dt = steps(h, horizon)
    t = np.concatenate([[0.0], np.cumsum(dt)])

    def world(k):
        a, m, b = _world_torque(t[k]), _world_torque((t[k] + t[k + 1]) / 2), _world_torque(t[k + 1])
        return dt[k] / 6.0 * (a + 2 * m), dt[k] / 6.0 * (2 * m + b)

    quats = I.march_rotation(INERTIA, q0, omega0, dt,
                             lambda k, q: Q.rotate_inverse(q, world(k)[0]),
                             lambda k, q: Q.rotate_inverse(q, world(k)[1]))
    reference = _reference_orientation(q0, omega0, t[-1], torque_world=_world_torque)
    return float(Q.angle_between(quats[-1], reference))


def test_linear_split_rotation_converges_at_second_order():
    errors = [_linear_split_rotation_error(h) for h in (0.04, 0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


def test_momentum_identity_behind_conservation():
    """R(α) P⁻(α, h) = P⁺(α, h): the body momentum carried across an interval is the same
    spatial vector, which is why torque-free motion conserves angular momentum exactly."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        alpha = Q.cayley(rng.normal(scale=0.3, size=3))
        h = rng.uniform(0.01, 0.1)
        assert np.allclose(Q.rotate(alpha, I.body_momentum_before(INERTIA, alpha, h)),
                           I.body_momentum_after(INERTIA, alpha, h))


def test_midpoint_com_is_exact_for_a_constant_force():
    """Constant force f on mass m (not 1): c(h/2) = c_a + v h/2 + a h²/8 with a = f/m - g."""
    c_a, v, f, h = np.array([0.3, -1.0, 1.1]), np.array([0.5, 1.0, 2.0]), np.array([100.0, -40.0, 500.0]), 0.07
    a = f / MASS - np.array([0.0, 0.0, GRAVITY])
    c_b = c_a + v * h + a * h * h / 2.0
    mid = I.midpoint_com(c_a, c_b, f, f, h, MASS, GRAVITY)
    assert np.allclose(mid, c_a + v * h / 2.0 + a * h * h / 8.0, atol=1e-14)


@pytest.mark.parametrize("split", ["paper", "linear"])
def test_knot_angular_velocities_under_a_constant_torque_are_exact(split):
    """Spin about the principal z axis under a constant body torque τ from ω0: ω(t) = ω0 + τ t / I_z.
    The orientation is marched by the discrete Euler-Lagrange equation P⁻(α_{k-1}) + F⁺_{k-1}
    = P⁺(α_k) - F⁻_k (a single axis: |P±| = I_z sin θ / h); the knot velocities read back
    through the Legendre transforms with the impulses lie on the exact line (ω is linear in t,
    which the variational integrator reproduces; a sign error on F⁻ leaves τ h / I_z)."""
    tau, w0, horizon = 1.5, 0.4, 1.0
    errors = []
    for h in (0.02, 0.01):
        n = int(round(horizon / h))
        dt = np.full(n, h)
        torque = np.tile([0.0, 0.0, tau], (n + 1, 1))
        left, right = impulses(torque, dt, split)
        theta = np.empty(n)
        momentum = INERTIA[2] * w0 + left[0, 2]          # P⁺(α_0) = Π_0 + F⁻_0
        for k in range(n):
            if k:
                momentum = (INERTIA[2] * np.sin(theta[k - 1]) / h + right[k - 1, 2] + left[k, 2])
            theta[k] = np.arcsin(momentum * h / INERTIA[2])
        alpha = np.column_stack([np.cos(theta / 2), np.zeros(n), np.zeros(n), np.sin(theta / 2)])
        omega = I.knot_angular_velocities(INERTIA, alpha, dt, left, right)
        t = np.arange(n + 1) * h
        assert np.allclose(omega[:, :2], 0.0)
        errors.append(np.abs(omega[:, 2] - (w0 + tau * t / INERTIA[2])).max())
    assert max(errors) < 1e-10, errors
