"""A warm start projected onto the constraints (hopper_planner/solver.py
CompiledProblem._project_start, polish.py): a replan of a feasibility problem from the previous
plan, shifted in time, is that plan moved onto the new constraints by Gauss-Newton steps —
no IPOPT iteration — when the projection reaches the feasible stop; else IPOPT as before."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hopper_planner import dense
from hopper_planner.planner import Planner, structure_key
from hopper_planner.schedule_search import concrete_task
from hopper_planner.solver import PROJECTED_STATUS, bound_violation
from hopper_planner.task import load_task
from hopper_planner.validation import validate
from hopper_planner.warm_shift import shifted_solution

ALONG = 0.1  # s: the replan of issue 10


@pytest.fixture(scope="module")
def gap_replan(solved):
    """(task from 0.1 s along the gap plan, the plan)."""
    task, plan = solved["gap"]
    return dense.start_along(concrete_task(task, plan), plan, ALONG), plan


def test_a_replan_along_the_plan_is_the_shifted_plan_projected_onto_the_constraints(
        gap_replan, planner):
    """0.1 s along the gap plan: the replan is the projected shift (status, no IPOPT
    iteration, 1..warm_projection_steps Gauss-Newton steps: 3 measured), every constraint and
    bound within feasible_stop_tolerance, from the new start; the re-integration of its forces
    passes every check (the physical test); and the projection moved the shifted vector little
    (a minimum-norm correction: no variable by 0.02 or more; measured 0.0036, a CoM 3.6 mm,
    an interval 2.5 ms)."""
    moved, plan = gap_replan
    replan = planner.plan(moved, warm_start=plan, warm_along=ALONG)
    st = replan.solver
    assert st.success and st.status == PROJECTED_STATUS, st.message
    assert st.iterations == 0 and st.hessian == "none" and st.warm_start
    assert 1 <= st.polish_steps <= moved.solver.warm_projection_steps
    assert st.max_violation <= moved.solver.feasible_stop_tolerance
    assert "projected onto the constraints" in st.message
    form = planner.compile(moved, plan.solution[0])[0].form
    x, p = replan.solution[1], form.parameter_values(moved)
    g = np.asarray(form.constraint_function()(x, p)).ravel()
    lbx, ubx = form.bounds(moved)
    assert bound_violation(x, g, lbx, ubx, *form.constraints.bounds()) <= \
        moved.solver.feasible_stop_tolerance
    assert np.allclose(replan.com[0], moved.initial.com, atol=1e-12)
    assert np.allclose(replan.velocity[0], moved.initial.velocity, atol=1e-9)
    verdict = validate(moved, replan, moved.validation)
    assert verdict.feasible, [c.message for c in verdict.checks if not c.passed]
    shifted = np.clip(shifted_solution(form, moved, plan, plan.solution[1], ALONG), lbx, ubx)
    assert np.max(np.abs(x - shifted)) < 0.02


def test_a_projection_short_of_the_feasible_stop_gives_way_to_ipopt_from_the_warm_start():
    """With one Gauss-Newton step allowed (the gap's shift needs 3), the projection ends above
    feasible_stop_tolerance: IPOPT solves from the warm start, the plan says why, and its solve
    time counts the projection's."""
    base = load_task("gap")
    one = base.replace(solver=dataclasses.replace(base.solver, warm_projection_steps=1))
    planner = Planner(cache_size=1, disk_cache=None)
    plan = planner.plan(one)
    moved = dense.start_along(concrete_task(one, plan), plan, ALONG)
    assert structure_key(moved) == plan.solution[0]
    replan = planner.plan(moved, warm_start=plan, warm_along=ALONG)
    st = replan.solver
    assert st.success and st.warm_start and st.status != PROJECTED_STATUS, st.message
    assert st.iterations >= 1 and st.hessian in ("exact", "limited-memory")
    assert "its projection onto the constraints ended at violation" in st.message
    assert "after 1 of 1 Gauss-Newton steps" in st.message


def test_a_problem_with_a_cost_is_never_projected(planner):
    """A projection finds a feasible point, not an optimum: with a cost (force weight 1, as
    test_planner's) the warm replan is IPOPT's."""
    base = load_task("gap")
    costed = base.replace(cost=dataclasses.replace(base.cost, force=1.0))
    plan = planner.plan(costed)
    assert plan.solver.success, plan.solver.message
    moved = dense.start_along(concrete_task(costed, plan), plan, ALONG)
    replan = planner.plan(moved, warm_start=plan, warm_along=ALONG)
    assert replan.solver.success and replan.solver.warm_start, replan.solver.message
    assert replan.solver.status != PROJECTED_STATUS and replan.solver.iterations >= 1
    assert "projection" not in replan.solver.message  # not tried at all


def test_a_warm_start_far_off_the_constraints_is_not_projected(gap_replan, planner):
    """The same replan unshifted violates the constraints by 0.95 (the start's momentum),
    beyond solver.warm_projection_within (0.5): no Gauss-Newton step, IPOPT from it, and the
    plan says why."""
    moved, plan = gap_replan
    replan = planner.plan(moved, warm_start=plan)
    st = replan.solver
    assert st.success and st.warm_start and st.status != PROJECTED_STATUS, st.message
    assert st.iterations >= 1 and st.polish_steps == 0
    assert "not projected: it violates the constraints by" in st.message


def test_a_goal_nudged_by_two_centimetres_is_the_plan_moved_and_projected(solved, planner):
    """The gap's goal 2 cm further in x: the warm start moved to the new goal
    (warm_shift.moved_to_goal) projects onto the constraints — no IPOPT iteration (4 from the
    unmoved plan, measured) — ends at the new goal, and re-integrates within every check."""
    task, plan = solved["gap"]
    concrete = concrete_task(task, plan)
    goal = dataclasses.replace(concrete.goal, com=(concrete.goal.com[0] + 0.02,
                                                   *concrete.goal.com[1:]))
    nudged = concrete.replace(goal=goal)
    replan = planner.plan(nudged, warm_start=plan)
    assert replan.solver.success and replan.solver.status == PROJECTED_STATUS, \
        replan.solver.message
    assert np.allclose(replan.com[-1], goal.com, atol=1e-9)
    verdict = validate(nudged, replan, nudged.validation)
    assert verdict.feasible, [c.message for c in verdict.checks if not c.passed]
