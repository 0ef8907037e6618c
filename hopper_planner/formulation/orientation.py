"""Orientation constraints (Case 3's "orientation π about x in the middle of the first flight",
and a final orientation): q_k = target on three components (NOTES trap 5), i.e.
vec(target⁻¹ ⊗ q_k) = 0 and its scalar part >= 0 — the Cayley update keeps q_k unit already,
so a fourth equality would over-determine the problem.
"""
from __future__ import annotations

import casadi as ca

from hopper_planner import quaternion as Q
from hopper_planner.formulation.context import NlpContext


def orientation_target(nlp: NlpContext, name: str, knot: int, target) -> None:
    error = Q.multiply(Q.conjugate(target), nlp.knots.quat[knot])
    nlp.constraints.add(name, error[1:], 0.0, 0.0, knot)
    nlp.constraints.add(name + "_sign", error[0], 0.0, ca.inf, knot)


def build(nlp: NlpContext) -> None:
    t, ph = nlp.task, nlp.phases
    q0 = nlp.knots.quat[0]
    for c in t.constraints.orientation:  # a turn about a world axis applied to q_0
        knot = ph.flight_phases[c.flight_phase].knot_at(c.at)
        turn = ca.DM(Q.from_axis_angle(c.axis_vector(), c.angle))
        orientation_target(nlp, "orientation", knot, Q.multiply(turn, q0))
