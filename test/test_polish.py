"""The projection of a feasibility problem's kept iterate onto its constraints
(hopper_planner/polish.py): Gauss-Newton steps that square the residual, keep variables at
their bounds, and pull violated inequality rows onto their bound."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from hopper_planner.polish import Steps, project
from hopper_planner.solver import bound_violation


def _problem():
    """x (4,): a circle x0² + x1² = 1 and a curve x2 = x0 x1 (equalities), x0 + x3 <= 1.2;
    x2 >= 0.1. Returns (jac_g, bounds)."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", 0)
    g = ca.vertcat(x[0] ** 2 + x[1] ** 2 - 1.0, x[2] - x[0] * x[1], x[0] + x[3])
    jac_g = ca.Function("jac_g", [x, p], [g, ca.jacobian(g, x)])
    bounds = (np.array([-2.0, -2.0, 0.1, -2.0]), np.full(4, 2.0),
              np.array([0.0, 0.0, -np.inf]), np.array([0.0, 0.0, 1.2]))
    return jac_g, bounds


def _violation(bounds):
    return lambda x, g: bound_violation(x, g, *bounds)


def test_each_step_squares_the_residual_down_to_round_off():
    jac_g, bounds = _problem()
    x0 = np.array([0.99, 0.141 + 1e-3, 0.99 * 0.141 + 5e-4, 0.0])  # ~3e-4 off both curves
    v0 = _violation(bounds)(x0, np.asarray(jac_g(x0, [])[0]).ravel())
    history = [v0]
    for steps in (1, 2, 3):
        history.append(project(jac_g, x0, np.zeros(0), bounds, _violation(bounds), 0.0,
                               Steps(steps, 1e-14)).violation)
    assert history[1] < 10 * history[0] ** 2, history  # quadratic, not linear, convergence
    assert history[2] < 10 * history[1] ** 2 or history[2] < 1e-14, history
    assert history[-1] < 1e-14, history


def test_a_variable_at_its_bound_stays_and_a_violated_inequality_reaches_its_bound():
    """x2 sits on its lower bound 0.1: the step moves the others only; x0 + x3 = 1.25 > 1.2
    is pulled onto 1.2 with the circle and the curve held."""
    jac_g, bounds = _problem()
    x0 = np.array([0.99494, 0.10051 + 1e-4, 0.1, 1.25 - 0.99494])
    out = project(jac_g, x0, np.zeros(0), bounds, _violation(bounds), 1e-12, Steps(8, 1e-14))
    g = np.asarray(jac_g(out.x, [])[0]).ravel()
    assert out.x[2] == 0.1
    assert abs(g[0]) < 1e-10 and abs(g[1]) < 1e-10 and g[2] <= 1.2 + 1e-10, (g, out)
    assert out.violation < 1e-10 and out.steps >= 1


def test_no_step_is_taken_that_does_not_lower_the_violation():
    """From a point where the linearisation overshoots (the circle's centre side, far off),
    a step that raises the violation is refused: the input comes back, 0 steps."""
    jac_g, bounds = _problem()
    x0 = np.array([1e-3, 1e-3, 0.2, 0.0])            # grad of the circle row is ~0 here
    out = project(jac_g, x0, np.zeros(0), bounds, _violation(bounds), 0.0, Steps(3, 1e-14))
    assert out.steps == 0 and np.array_equal(out.x, x0)


def test_a_step_that_overshoots_is_halved_until_it_lowers_the_violation():
    """atan(x) = 0 from x = 2: the full step lands at -3.54, further off (|atan| 1.30 > 1.11);
    with no halving the projection stops there (0 steps), with halvings the first step is
    halved to -0.77 and the next ones converge to round-off."""
    x = ca.SX.sym("x", 1)
    jac_g = ca.Function("jac_g", [x, ca.SX.sym("p", 0)], [ca.atan(x), ca.jacobian(ca.atan(x), x)])
    bounds = (np.array([-10.0]), np.array([10.0]), np.zeros(1), np.zeros(1))
    x0, p = np.array([2.0]), np.zeros(0)
    stuck = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(8, 1e-14, 0))
    assert stuck.steps == 0 and np.array_equal(stuck.x, x0)
    once = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(1, 1e-14, 2))
    assert once.steps == 1 and np.isclose(once.x[0], 2.0 - 0.5 * np.arctan(2.0) * 5.0)
    out = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(8, 1e-14, 2))
    assert out.violation <= 1e-13 and abs(out.x[0]) < 1e-13, out
    # one slow (halved) step in a row allowed: it ends there, short of the target; two: the
    # next (full, 0.66 -> 0.27: fast at a slow ratio of 0.5) step resets the count and it
    # converges; at a slow ratio of 0.1 that step is slow too and it ends after it
    ended = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(8, 1e-14, 2, 1, 0.5))
    assert ended.steps == 1 and ended.violation > 0.5, ended
    kept_on = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13,
                      Steps(8, 1e-14, 2, 2, 0.5))
    assert kept_on.violation <= 1e-13, kept_on
    strict = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(8, 1e-14, 2, 2, 0.1))
    assert strict.steps == 2 and strict.violation > 0.1, strict
    # from further off than start_within (atan(2) = 1.11 > 1): no step at all
    far = project(jac_g, x0, p, bounds, _violation(bounds), 1e-13, Steps(8, 1e-14, 2, 2, 0.5, 1.0))
    assert far.steps == 0 and np.array_equal(far.x, x0), far


def test_a_kept_iterate_is_projected_onto_the_constraints(planner, solved):
    """The obstacle task with no grace (the first iterate within half the constraint tolerance
    is the plan): without the polish it ends between feasible_stop_tolerance and the
    constraint tolerance (6.6e-7 measured); with it, at most feasible_stop_tolerance (7.8e-14),
    in as many iterations, and the plan says how many steps it took."""
    from hopper_planner.schedule_search import concrete_task

    task, plan = solved["obstacle"]
    task = concrete_task(task, plan)
    graceless = dataclasses.replace(task.solver, feasible_grace_iterations=0)
    kept = planner.plan(task.replace(solver=dataclasses.replace(graceless, polish_steps=0)))
    polished = planner.plan(task.replace(solver=graceless))
    tolerance = task.solver.feasible_stop_tolerance
    assert kept.solver.success and task.solver.constraint_tolerance > \
        kept.solver.max_violation > tolerance, kept.solver
    assert polished.solver.success and polished.solver.max_violation <= tolerance, polished.solver
    assert polished.solver.iterations == kept.solver.iterations
    assert polished.solver.polish_steps >= 1 and kept.solver.polish_steps == 0
    assert "Gauss-Newton" in polished.solver.message
