"""Lie-group helpers: the Cayley map (eq. 15) and quaternion algebra."""
import numpy as np
import pytest

import independent as ind
from hopper_planner import quaternion as Q


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def test_cayley_gives_unit_quaternions_to_machine_precision(rng):
    beta = rng.normal(scale=3.0, size=(10000, 3)) * rng.uniform(0, 10, size=(10000, 1))
    alpha = Q.cayley(beta)
    assert np.max(np.abs(np.linalg.norm(alpha, axis=1) - 1.0)) < 4 * np.finfo(float).eps


def test_cayley_turn_angle_is_four_arctan_of_beta_norm(rng):
    beta = rng.normal(size=(500, 3))
    angle = Q.rotation_angle(Q.cayley(beta))
    expected = 4.0 * np.arctan(np.linalg.norm(beta, axis=1))
    expected = np.where(expected > np.pi, 2 * np.pi - expected, expected)
    assert np.allclose(angle, expected, atol=1e-12)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("theta", [0.3, -1.1, 2.5])
def test_cayley_of_an_axis_vector_is_that_turn_about_that_axis(axis, theta):
    """Eq. (15) by its numbers: β = tan(θ/4) e_i gives [cos θ/2, sin θ/2 e_i] — each
    component's sign, which a round trip through cayley_inverse cannot see."""
    beta = np.zeros(3)
    beta[axis] = np.tan(theta / 4.0)
    expected = np.zeros(4)
    expected[0], expected[1 + axis] = np.cos(theta / 2.0), np.sin(theta / 2.0)
    assert np.allclose(Q.cayley(beta), expected, atol=1e-14)


def test_cayley_of_a_general_vector_matches_eq15_written_out(rng):
    for beta in rng.normal(size=(50, 3)):
        s = 2.0 / (1.0 + beta @ beta)
        assert np.allclose(Q.cayley(beta), np.concatenate([[s - 1.0], s * beta]), atol=1e-14)


def test_a_body_turn_about_z_moves_body_x_towards_world_y():
    """Hamilton convention, body to world: a +90 degree turn about z maps e_x to e_y."""
    q = Q.from_axis_angle([0.0, 0.0, 1.0], np.pi / 2)
    assert np.allclose(Q.rotate(q, np.array([1.0, 0.0, 0.0])), [0.0, 1.0, 0.0], atol=1e-15)
    assert np.allclose(Q.rotate(Q.cayley(np.array([0.0, 0.0, np.tan(np.pi / 8)])),
                                np.array([1.0, 0.0, 0.0])), [0.0, 1.0, 0.0], atol=1e-15)


def test_cayley_inverse_round_trip(rng):
    beta = rng.normal(scale=0.5, size=(1000, 3))
    assert np.allclose(Q.cayley_inverse(Q.cayley(beta)), beta, atol=1e-12)


