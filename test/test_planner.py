"""The shipped tasks (the paper's Cases 1-3) solved from the automatic initial guess.

Residuals are recomputed here from the plan's knot arrays with an independent numpy writing of
eqs. (2)-(6), (12)-(16) (test/independent.py), not taken from the solver."""
from pathlib import Path

import numpy as np
import pytest

import independent as ind

from hopper_planner import quaternion as Q
from hopper_planner.validation import interpolate
from conftest import SHIPPED

TOL = 5e-5


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_task_converges_within_tolerance(solved, name):
    task, plan = solved[name]
    assert plan.solver.success, plan.solver.message
    assert plan.solver.max_violation <= TOL
    assert task.solver.constraint_tolerance == TOL
    assert plan.n_knots == task.phases.n_knots


@pytest.mark.parametrize("name", SHIPPED)
def test_residuals_recomputed_independently(solved, name):
    task, plan = solved[name]
    res = ind.dynamics_residuals(task, plan)
    cone = ind.cone_use(task, plan)
    knots, mids = ind.box_excess(task, plan)
    res.update(
        pyramid=cone.pyramid_violation, gain_bound=cone.bound_violation, box_knots=knots,
        box_midpoints=mids, eq2_on_terrain=ind.foot_on_terrain(task, plan),
        foot_fixed=ind.foot_fixed_in_contact(plan), flight_force=ind.force_in_flight(task, plan),
        dt_low=-ind.dt_use(task, plan)[0], dt_high=-ind.dt_use(task, plan)[1],
        initial_state=max(np.abs(plan.com[0] - task.initial.com).max(),
                          np.abs(plan.quat_wxyz[0] - task.initial.orientation).max()),
        final_com=np.abs(plan.com[-1] - task.goal.com).max())
    bad = {k: v for k, v in res.items() if not v <= TOL}
    assert not bad, bad


@pytest.mark.parametrize("name", SHIPPED)
def test_clearance_between_knots_against_sharp_terrain(solved, name):
    """Sampled 80 times per interval, foot and body box never enter the sharp terrain."""
    task, plan = solved[name]
    foot, body, when = ind.dense_clearance(task, plan, samples=80)
    assert foot >= -1e-6, f"foot {foot:.4f} m inside the terrain at t = {when:.3f} s"
    assert body > 0.0


def test_obstacle_plan_clears_the_ridge(solved):
    """Everywhere over the ridge's base (not only at its crest) the foot is above it, and
    every foothold is off the ridge, on both sides of it."""
    task, plan = solved["obstacle"]
    ridge = task.terrain.features[0]
    dense = interpolate(plan, 400)
    over = np.abs(dense.foot[:, 1] - ridge.center) < ridge.span / 2
    assert over.sum() > 10, "the foot never passes over the ridge"
    height = ridge.height * (1 - np.abs(dense.foot[over, 1] - ridge.center) / (ridge.span / 2))
    assert np.all(dense.foot[over, 2] >= height)
    before = plan.foot[plan.contact, 1] < ridge.center - ridge.span / 2
    after = plan.foot[plan.contact, 1] > ridge.center + ridge.span / 2
    assert np.all(before | after)  # every foothold is off the ridge
    assert before.any() and after.any()


def test_gap_plan_never_puts_the_foot_in_the_gap(solved):
    task, plan = solved["gap"]
    gap = task.terrain.features[0]
    margin = task.formulation.clearance.gap_edge_margin
    holds = plan.foot[plan.contact, 1]
    assert np.all((holds <= gap.start - margin + 1e-6) | (holds >= gap.end + margin - 1e-6))
    dense = interpolate(plan, 200)
    assert dense.foot[:, 2].min() >= -1e-6  # never below the ground level, let alone in it
    inside = (dense.foot[:, 1] > gap.start) & (dense.foot[:, 1] < gap.end)
    assert inside.any() and dense.foot[inside, 2].min() > 0.0


