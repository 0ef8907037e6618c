"""Goals a robot can use: plans that end at rest (and stay there), or with a given final
velocity — checked on the knots by an independent writing of the discrete Legendre transform
and on the re-integrated motion, including what happens after the plan ends."""
import copy
import dataclasses

import numpy as np
import pytest

import independent as ind
from hopper_planner.schedule_search import concrete_task
from hopper_planner.task import load_task, task_from_dict
from hopper_planner import resources
from hopper_planner.validation import validate

REST = ("obstacle_rest", "gap_rest", "somersault_rest")


@pytest.fixture(scope="module")
def rest_plans(planner):
    out = {}
    for name in REST:
        task = load_task(name)
        plan = planner.plan(task)
        out[name] = (concrete_task(task, plan), plan)
    return out


@pytest.mark.parametrize("name", REST)
def test_paper_task_with_rest_and_auto_steps_stops_in_the_simulation(rest_plans, name):
    task, plan = rest_plans[name]
    assert plan.solver.success, plan.solver.message
    assert plan.schedule.automatic and plan.schedule.chosen is not None
    verdict = validate(task, plan, task.validation)
    assert verdict.feasible, verdict.summary()
    m = verdict.metrics
    assert m.final_speed <= 0.05 and m.final_angular_speed <= 0.1
    assert np.degrees(m.final_tilt) <= 5.0
    assert {"final_tilt", "rest_holds", "final_velocity", "final_angular_velocity"} <= {
        c.name for c in verdict.checks}


@pytest.mark.parametrize("name", REST)
def test_rest_holds_on_the_knots_written_independently(rest_plans, name):
    """v_N and ω_N by the discrete Legendre transform (independent.py) are zero, the last
    force carries exactly the weight through the CoM, the body is upright, the dynamics hold."""
    task, plan = rest_plans[name]
    v, w = ind.final_velocities(task, plan)
    assert np.abs(v).max() < 1e-6 and np.abs(w).max() < 1e-6
    assert np.allclose(plan.force[-1], [0.0, 0.0, task.robot.weight], atol=1e-3)
    assert np.allclose(plan.foot[-1, :2], plan.com[-1, :2], atol=1e-6)
    zz = ind.rotmat(plan.quat_wxyz[-1])[2, 2]
    assert zz >= np.cos(task.goal.max_tilt) - 1e-9
    assert max(ind.dynamics_residuals(task, plan).values()) <= 5e-5
    assert plan.contact[-1]


def test_a_final_state_that_does_not_stay_put_fails_the_hold_check(rest_plans):
    """Knots at rest are not enough: the same plan with its last force 5 % too strong ends
    with zero velocity, but then rises off the goal — the hold simulation says so."""
    task, plan = rest_plans["gap_rest"]
    bad = copy.deepcopy(plan)
    bad.force[-1, 2] *= 1.05
    verdict = validate(task, bad, task.validation)
    assert "rest_holds" in verdict.failed(), verdict.summary()
    assert not verdict.feasible


def test_a_simulated_end_far_from_the_goal_fails_the_hold_without_simulating_it(rest_plans):
    """A lateral push twice the normal force at the peak knot sends the simulated body metres
    off: the hold after such an end is a verdict already lost and would spin a long lever for
    seconds (the simulator node's budget), so it is reported failed, not simulated."""
    task, plan = rest_plans["gap_rest"]
    bad = copy.deepcopy(plan)
    k = int(np.argmax(bad.force[:, 2]))
    bad.force[k, 0] += 2.0 * bad.force[k, 2]
    verdict = validate(task, bad, task.validation)
    held = next(c for c in verdict.checks if c.name == "rest_holds")
    assert {"goal_reached", "rest_holds"} <= verdict.failed(), verdict.summary()
    assert "not simulated" in held.message and held.worst > task.validation.max_goal_error


def test_a_final_velocity_goal_is_met_on_the_knots_and_in_the_simulation(planner):
    data = resources.load_yaml(resources.task_path("obstacle"))
    data["goal"]["velocity"] = [0.0, 1.0, 0.0]
    data["schedule"] = {"steps": 3, "knots_per_phase": 10}
    task = task_from_dict(data, name="obstacle_moving_on")
    plan = planner.plan(task)
    assert plan.solver.success, plan.solver.message
    v, _ = ind.final_velocities(task, plan)
    assert np.allclose(v, [0.0, 1.0, 0.0], atol=1e-6)
    verdict = validate(task, plan, task.validation)
    assert verdict.feasible, verdict.summary()
    assert np.linalg.norm(verdict.simulated.velocity[-1] - [0.0, 1.0, 0.0]) < 0.05
    # the reported final speed is the simulated one (what --validate and the simulator print)
    assert verdict.metrics.final_speed == pytest.approx(
        np.linalg.norm(verdict.simulated.velocity[-1]), rel=1e-12)
    assert verdict.metrics.final_speed == pytest.approx(1.0, abs=0.05)


def test_the_papers_tasks_keep_their_free_end(solved):
    """Without goal.rest the shipped tasks end moving, as in the paper."""
    for name in ("obstacle", "gap", "somersault"):
        task, plan = solved[name]
        assert not task.goal.rest
        # a rest end would be 0; the plans end at 0.49-1.3 m/s
        assert np.linalg.norm(ind.final_velocities(task, plan)[0]) > 0.2


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_goal_orientation_is_reached_by_the_shorter_turn(planner, sign):
    """goal.orientation: the last knot's quaternion is the goal's (either sign of it asks the
    same), reached by the shorter turn — 60° of yaw, not 300° — checked by the knot itself and
    by the independent rotation matrix; the plan also rests there. The ground is raised (0.25 m)
    so that the contact constraint eq. (2) is checked off z = 0."""
    yaw = np.radians(60.0)
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    goal_q = sign * np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    data = {"initial": {"com": [0.0, 0.0, 1.35], "velocity": [0, 0, 0], "orientation": q0.tolist(),
                        "angular_velocity": [0, 0, 0]},
            "goal": {"com": [0.0, 1.2, 1.35], "rest": True, "orientation": goal_q.tolist()},
            "terrain": {"ground_height": 0.25, "features": []},
            "schedule": {"steps": 3, "knots_per_phase": 8}}
    task = task_from_dict(data, name="turn_60")
    plan = planner.plan(task)
    assert plan.solver.success, plan.solver.message
    q_end = plan.quat_wxyz[-1]
    assert min(np.abs(q_end - goal_q).max(), np.abs(q_end + goal_q).max()) < 1e-4
    assert np.allclose(ind.rotmat(q_end), ind.rotmat(goal_q), atol=1e-4)
    turned = 2 * np.arccos(np.clip(np.abs(plan.quat_wxyz @ q0), 0.0, 1.0))
    assert turned.max() <= yaw + 0.05      # never the long way round
    q_lifted = plan.quat_wxyz[-1] * np.sign(plan.quat_wxyz[-1] @ plan.quat_wxyz[0])
    assert q_lifted @ q0 > 0.0
    assert max(ind.dynamics_residuals(task, plan).values()) <= 5e-5
    assert ind.foot_on_terrain(task, plan) <= 1e-6
