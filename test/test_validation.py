"""Independent validation: the simulator against analytic motion, and checks that catch what
they should (and nothing else) on perturbed plans."""
import copy
import dataclasses

import numpy as np
import pytest

from hopper_planner import quaternion as Q
from hopper_planner.plan import Plan, SolverStats
from hopper_planner.simulation import body_torque, rigid_body_rates, simulate
from hopper_planner.task import InitialState
from hopper_planner.terrain import Block, FeatureTerrain
from hopper_planner.validation import validate


def _free_plan(t: np.ndarray) -> Plan:
    n = t.size
    stats = SolverStats(True, "synthetic", 0, 0.0, 0.0, 0.0)
    return Plan("synthetic", t, np.zeros((n, 3)), np.tile([1.0, 0, 0, 0], (n, 1)),
                np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n, bool), stats)


def test_ballistic_flight_matches_the_parabola(solved):
    task, _ = solved["obstacle"]
    t = np.linspace(0.0, 1.2, 25)
    initial = InitialState((0.1, -1.4, 1.1), (0.3, 1.2, 3.5), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    sim = simulate(task.robot, initial, _free_plan(t), task.validation.simulation())
    c0, v0 = np.asarray(initial.com), np.asarray(initial.velocity)
    exact = c0 + v0 * sim.t[:, None] - 0.5 * task.robot.gravity * sim.t[:, None] ** 2 * [0, 0, 1]
    assert np.max(np.abs(sim.com - exact)) < 1e-9


def test_torque_free_spin_conserves_angular_momentum(solved):
    task, _ = solved["obstacle"]
    robot = dataclasses.replace(task.robot, inertia=(1.0, 2.0, 2.5))
    t = np.linspace(0.0, 5.0, 51)
    q0 = Q.normalize(np.array([0.9, 0.1, 0.3, -0.2]))
    initial = InitialState((0, 0, 1), (0, 0, 0), tuple(q0), (0.1, 4.0, 0.2))  # tumbling
    sim = simulate(robot, initial, _free_plan(t), task.validation.simulation())
    momentum = Q.rotate(sim.quat_wxyz, robot.inertia_diagonal * sim.omega_body)
    assert np.max(np.abs(momentum - momentum[0])) < 1e-8 * np.linalg.norm(momentum[0])
    energy = 0.5 * np.sum(robot.inertia_diagonal * sim.omega_body ** 2, axis=1)
    assert np.max(np.abs(energy - energy[0])) < 1e-8 * energy[0]


def test_the_float_right_hand_side_equals_the_quaternion_module():
    """The simulator's plain-float dynamics (written out for speed) against the package's
    array quaternion algebra, on random states with non-unit quaternions (between knots the
    integrated q drifts off the unit sphere)."""
    rng = np.random.default_rng(7)
    mass, gravity, inertia = 80.0, 9.81, np.array([1.3, 2.1, 0.7])
    for _ in range(20):
        y = rng.normal(size=13)
        force, lever = rng.normal(size=3) * 300.0, rng.normal(size=3)
        q, omega = y[6:10], y[10:13]
        tau = Q.rotate_inverse(q, np.cross(lever, force))
        assert np.allclose(body_torque(tuple(q), tuple(lever), tuple(force)), tau,
                           rtol=1e-13, atol=1e-10)
        expected = np.concatenate([
            y[3:6], force / mass - [0.0, 0.0, gravity], 0.5 * Q.multiply(q, np.r_[0.0, omega]),
            (tau - np.cross(omega, inertia * omega)) / inertia])
        rates = rigid_body_rates(y, tuple(force), tuple(tau), mass, tuple(inertia), gravity)
        assert rates.shape == (13,)
        assert np.allclose(rates, expected, rtol=1e-13, atol=1e-10)


@pytest.mark.parametrize("name", ["obstacle", "gap", "somersault"])
def test_correct_plan_passes_every_check(solved, name):
    task, plan = solved[name]
    verdict = validate(task, plan, task.validation)
    assert verdict.feasible, verdict.summary()
    assert verdict.failed() == set()


def _perturbed(plan: Plan) -> Plan:
    return copy.deepcopy(plan)


def test_force_outside_the_friction_cone_fails_that_check(solved):
    task, plan = solved["obstacle"]
    bad = _perturbed(plan)
    k = int(np.argmax(bad.force[:, 2]))
    bad.force[k, 0] += 1.2 * task.robot.friction_coefficient * bad.force[k, 2]
    verdict = validate(task, bad, task.validation)
    assert not verdict.feasible
    assert verdict.failed("plan") == {"friction_cone"}, verdict.summary()
    assert not verdict.feasible


def test_foot_under_the_terrain_fails_that_check(solved):
    """The leg box keeps every flight knot of the shipped plans at least 0.19 m above the
    ground, so instead of sinking the foot, a thin block is raised 2 cm into its path at one
    flight knot: relative to the terrain, the foot is under it there."""
    task, plan = solved["obstacle"]
    k = task.phases.flight_phases[0].knot_at("middle")
    foot = plan.foot[k]
    block = Block("block", "y", foot[1] - 0.005, foot[1] + 0.005, foot[2] + 0.02)
    terrain = FeatureTerrain(0.0, task.terrain.features + [block], task.terrain.smoothing)
    verdict = validate(task.replace(terrain=terrain), plan, task.validation)
    assert verdict.failed() == {"foot_above_terrain"}, verdict.summary()
    assert not verdict.feasible
    assert verdict.failures[0].worst == pytest.approx(-0.02, abs=1e-3)


def test_force_during_flight_fails_complementarity(solved):
    task, plan = solved["obstacle"]
    bad = _perturbed(plan)
    k = task.phases.flight_phases[1].knot_at("middle")
    bad.force[k] = [0.0, 0.0, 40.0]
    verdict = validate(task, bad, task.validation)
    # both halves of complementarity: force off the ground, and the foot moving under force
    assert verdict.failed("plan") == {"no_force_in_flight", "no_foot_motion_under_force"}, \
        verdict.summary()
    assert not verdict.feasible


def test_foot_outside_the_box_fails_the_kinematic_check(solved):
    task, plan = solved["obstacle"]
    bad = _perturbed(plan)
    k = task.phases.flight_phases[0].knot_at("middle")
    bad.foot[k, 0] += 0.45  # sideways, along the ridge: same height above the terrain
    verdict = validate(task, bad, task.validation)
    assert verdict.failed() == {"kinematic_box"}, verdict.summary()
    assert not verdict.feasible


@pytest.mark.parametrize("outside, fails", [(0.01, True), (-0.01, False)])
def test_kinematic_check_uses_the_half_box(solved, outside, fails):
    """The foot put 1 cm outside (or inside) the leg box's side face, in the body frame, at
    one flight knot: the check fails exactly when it is outside (the box is +-l/2 wide)."""
    task, plan = solved["obstacle"]
    bad = _perturbed(plan)
    k = task.phases.flight_phases[0].knot_at("middle")
    R = Q.rotation_matrix(bad.quat_wxyz[k])
    rel = R.T @ (bad.foot[k] - bad.com[k])
    rel[1] = task.robot.box_upper[1] + outside  # body y: along the ridge for this yaw
    bad.foot[k] = bad.com[k] + R @ rel
    assert abs(bad.foot[k, 1] - plan.foot[k, 1]) < 1e-4  # moved along the ridge (nearly)
    verdict = validate(task, bad, task.validation)
    assert ("kinematic_box" in verdict.failed()) == fails, verdict.summary()
    if fails:
        assert not verdict.feasible


def test_foot_sliding_under_load_fails_complementarity(solved):
    task, plan = solved["somersault"]
    bad = _perturbed(plan)
    contact = task.phases.contact_phases[1]
    bad.foot[contact.start + 2:contact.end - 1, 1] += np.linspace(0.0, 0.05, contact.end - contact.start - 3)
    verdict = validate(task, bad, task.validation)
    assert "no_foot_motion_under_force" in verdict.failed("plan"), verdict.summary()
    assert not verdict.feasible