def test_somersault_turns_through_pi_about_x(solved):
    task, plan = solved["somersault"]
    flight = task.phases.flight_phases[0]
    mid = flight.knot_at("middle")
    q0 = np.asarray(task.initial.orientation)
    target = Q.multiply(Q.from_axis_angle([1.0, 0.0, 0.0], np.pi), q0)
    assert Q.angle_between(plan.quat_wxyz[mid], target) < 1e-3
    # the turn is real, not aliased: accumulate the per-interval turns about world x
    rel = np.array([Q.log(Q.multiply(plan.quat_wxyz[k + 1], Q.conjugate(plan.quat_wxyz[k])))
                    for k in range(plan.n_knots - 1)])
    turned = np.abs(np.cumsum(rel[:, 0]))
    assert turned[mid - 1] == pytest.approx(np.pi, abs=1e-3)
    assert np.abs(rel[:, 1:]).max() < 0.05  # about x, not another axis
    assert np.max(np.linalg.norm(rel, axis=1)) <= task.schedule.max_turn_per_interval + 1e-6


def test_force_cost_picks_a_gentler_feasible_plan(solved, planner):
    """The objective's force term (the paper's future work) lowers the force it weighs."""
    import dataclasses

    task, plain = solved["gap"]
    weighted = planner.plan(task.replace(cost=dataclasses.replace(task.cost, force=1.0)))
    assert weighted.solver.success, weighted.solver.message

    def effort(plan):
        f2 = np.sum((plan.force / task.robot.weight) ** 2, axis=1)
        return float(np.sum((f2[:-1] + f2[1:]) / 2 * plan.dt))

    assert weighted.solver.objective > 0.0 and plain.solver.objective == 0.0
    assert effort(weighted) < effort(plain)


def test_hessian_auto_solves_zero_cost_by_lbfgs_and_falls_back_to_the_exact_one(solved):
    """solver.hessian auto: a zero-cost task is solved with L-BFGS first and meets every
    constraint; when that solve fails (here cut after 2 iterations by
    quasi_newton_max_iterations), the same start is solved with the exact Hessian within the
    same budget, and the plan says so; a task with a cost gets the exact Hessian."""
    import dataclasses

    from hopper_planner.planner import Planner
    from hopper_planner.schedule_search import concrete_task

    task, plan = solved["obstacle"]
    task = concrete_task(task, plan)
    auto = task.replace(solver=dataclasses.replace(task.solver, hessian="auto"))
    planner = Planner(cache_size=1, disk_cache=None)
    quick = planner.plan(auto)
    assert quick.solver.success and quick.solver.hessian == "limited-memory", quick.solver.message
    assert quick.solver.max_violation <= TOL
    assert np.allclose(quick.com[-1], task.goal.com, atol=1e-9)

    cut = auto.replace(solver=dataclasses.replace(auto.solver, quasi_newton_max_iterations=2))
    again = planner.plan(cut)
    assert again.solver.success, again.solver.message
    assert again.solver.hessian == "exact"
    assert "exact Hessian, after the limited-memory solve ended" in again.solver.message
    assert again.solver.iterations > 2 and again.solver.max_violation <= TOL

    costed = planner.plan(auto.replace(cost=dataclasses.replace(auto.cost, force=1.0)))
    assert costed.solver.success and costed.solver.hessian == "exact", costed.solver.message
    assert "limited-memory" not in costed.solver.message  # exact from the start, no fallback


def test_no_exact_fallback_whose_hessian_would_be_made_past_the_deadline(solved):
    """With solver.hessian auto the exact Hessian is made on first use, with no clock
    watching: when the L-BFGS solve fails with less time left than the problem took to build,
    the failed plan comes back (saying why) and the Hessian is not made — a failing request
    ends within its budget (towr_stairs had come back 10.85 s after a 10 s budget)."""
    import dataclasses
    import time

    from hopper_planner.initial_guess import build_initial_guess
    from hopper_planner.planner import Planner
    from hopper_planner.schedule_search import concrete_task

    task, plan = solved["obstacle"]
    task = concrete_task(task, plan)
    cut = task.replace(solver=dataclasses.replace(task.solver, hessian="auto",
                                                  quasi_newton_max_iterations=2))
    planner = Planner(cache_size=1, disk_cache=None)
    problem = planner.compile(cut)[0]
    problem.build_seconds = 1e6                       # "the Hessian would take forever"
    form = problem.form
    lbx, ubx = form.bounds(cut)
    outcome = problem.solve(build_initial_guess(form, cut), form.parameter_values(cut), lbx, ubx,
                            deadline=time.perf_counter() + 60.0)
    assert outcome.hessian == "limited-memory" and outcome.iterations <= 2
    assert "past the deadline" in outcome.no_fallback
    pieces = form.functions.pieces
    assert not pieces.is_made("hess_lag" if "hess_lag" in pieces else "hess")
    problem.build_seconds = 0.0                       # time enough: the fallback runs
    outcome = problem.solve(build_initial_guess(form, cut), form.parameter_values(cut), lbx, ubx,
                            deadline=time.perf_counter() + 60.0)
    assert outcome.hessian == "exact" and outcome.fallback and not outcome.no_fallback


