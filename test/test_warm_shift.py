"""The previous solution shifted in time (hopper_planner/warm_shift.py, issue 10): a replan
from the state s seconds along a plan starts from the plan's solution with its first stance
respaced over [s, T1]."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hopper_planner import dense
from hopper_planner.schedule_search import concrete_task
from hopper_planner.solver import bound_violation
from hopper_planner.task import load_task
from hopper_planner.warm_shift import moved_to_goal, shifted_solution

ALONG = 0.1  # s: the replan of issue 10


def _violation(form, task, x: np.ndarray) -> float:
    """Largest violation of `task`'s constraints and bounds at x (n,)."""
    g = np.asarray(form.constraint_function()(x, form.parameter_values(task))).ravel()
    lbx, ubx = form.bounds(task)
    lbg, ubg = form.constraints.bounds()
    return bound_violation(x, g, lbx, ubx, lbg, ubg)


@pytest.fixture(scope="module")
def gap_replan(solved, planner):
    """(moved task, plan, its formulation): the gap plan and the task from 0.1 s along it."""
    task, plan = solved["gap"]
    concrete = concrete_task(task, plan)
    moved = dense.start_along(concrete, plan, ALONG)
    form = planner.compile(moved, plan.solution[0])[0].form
    return moved, plan, form


def test_the_shifted_first_stance_is_the_plan_s_motion_over_what_is_left_of_it(gap_replan):
    """The first stance's intervals of the shift sum to T1 - s, none below dt_min, each one's
    excess over dt_min the plan's shrunk by one factor; its knots are the plan's dense motion
    at those times; every variable after the first take-off is the plan's own."""
    moved, plan, form = gap_replan
    x = plan.solution[1].copy()
    shifted = shifted_solution(form, moved, plan, x, ALONG)
    assert np.array_equal(x, plan.solution[1])                   # the plan is not modified
    end = moved.phases.phases[0].end
    new, old = form.variables.unpack(shifted), form.variables.unpack(x)
    dt, dt_plan, dt_min = new["dt"][:end].ravel(), np.diff(plan.t[:end + 1]), moved.schedule.dt_min
    assert np.isclose(dt.sum(), plan.t[end] - ALONG, atol=1e-12)
    assert dt.min() >= dt_min - 1e-12
    factor = (dt - dt_min) / (dt_plan - dt_min)
    assert np.allclose(factor, factor[0], atol=1e-9) and 0.0 < factor[0] < 1.0, factor
    times = ALONG + np.concatenate([[0.0], np.cumsum(dt)])
    expect = dense.sample(plan, moved.robot, times)
    assert np.allclose(new["com"][:end - 1], expect.com[1:end], atol=1e-12)
    for name in ("com", "quat", "beta", "dt"):
        assert np.array_equal(new[name][end:], old[name][end:]), name
    for name in ("stance", "flight_foot", "limb_velocity"):
        assert np.array_equal(new[name], old[name]), name


def test_the_shifted_solution_is_nearer_feasible_and_converges_in_fewer_iterations(
        gap_replan, planner):
    """From the new start the shifted vector violates the replan's constraints far less than
    the unshifted solution (largest row, measured: gap 0.95 → 0.073, obstacle 0.78 → 0.090;
    the unshifted one's is the start's momentum, the shifted one's the rotational dynamics
    inside the respaced stance), and IPOPT's replan from it (the warm projection off, as when
    a projection gives way) converges in fewer iterations (gap: 3 against 8 measured)."""
    moved, plan, form = gap_replan
    lbx, ubx = form.bounds(moved)
    x = plan.solution[1]
    shifted = shifted_solution(form, moved, plan, x, ALONG)
    before = _violation(form, moved, np.clip(x, lbx, ubx))
    after = _violation(form, moved, np.clip(shifted, lbx, ubx))
    assert after < 0.2 * before, (after, before)
    solver = dataclasses.replace(moved.solver, warm_projection_steps=0)
    base = planner.plan(moved.replace(solver=solver, initial=load_task("gap").initial))
    off = dense.start_along(moved.replace(solver=solver, initial=load_task("gap").initial),
                            base, ALONG)
    warm = planner.plan(off, warm_start=base)
    shift = planner.plan(off, warm_start=base, warm_along=ALONG)
    assert warm.solver.success and shift.solver.success, shift.solver.message
    assert shift.solver.warm_shift_s == ALONG and warm.solver.warm_shift_s == 0.0
    assert "projection" not in shift.solver.message and shift.solver.iterations >= 1
    assert shift.solver.iterations < warm.solver.iterations
    assert np.allclose(shift.com[0], off.initial.com, atol=1e-12)


