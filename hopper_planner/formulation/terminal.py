"""(c) The desired final state, and "final constraints for the rest of the quantities"
(Section II-B, constraint (c)):

- the final CoM c_N = c_f, as bounds on c_N (:func:`goal_bounds`);
- a final orientation, when given (three quaternion components, NOTES trap 5);
- a final CoM velocity and body angular velocity, as the discrete Legendre transform at the
  last knot defines them (the same momenta eqs. (12) and (14) balance):
  m v_N = m (c_N - c_{N-1})/h - h/2 ∂V/∂c + F⁺_{N-1} and I ω_N = P⁻(α_{N-1}, h) + F⁺_{N-1};
- ``goal.rest``: both velocities zero, the body upright (its z axis within ``max_tilt`` of
  vertical: R_zz = 1 - 2(q_x² + q_y²) >= cos max_tilt), and the last knot in static equilibrium
  — the contact force carries exactly the weight, f_N = m g e_z, through the CoM (foot under
  it) — so that the robot stays at rest after the plan instead of only passing through it.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from hopper_planner import integrators as I
from hopper_planner.formulation.context import NlpContext
from hopper_planner.formulation.orientation import orientation_target
from hopper_planner.nlp import Variables
from hopper_planner.task import Task


def build(nlp: NlpContext) -> None:
    t, C, k_, imp = nlp.task, nlp.constraints, nlp.knots, nlp.impulses
    goal, r = t.goal, t.robot
    n = nlp.phases.n_intervals
    if goal.orientation is not None:
        target = nlp.params.add("goal_orientation", 4)
        orientation_target(nlp, "goal_orientation", n, target)
    if goal.final_velocity is not None:
        v = nlp.params.add("goal_velocity", 3)
        momentum = I.translational_momentum_before(r.mass, r.gravity, k_.com[n - 1], k_.com[n],
                                                   k_.dt[n - 1], imp.force_right[n - 1])
        C.add("final_velocity", momentum / r.mass - v, 0.0, 0.0, n)
    if goal.final_angular_velocity is not None:
        inertia = r.inertia_diagonal
        w = nlp.params.add("goal_angular_velocity", 3)
        momentum = I.body_momentum_before(inertia, k_.alpha[n - 1], k_.dt[n - 1]) \
            + imp.torque_right[n - 1]
        C.add("final_angular_velocity", (momentum - inertia * w) / float(inertia.max()),
              0.0, 0.0, n)
    if goal.rest:
        q = k_.quat[n]
        C.add("final_tilt", 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]),
              math.cos(planned_tilt(t)), ca.inf, n)
        weight = np.array([0.0, 0.0, r.weight])
        C.add("final_support", (nlp.force[n] - weight) / r.weight, 0.0, 0.0, n)
        C.add("final_support_point", k_.com[n][:2] - k_.foot[n][:2], 0.0, 0.0, n)


def planned_tilt(task: Task) -> float:
    """The tilt bound the plan itself keeps: ``goal.max_tilt`` less the orientation error the
    rotational integrator is expected to leave after the task's turns (a flip's θ - sin θ per
    interval adds up), so that the *real* motion ends within max_tilt; at least half of it."""
    from hopper_planner.reachability import turn_lag

    return max(task.goal.max_tilt - turn_lag(task), task.goal.max_tilt / 2.0)


def goal_bounds(variables: Variables, task: Task) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds with (c), c_N = c_f, applied: the goal CoM of `task`."""
    lower, upper = variables.bounds()
    block = variables.blocks["com"]
    last = block.start + (block.shape[0] - 1) * 3
    lower, upper = lower.copy(), upper.copy()
    lower[last:last + 3] = task.goal.com
    upper[last:last + 3] = task.goal.com
    return lower, upper


def structure(task: Task) -> tuple:
    """What of the goal shapes the NLP (the values themselves are parameters and bounds)."""
    g = task.goal
    return (g.orientation is not None, g.rest, planned_tilt(task) if g.rest else None,
            g.final_velocity is not None, g.final_angular_velocity is not None)