def _stance_feet(task, plan) -> np.ndarray:
    """The foothold (y) of each contact phase, from the plan's knots: (n_contacts,)."""
    return np.array([plan.foot[p.start, 1] for p in task.phases.contact_phases])


def test_the_gap_is_crossed_by_the_middle_flight_forwards_and_backwards(solved, planner):
    """The automatic assignment gives the gap to the flight whose straight path crosses its
    middle — flight 1 of 3 steps, forwards (the paper's gap) and walking back the same way —
    and an explicit gap_crossings entry is obeyed; footholds keep gap_edge_margin from the
    edges on the side the assignment says (checked on the plan's knots)."""
    from hopper_planner.schema import merge
    from hopper_planner.resources import load_yaml, task_path
    from hopper_planner.task import task_from_dict

    task, plan = solved["gap"]
    gap, margin = task.terrain.features[0], task.formulation.clearance.gap_edge_margin
    feet = _stance_feet(task, plan)
    assert np.all(feet[:2] <= gap.start - margin + 1e-6) and feet[2] >= gap.end + margin - 1e-6
    base = load_yaml(task_path("gap"))
    back = merge(base, {"initial": {"com": [0.0, 1.4, 1.1]}, "goal": {"com": [0.0, -0.9, 1.1]}})
    explicit = merge(base, {"constraints": {"gap_crossings": [{"gap": 0, "flight_phase": 0}]}})
    for data, before in ((back, 2), (explicit, 1)):
        t = task_from_dict(data, name="gap_variant")
        p = planner.plan(t)
        assert p.solver.success, p.solver.message
        feet = _stance_feet(t, p)
        forward = t.goal.com[1] > t.initial.com[1]
        near, far = (gap.start - margin, gap.end + margin)[::1 if forward else -1]
        sign = 1.0 if forward else -1.0
        assert np.all(sign * (feet[:before] - near) <= 1e-6), feet
        assert np.all(sign * (feet[before:] - far) >= -1e-6), feet
        assert max(ind.dynamics_residuals(t, p).values()) <= TOL


def test_stance_turns_stay_within_their_bound_and_re_integrate(planner):
    """A 180 deg yaw turn at rest: the feasibility problem likes to tumble the body in stance
    (rolling and pitching at 4-5 rad/s, 0.3-0.5 rad per interval: the re-integration drifted
    0.5 rad before the stance tilt bound); every stance interval's roll and pitch (β about the
    body x, y axes) now stay within schedule.max_stance_tilt_per_interval, and the simulated
    orientation tracks the plan."""
    from hopper_planner import resources
    from hopper_planner.schedule_search import concrete_task
    from hopper_planner.task import task_from_dict
    from hopper_planner.validation import validate

    data = resources.load_yaml(Path(__file__).parents[1] / "bench" / "scenarios" / "yaw_180.yaml")
    data["schedule"] = {"max_stance_tilt_per_interval": 0.2}   # the default, pinned here
    task = task_from_dict(data, name="yaw_180")
    plan = planner.plan(task)
    assert plan.solver.success, plan.solver.message
    concrete = concrete_task(task, plan)
    q = plan.quat_wxyz
    beta = Q.cayley_inverse(Q.multiply(Q.conjugate(q[:-1]), q[1:]))     # (N, 3), body frame
    stance = np.ones(beta.shape[0], bool)
    stance[list(concrete.phases.flight_intervals)] = False
    tilt = np.linalg.norm(beta[stance, :2], axis=1)
    assert tilt.max() <= np.tan(task.schedule.max_stance_tilt_per_interval / 4.0) + 1e-6
    verdict = validate(concrete, plan, concrete.validation)
    assert "orientation_tracking" not in verdict.failed(), verdict.summary()


