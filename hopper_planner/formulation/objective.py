"""The objective o(x) of eq. (1). Zero by default: the paper's feasibility problem (Table I,
"Objective 0ᵀ"). Its conclusion's future work, as optional weights: ``cost.force`` adds
Σ_k |f_k / m g|² (h_{k-1} + h_k)/2, ``cost.limb_velocity`` adds Σ |ṗ_i|² h_i and
``cost.duration`` adds the total time Σ h_i (the fastest maneuver the constraints allow).
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext


def build(nlp: NlpContext) -> None:
    t, ph, k_ = nlp.task, nlp.phases, nlp.knots
    w = t.cost
    total = ca.SX(0.0)
    if w.force > 0.0:
        weight = t.robot.weight
        for k in range(ph.n_knots):
            span = (k_.dt[k - 1] if k > 0 else 0.0) + (k_.dt[k] if k < ph.n_intervals else 0.0)
            total += w.force * ca.sumsqr(nlp.force[k] / weight) * span / 2.0
    if w.limb_velocity > 0.0:
        for j, k in enumerate(ph.flight_intervals):
            total += w.limb_velocity * ca.sumsqr(k_.limb_velocity[j]) * k_.dt[k]
    if w.duration > 0.0:
        total += w.duration * sum(k_.dt)
    nlp.objective = total


def is_feasibility_problem(task) -> bool:
    """True when the objective is identically zero (every cost weight is zero)."""
    return task.cost.force == 0.0 and task.cost.limb_velocity == 0.0 and task.cost.duration == 0.0
