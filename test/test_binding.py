"""Tasks that drive each constraint family to its limit, checked by an independent numpy
writing of the constraints (test/independent.py) and densely against the sharp terrain.

A constraint that never binds in any test cannot be caught when it breaks: the shipped plans
use at most 0.38 of the friction cone, so a cone made 100 times wider went unnoticed. Here:
- wall_swing: between-knot clearance (a thin wall strictly between two flight knots), the
  friction cone, the leg box and both dt bounds;
- fastest_low_friction: the force bound (j), the friction cone (mu = 0.3), the box, dt.
"""
from pathlib import Path

import numpy as np
import pytest

import independent as ind
from hopper_planner.task import load_task

TASKS = Path(__file__).parent / "tasks"
TOL = 5e-5
BINDS = 1e-4  # a constraint "binds" when used within this of its limit


@pytest.fixture(scope="module")
def binding(planner):
    out = {}
    for name in ("wall_swing", "fastest_low_friction"):
        task = load_task(str(TASKS / f"{name}.yaml"))
        out[name] = (task, planner.plan(task))
    return out


@pytest.mark.parametrize("name", ["wall_swing", "fastest_low_friction"])
def test_binding_task_converges_and_its_residuals_hold_independently(binding, name):
    task, plan = binding[name]
    assert plan.solver.success, plan.solver.message
    res = ind.dynamics_residuals(task, plan)
    cone = ind.cone_use(task, plan)
    knots, mids = ind.box_excess(task, plan)
    res.update(pyramid=cone.pyramid_violation, gain_bound=cone.bound_violation,
               box_knots=knots, box_midpoints=mids, on_terrain=ind.foot_on_terrain(task, plan),
               foot_fixed=ind.foot_fixed_in_contact(plan), flight_force=ind.force_in_flight(task, plan),
               dt_low=-ind.dt_use(task, plan)[0], dt_high=-ind.dt_use(task, plan)[1],
               final_com=float(np.abs(plan.com[-1] - task.goal.com).max()))
    bad = {k: v for k, v in res.items() if not v <= TOL}
    assert not bad, bad


@pytest.mark.parametrize("name", ["wall_swing", "fastest_low_friction"])
def test_binding_task_is_clear_of_the_sharp_terrain_between_knots(binding, name):
    task, plan = binding[name]
    foot, body, when = ind.dense_clearance(task, plan, samples=80)
    assert foot >= -1e-6, f"foot {foot:.4f} m inside the terrain at t = {when:.3f} s"
    assert body > 0.0


def test_friction_cone_binds(binding):
    for name in ("wall_swing", "fastest_low_friction"):
        task, plan = binding[name]
        assert ind.cone_use(task, plan).friction_use >= 1.0 - BINDS, name


def test_force_bound_binds(binding):
    task, plan = binding["fastest_low_friction"]
    assert ind.cone_use(task, plan).force_use >= 1.0 - BINDS


def test_kinematic_box_binds(binding):
    for name in ("wall_swing", "fastest_low_friction"):
        task, plan = binding[name]
        assert ind.box_excess(task, plan)[0] >= -BINDS, name


def test_dt_bounds_bind(binding):
    for name in ("wall_swing", "fastest_low_friction"):
        task, plan = binding[name]
        low, high = ind.dt_use(task, plan)
        assert low <= BINDS and high <= BINDS, (name, low, high)


def test_wall_lies_between_flight_knots_and_the_foot_skims_it(binding):
    """Only the between-knot clearance protects the wall: no knot is above it, the foot
    passes it between two knots, and it passes low (the constraint is active, not slack)."""
    task, plan = binding["wall_swing"]
    wall = task.terrain.features[0]
    y = plan.foot[:, 1]
    over = [k for k in range(plan.n_knots - 1)
            if min(y[k], y[k + 1]) < wall.start and max(y[k], y[k + 1]) > wall.end]
    assert len(over) == 1, "the foot should cross the wall once, between two knots"
    assert not np.any((y >= wall.start) & (y <= wall.end)), "a knot lies on the wall"
    k = over[0]
    s = (wall.start + wall.end) / 2 - y[k]
    z_at_wall = plan.foot[k, 2] + s / (y[k + 1] - y[k]) * (plan.foot[k + 1, 2] - plan.foot[k, 2])
    assert wall.height <= z_at_wall <= wall.height + 0.03


@pytest.fixture(scope="module")
def fast_swing(planner):
    task = load_task(str(TASKS / "fast_wall_swing.yaml"))
    return task, planner.plan(task)


def test_a_fast_swing_over_a_sharp_wall_stays_clear_between_knots(fast_swing):
    """The travel-grown clearance (foot samples_per_interval, dilation = radius + travel / M)
    does not cap the foot's travel per interval, yet keeps every point between knots out of
    the sharp wall: the crossing interval is longer than the old cap (0.16 m, eight wall widths;
    the solution's own length, about 0.2 m, moves by 1e-4 m with the derivatives' rounding), no
    knot is on the wall, and a dense check (80 points per interval, sharp terrain) finds the
    foot nowhere inside it."""
    task, plan = fast_swing
    assert plan.solver.success, plan.solver.message
    wall = task.terrain.features[0]
    y = plan.foot[:, 1]
    over = [k for k in range(plan.n_knots - 1)
            if min(y[k], y[k + 1]) < wall.start and max(y[k], y[k + 1]) > wall.end]
    assert len(over) == 1 and not np.any((y >= wall.start) & (y <= wall.end))
    travel = np.linalg.norm(plan.foot[over[0] + 1] - plan.foot[over[0]])
    assert travel > 0.16  # the old fixed per-interval cap
    assert travel > 5 * (wall.end - wall.start)
    foot, body, when = ind.dense_clearance(task, plan, samples=80)
    assert foot >= -1e-6, f"foot {foot:.4f} m inside the terrain at t = {when:.3f} s"
    assert body > 0.0
    res = ind.dynamics_residuals(task, plan)
    assert max(res.values()) <= TOL, res


def test_the_objective_is_the_cost_written_out_at_the_solution(binding):
    """o(x) as solved equals the task's cost recomputed from the plan's knots: Σ |Δp/h|² h over
    flight intervals (wall_swing, cost.limb_velocity = 1: eq. (3)'s limb velocity is the foot's
    displacement per second), and Σ h (fastest_low_friction, cost.duration = 1)."""
    task, plan = binding["wall_swing"]
    flights = task.phases.flight_intervals
    step = np.diff(plan.foot, axis=0)
    limb = sum(float(step[k] @ step[k]) / plan.dt[k] for k in flights)
    assert plan.solver.objective == pytest.approx(task.cost.limb_velocity * limb, rel=1e-6)
    task, plan = binding["fastest_low_friction"]
    assert plan.solver.objective == pytest.approx(task.cost.duration * plan.dt.sum(), rel=1e-9)
