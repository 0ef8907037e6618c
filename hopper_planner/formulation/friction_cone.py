"""(f) The contact force in the vertex form of the linearised friction cone, eq. (4):
f_k = m g Σ_i γ_i (n + μ t_i) with t_i ∈ {±t1, ±t2}, the terrain frame taken at the contact
location of the stance knot k belongs to; zero at flight and landing knots. The gains γ are
variables (C) with bounds (j), so the unilateral and friction constraints hold by construction.
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext
from hopper_planner.formulation.knots import N_RAYS


def cone_rays(nlp: NlpContext) -> list[list]:
    """Per contact phase, the four extreme rays n ± μ t1, n ± μ t2 (SX (3,) each)."""
    mu = nlp.task.robot.friction_coefficient
    stance = nlp.knots.stance
    n, t1, t2 = nlp.faces.normal_frame(nlp.rows([r[:2] for r in stance]))
    return [[n[:, s] + mu * t1[:, s], n[:, s] - mu * t1[:, s],
             n[:, s] + mu * t2[:, s], n[:, s] - mu * t2[:, s]] for s in range(len(stance))]


def build(nlp: NlpContext) -> None:
    """Set ``nlp.force``: the force expression at every knot."""
    ph, weight = nlp.phases, nlp.task.robot.weight
    rays = cone_rays(nlp)
    gamma_index = {k: i for i, k in enumerate(ph.contact_set)}
    zero = ca.DM.zeros(3, 1)
    force = []
    for k in range(ph.n_knots):
        if k not in gamma_index:
            force.append(zero)
            continue
        r = rays[ph.stance_of_knot[k]]
        g = nlp.knots.gamma[gamma_index[k]]
        force.append(weight * sum(g[i] * r[i] for i in range(N_RAYS)))
    nlp.force = force
