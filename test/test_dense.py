"""Dense samples between knots (hopper_planner/dense.py, ~/plan_dense): they pass through the
knots, their accelerations are the plan's forces, their derivatives are consistent, and they
agree with the independent re-integration."""
import numpy as np
import pytest

from hopper_planner import dense
from hopper_planner import quaternion as Q
from hopper_planner.errors import HopperPlannerError
from hopper_planner.simulation import simulate

PAPER = ("obstacle", "gap", "somersault")


@pytest.mark.parametrize("name", PAPER)
def test_samples_at_the_knot_times_are_the_knots(solved, name):
    task, plan = solved[name]
    d = dense.sample(plan, task.robot, plan.t)
    assert np.abs(d.com - plan.com).max() < 1e-12
    assert np.abs(d.velocity - plan.velocity).max() < 1e-9
    assert Q.angle_between(d.quat_wxyz, plan.quat_wxyz).max() < 1e-6
    assert np.abs(d.omega_body - plan.omega_body).max() < 1e-9
    assert np.abs(d.foot - plan.foot).max() < 1e-12 and np.abs(d.force - plan.force).max() < 1e-9


@pytest.mark.parametrize("name", PAPER)
def test_the_com_acceleration_between_knots_is_the_plans_force_over_the_mass(solved, name):
    """The linear impulse split makes eqs. (12)-(13) exact for a force linear in time: the
    dense CoM must then accelerate by f(t)/m - g at every sample, not just at the knots."""
    task, plan = solved[name]
    assert task.formulation.impulse_split == "linear"
    d = dense.sample_at_rate(plan, task.robot, 500.0)
    expected = d.force / task.robot.mass + np.array([0.0, 0.0, -task.robot.gravity])
    assert np.abs(d.acceleration - expected).max() < 1e-5 * np.abs(expected).max()


@pytest.mark.parametrize("name", PAPER)
def test_angular_acceleration_is_eulers_at_the_knots_and_close_in_stance(solved, name):
    task, plan = solved[name]
    inertia = np.asarray(task.robot.inertia_diagonal)

    def euler(d):
        tau = Q.rotate_inverse(d.quat_wxyz, np.cross(d.foot - d.com, d.force))
        return (tau - np.cross(d.omega_body, inertia * d.omega_body)) / inertia

    at_knots = dense.sample(plan, task.robot, plan.t)
    assert np.abs(at_knots.angular_acceleration_body - euler(at_knots)).max() < 1e-5
    d = dense.sample_at_rate(plan, task.robot, 200.0)
    error = np.linalg.norm(d.angular_acceleration_body - euler(d), axis=1)
    # the Cayley step's second-order gap (module docstring) bounds the ripple in fast flights
    assert np.median(error) < 0.02 * np.linalg.norm(euler(d), axis=1).max()


@pytest.mark.parametrize("name", PAPER)
def test_velocities_and_rates_are_the_derivatives_of_the_samples(solved, name):
    task, plan = solved[name]
    t = dense.sample_times(float(plan.t[-1]), 100.0)[:-1]
    h = 1e-6
    a, b = dense.sample(plan, task.robot, t), dense.sample(plan, task.robot, t + h)
    assert np.abs((b.com - a.com) / h - a.velocity).max() < 1e-3
    assert np.abs((b.velocity - a.velocity) / h - a.acceleration).max() < 1e-2 * np.abs(a.acceleration).max()
    turn = Q.log(Q.multiply(Q.conjugate(a.quat_wxyz), b.quat_wxyz)) / h  # body-frame rate
    assert np.abs(turn - a.omega_body).max() < 1e-3
    spin = (b.omega_body - a.omega_body) / h
    assert np.abs(spin - a.angular_acceleration_body).max() < 1e-2 * np.abs(spin).max() + 1e-3


def test_right_jacobian_and_its_inverse():
    rng = np.random.default_rng(3)
    for phi in (rng.normal(size=3), 1e-8 * rng.normal(size=3), np.array([0.0, 2.5, 0.0])):
        jr, inverse = dense.right_jacobian(phi), dense.right_jacobian_inverse(phi)
        assert np.allclose(jr @ inverse, np.eye(3), atol=1e-9)
        delta = 1e-6 * rng.normal(size=3)
        # Exp(φ + δ) = Exp(φ) Exp(J_r(φ) δ) to first order
        left = Q.exp(phi + delta)
        right = Q.multiply(Q.exp(phi), Q.exp(jr @ delta))
        assert np.linalg.norm(Q.log(Q.multiply(Q.conjugate(left), right))) < 1e-10


def test_sample_times_hit_the_rate_and_the_end_and_refuse_a_bad_rate():
    t = dense.sample_times(1.234, 100.0)
    assert t[0] == 0.0 and t[-1] == 1.234 and np.allclose(np.diff(t)[:-1], 0.01)
    assert 0.0 < np.diff(t)[-1] <= 0.01
    for bad in (0.0, -5.0, float("nan"), float("inf")):
        with pytest.raises(HopperPlannerError, match="dense rate"):
            dense.sample_times(1.0, bad)


def test_dense_samples_agree_with_the_re_integration_and_a_shift_is_seen(solved):
    task, plan = solved["obstacle"]
    sim = simulate(task.robot, task.initial, plan, task.validation.simulation())
    d = dense.sample_at_rate(plan, task.robot, 100.0)
    com_rmse, angle_rmse = dense.errors_against(d.t, d.com, d.quat_wxyz, sim)
    assert com_rmse.max() < 1e-5 and angle_rmse < task.validation.max_orientation_error
    late = d.t + 0.05
    keep = late <= plan.t[-1]
    com_rmse, _ = dense.errors_against(late[keep], d.com[keep], d.quat_wxyz[keep], sim)
    assert com_rmse.max() > 0.01


def test_a_plan_without_knot_velocities_is_refused(solved):
    import dataclasses

    task, plan = solved["obstacle"]
    bare = dataclasses.replace(plan, velocity=np.zeros((0, 3)))
    with pytest.raises(HopperPlannerError, match="knot velocities"):
        dense.sample(plan=bare, robot=task.robot, t=plan.t)