def test_a_replan_from_along_the_plan_starts_from_its_solution(solved, planner):
    """Warm start (issue 10): from the state 0.1 s along the obstacle plan, the replan that
    starts from the plan's own solution converges, from the new start, in fewer iterations
    than one from the task's guess (6 vs 12 measured); a warm start of another structure is
    not used."""
    from hopper_planner import dense
    from hopper_planner.schedule_search import concrete_task
    from hopper_planner.task import with_schedule

    task, plan = solved["obstacle"]
    moved = dense.start_along(concrete_task(task, plan), plan, 0.1)
    cold = planner.plan(moved)
    warm = planner.plan(moved, warm_start=plan)
    assert cold.solver.success and warm.solver.success, warm.solver.message
    assert np.allclose(warm.com[0], moved.initial.com, atol=1e-12)
    assert warm.solver.iterations < cold.solver.iterations
    other = with_schedule(moved, 3, 8)                       # another structure
    assert planner.plan(other, warm_start=plan).solver.iterations == \
        planner.plan(other).solver.iterations


@pytest.mark.parametrize("name", ["obstacle", "somersault"])
def test_a_nudged_goal_starts_from_the_previous_plan(solved, planner, name):
    """Warm start for a new goal (issue 10): the goal 0.1 m further along y, solved from the
    previous plan's solution, reaches the new goal in fewer iterations than from the task's
    guess (obstacle 7 vs 11, somersault 6 vs 18 measured) and says it was warm."""
    import dataclasses

    from hopper_planner.schedule_search import concrete_task

    task, plan = solved[name]
    task = concrete_task(task, plan)
    goal = np.asarray(task.goal.com) + [0.0, 0.1, 0.0]
    nudged = task.replace(goal=dataclasses.replace(task.goal, com=tuple(goal)))
    cold = planner.plan(nudged)
    warm = planner.plan(nudged, warm_start=plan)
    assert cold.solver.success and warm.solver.success, warm.solver.message
    assert warm.solver.warm_start and not cold.solver.warm_start
    assert np.allclose(warm.com[-1], goal, atol=1e-9)
    assert warm.solver.iterations < cold.solver.iterations


def test_a_warm_start_that_fails_is_solved_again_from_the_guess(solved, planner):
    """A warm start is no verdict on the task: when the solve from the previous solution
    fails (here: a solution of NaN, IPOPT's Invalid_Number_Detected), the same schedule is
    solved from the task's guess within the budget, and the message says what happened."""
    import copy

    from hopper_planner.schedule_search import concrete_task

    task, plan = solved["obstacle"]
    task = concrete_task(task, plan)
    broken = copy.copy(plan)
    key, x = plan.solution
    broken.solution = (key, np.full_like(x, np.nan))
    again = planner.plan(task, warm_start=broken)
    assert again.solver.success, again.solver.message
    assert not again.solver.warm_start
    assert "after the warm start from the previous plan failed" in again.solver.message
    assert "Invalid_Number_Detected" in again.solver.message
    assert np.all(np.isfinite(again.com)) and np.allclose(again.com[-1], task.goal.com, atol=1e-9)


def test_a_plan_read_from_a_file_warm_starts_a_nudged_goal(solved, planner, tmp_path):
    """A plan file has no solution vector: its knots are turned back into one
    (initial_guess.guess_from_plan: β by the inverse Cayley map, γ from the forces, limb
    velocities from the foot). From it the nudged obstacle goal converges in fewer iterations
    than from the guess (7 vs 11 measured); a plan of another schedule is not used."""
    import dataclasses

    from hopper_planner.errors import TaskError
    from hopper_planner.initial_guess import guess_from_plan, plan_fits
    from hopper_planner.plan import load_plan
    from hopper_planner.schedule_search import concrete_task
    from hopper_planner.task import with_schedule

    task, plan = solved["obstacle"]
    task = concrete_task(task, plan)
    plan.save(tmp_path / "plan.json")
    loaded = load_plan(tmp_path / "plan.json")
    assert loaded.solution is None
    # the knots give back the NLP's vector: its constraints hold as the plan's did
    problem, _, _ = planner.compile(task)
    form = problem.form
    x = guess_from_plan(form, task, loaded)
    g = np.asarray(form.constraint_function()(x, form.parameter_values(task))).ravel()
    assert np.max(form.constraints.violations(g)) < 1e-6
    goal = np.asarray(task.goal.com) + [0.0, 0.1, 0.0]
    nudged = task.replace(goal=dataclasses.replace(task.goal, com=tuple(goal)))
    cold = planner.plan(nudged)
    warm = planner.plan(nudged, warm_start=loaded)
    assert warm.solver.success and warm.solver.warm_start, warm.solver.message
    assert np.allclose(warm.com[-1], goal, atol=1e-9)
    assert warm.solver.iterations < cold.solver.iterations
    other = with_schedule(nudged, 3, 8)
    assert "knots" in plan_fits(other, loaded)
    assert not planner.plan(other, warm_start=loaded).solver.warm_start
    with pytest.raises(TaskError, match="knots"):
        guess_from_plan(planner.compile(other)[0].form, other, loaded)