def test_rotation_matrix_is_orthonormal_and_matches_rotate(rng):
    q = Q.normalize(rng.normal(size=(100, 4)))
    R = Q.rotation_matrix(q)
    assert np.allclose(R @ np.swapaxes(R, 1, 2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    v = rng.normal(size=(100, 3))
    assert np.allclose(np.einsum("nij,nj->ni", R, v), Q.rotate(q, v))
    assert np.allclose(Q.rotate_inverse(q, Q.rotate(q, v)), v)


def test_product_composes_rotations(rng):
    p, q = Q.normalize(rng.normal(size=(2, 50, 4)))
    assert np.allclose(Q.rotation_matrix(Q.multiply(p, q)),
                       Q.rotation_matrix(p) @ Q.rotation_matrix(q))


def test_angle_between_is_eq17_and_sign_blind(rng):
    q = Q.normalize(rng.normal(size=(20, 4)))
    turn = Q.from_axis_angle([0.0, 0.0, 1.0], 0.3)
    assert np.allclose(Q.angle_between(q, Q.multiply(q, turn)), 0.3)
    assert np.allclose(Q.angle_between(q, -q), 0.0, atol=1e-7)


def test_slerp_ends_and_midpoint(rng):
    a = Q.normalize(rng.normal(size=4))
    b = Q.multiply(a, Q.from_axis_angle([1.0, 2.0, 0.5], 1.2))
    path = Q.slerp(a, b, np.array([0.0, 0.5, 1.0]))
    assert np.allclose(Q.angle_between(path[0], a), 0, atol=1e-7)
    assert np.allclose(Q.angle_between(path[2], b), 0, atol=1e-7)
    assert np.isclose(Q.angle_between(path[1], a), 0.6)


def test_half_turn_is_the_slerp_midpoint(rng):
    for _ in range(100):
        beta = rng.normal(scale=0.4, size=3)
        alpha = Q.cayley(beta / max(1.0, 1.01 * np.linalg.norm(beta)))  # turns under pi
        half = Q.half_turn(alpha)
        assert np.allclose(Q.multiply(half, half), alpha)
        assert np.isclose(Q.rotation_angle(half), Q.rotation_angle(alpha) / 2)


def _axis_angle_by_hand(axis: np.ndarray, angle: float) -> np.ndarray:
    """[cos(θ/2), sin(θ/2) n] written out, independent of the module."""
    n = axis / np.linalg.norm(axis)
    return np.array([np.cos(angle / 2), *(np.sin(angle / 2) * n)])


def test_log_of_either_sign_is_the_short_rotation_vector(rng):
    """log(q) = log(-q) = θ n with θ in [0, π], batched over (20, 4), including q with w < 0."""
    axes = rng.normal(size=(20, 3))
    angles = rng.uniform(0.0, np.pi * 0.999, size=20)
    q = np.stack([_axis_angle_by_hand(a, t) for a, t in zip(axes, angles)])
    want = axes / np.linalg.norm(axes, axis=1, keepdims=True) * angles[:, None]
    assert np.allclose(Q.log(q), want)
    assert np.allclose(Q.log(-q), want)          # w < 0: same rotation, same vector
    assert np.allclose(Q.log(3.0 * q), want)     # normalised first
    assert np.all(np.linalg.norm(Q.log(-q), axis=1) <= np.pi + 1e-12)


def test_log_of_the_identity_and_tiny_turns(rng):
    assert np.allclose(Q.log(np.array([1.0, 0.0, 0.0, 0.0])), 0.0)
    tiny = _axis_angle_by_hand(np.array([0.0, 1.0, 0.0]), 1e-9)
    assert np.allclose(Q.log(tiny), [0.0, 1e-9, 0.0], rtol=1e-6, atol=0.0)


def test_exp_is_the_axis_angle_quaternion_batched(rng):
    """exp(θ n) = [cos(θ/2), sin(θ/2) n] for a (20, 3) batch, and exp(0) = identity."""
    rotvec = rng.normal(size=(20, 3))
    want = np.stack([_axis_angle_by_hand(v, np.linalg.norm(v)) for v in rotvec])
    assert np.allclose(Q.exp(rotvec), want)
    assert np.allclose(Q.exp(np.zeros(3)), [1.0, 0.0, 0.0, 0.0])
    assert np.allclose(Q.exp(np.array([1e-9, 0.0, 0.0])), [1.0, 5e-10, 0.0, 0.0], atol=1e-15)


def test_slerp_moves_at_constant_rate_along_the_geodesic(rng):
    a = _axis_angle_by_hand(np.array([0.3, -1.0, 0.2]), 0.4)
    turn = _axis_angle_by_hand(np.array([1.0, 2.0, 0.5]), 1.2)
    b = Q.multiply(a, turn)
    s = np.linspace(0.0, 1.0, 7)
    path = Q.slerp(a, b, s)
    assert path.shape == (7, 4)
    assert np.allclose(Q.angle_between(path, np.broadcast_to(a, (7, 4))), 1.2 * s)
    for qs, si in zip(path, s):   # a ⊗ (the same axis, a fraction of the angle)
        assert np.allclose(qs, Q.multiply(a, _axis_angle_by_hand(np.array([1.0, 2.0, 0.5]),
                                                                 1.2 * si)))


def test_rotation_matrix_of_a_batch_matches_the_written_out_matrix(rng):
    q = Q.normalize(rng.normal(size=(6, 4)))
    R = Q.rotation_matrix(q)
    assert R.shape == (6, 3, 3)
    for qi, Ri in zip(q, R):  # test/independent.py writes the matrix out
        assert np.allclose(Ri, ind.rotmat(qi))


def test_from_axis_angle_accepts_lists_and_unnormalised_axes():
    q = Q.from_axis_angle([0, 0, 2], np.pi / 2)
    assert np.allclose(q, [np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