def test_a_start_past_what_the_first_stance_can_give_up_is_not_shifted(gap_replan, planner):
    """A start later than T1 - K1 · dt_min (its intervals would break bound (i)) is no shift
    of this schedule: the solution is used as it is, and the plan says it was not shifted."""
    moved, plan, form = gap_replan
    end = moved.phases.phases[0].end
    late = float(plan.t[end]) - end * moved.schedule.dt_min + 1e-6
    assert shifted_solution(form, moved, plan, plan.solution[1], late) is None
    assert shifted_solution(form, moved, plan, plan.solution[1], 0.0) is None
    replan = planner.plan(moved, warm_start=plan, warm_along=late)
    assert replan.solver.warm_start and replan.solver.warm_shift_s == 0.0


def test_a_solution_moved_to_a_nudged_goal_moves_in_its_first_flight_and_keeps_its_levers(
        solved, planner):
    """The gap plan's solution moved to a goal 5 cm further in x and 3 cm in y: the CoM stays
    through the first stance, moves by (3σ² - 2σ³) Δ over the first flight and by Δ after it
    (the last knot onto the new goal); the first contact location stays, every later one moves
    by Δ (x, y) onto the terrain's surface; so no lever arm (p - c) of a contact force changes
    and the rotational rows (eq. 14) keep their residuals, as the foot-kinematics rows (eq. 3)
    keep theirs; an unmoved goal gives None."""
    task, plan = solved["gap"]
    concrete = concrete_task(task, plan)
    form = planner.compile(concrete, plan.solution[0])[0].form
    x = plan.solution[1]
    assert moved_to_goal(form, concrete, x) is None
    delta = np.array([0.05, 0.03, 0.0])
    goal = dataclasses.replace(concrete.goal, com=tuple(np.asarray(concrete.goal.com) + delta))
    nudged = concrete.replace(goal=goal)
    moved = moved_to_goal(form, nudged, x)
    new, old = form.variables.unpack(moved), form.variables.unpack(x)
    flight = concrete.phases.flight_phases[0]
    t = np.concatenate([[0.0], np.cumsum(old["dt"].ravel())])
    sigma = np.clip((t - t[flight.start]) / (t[flight.end] - t[flight.start]), 0.0, 1.0)
    w = 3.0 * sigma ** 2 - 2.0 * sigma ** 3
    assert np.allclose(new["com"] - old["com"], w[1:, None] * delta[None, :], atol=1e-12)
    assert np.allclose(new["com"][-1], goal.com, atol=1e-12)
    assert np.array_equal(new["stance"][0], old["stance"][0])
    assert np.allclose(new["stance"][1:, :2] - old["stance"][1:, :2], delta[:2], atol=1e-12)
    surface = nudged.terrain.numeric("surface", new["stance"][:, :2])
    assert np.allclose(new["stance"][:, 2], surface, atol=1e-12)

    def residuals(v, t_, group):
        g = np.asarray(form.constraint_function()(v, form.parameter_values(t_))).ravel()
        return g[[i for i, name in enumerate(form.constraints.row_group) if name == group]]

    for group in ("rotation", "foot_kinematics"):
        assert np.allclose(residuals(moved, nudged, group), residuals(x, concrete, group),
                           atol=1e-9), group