def test_a_warm_start_tries_its_plans_step_count_first(planner):
    """A nearby goal whose nominal step count differs from the plan it starts from: the
    automatic schedule tries the plan's count first (compiled, and its solution is close)
    and plans warm with it. Measured: 1.1 m plan with 3 steps (its 2-step try stalls); the
    goal at 1.0 m (nominal 2) then plans in 5 iterations with 3 steps, against a stalled
    2-step try (32 iterations) and 9 more from the guess."""
    import dataclasses

    from hopper_planner.task import task_from_dict

    data = {"initial": {"com": [0.0, 0.0, 1.1], "velocity": [0.0, 0.0, 0.0],
                        "orientation": [1.0, 0.0, 0.0, 0.0], "angular_velocity": [0.0, 0.0, 0.0]},
            "goal": {"com": [0.0, 1.1, 1.1], "rest": True},
            "terrain": {"ground_height": 0.0, "features": []}}
    task = task_from_dict(data, name="flat_hop")
    first = planner.plan(task)
    assert first.solver.success and first.schedule.steps == 3, first.schedule.summary()
    nearer = task.replace(goal=dataclasses.replace(task.goal, com=(0.0, 1.0, 1.1)))
    cold = planner.plan(nearer)
    assert cold.schedule.attempts[0].steps == 2                   # the nominal count
    warm = planner.plan(nearer, warm_start=first)
    report = warm.schedule
    assert [a.steps for a in report.attempts][:1] == [3], report.summary()
    assert "the plan it starts from has 3" in report.reason
    assert warm.solver.success and warm.solver.warm_start, warm.solver.message
    assert len([a for a in report.attempts if a.outcome in ("chosen", "failed")]) == 1
    assert np.allclose(warm.com[-1], [0.0, 1.0, 1.1], atol=1e-9)


def test_a_replan_over_the_gap_reuses_its_compiled_problem():
    """The gap band is found by sampling the terrain along the start-goal line, so its edges
    move with the start (by up to the sampling step): they are NLP parameters, not part of the
    structure. A replan from 0.1 s along the gap plan is solved on the compiled problem
    (build 0, "memory"; a planner of its own, so that nothing else evicted it), warm, and its
    footholds keep off the new band numbers."""
    from hopper_planner import dense
    from hopper_planner.formulation import assign_gaps
    from hopper_planner.planner import Planner
    from hopper_planner.schedule_search import concrete_task
    from hopper_planner.task import load_task

    planner = Planner(cache_size=1, disk_cache=None)
    task = load_task("gap")
    plan = planner.plan(task)
    task = concrete_task(task, plan)
    moved = dense.start_along(task, plan, 0.1)
    (band,), (moved_band,) = [[g.band for g in assign_gaps(t)] for t in (task, moved)]
    assert band != moved_band                                  # the numbers moved ...
    replan = planner.plan(moved, warm_start=plan)
    assert replan.solver.success, replan.solver.message
    assert replan.solver.build_source == "memory" and replan.solver.build_time_s == 0.0
    assert replan.solver.warm_start                            # ... the structure did not
    margin = task.formulation.clearance.gap_edge_margin
    s = replan.foot[replan.contact][:, :2] @ np.asarray(moved_band.direction)
    assert np.all((s <= moved_band.start - margin + 1e-6) | (s >= moved_band.end + margin - 1e-6))
