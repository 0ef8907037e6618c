"""The limb: (e) forward-Euler foot kinematics in flight, eq. (3), and (h) the kinematic box
in the body frame, eq. (6), at every knot (knot 0 too: the initial foot is free) and at every
interval's midpoint of the interpolated motion (CoM and foot linear, orientation by slerp),
where fast turns would otherwise swing the foot out of the box between knots.
"""
from __future__ import annotations

from hopper_planner import quaternion as Q
from hopper_planner.formulation.context import NlpContext


def build(nlp: NlpContext) -> None:
    t, ph, C, k_ = nlp.task, nlp.phases, nlp.constraints, nlp.knots
    for j, k in enumerate(ph.flight_intervals):  # (e) eq. (3)
        C.add("foot_kinematics", k_.foot[k + 1] - k_.foot[k] - k_.limb_velocity[j] * k_.dt[k],
              0.0, 0.0, k)
    lower, upper = t.robot.box_lower, t.robot.box_upper
    relative = nlp.traced("leg_in_body", lambda qk, pk, ck: Q.rotate_inverse(qk, pk - ck),
                          (4, 3, 3))
    for k in range(ph.n_knots):  # (h) eq. (6): lb <= R_kᵀ (p_k - c_k) <= ub
        C.add("kinematic_box", relative(k_.quat[k], k_.foot[k], k_.com[k]), lower, upper, k)
    midpoint = nlp.traced(
        "leg_in_body_midpoint", lambda qa, b, pa, pb, ca_, cb: Q.rotate_inverse(
            Q.multiply(qa, Q.half_turn(Q.cayley(b))), (pa + pb - ca_ - cb) / 2.0),
        (4, 3, 3, 3, 3, 3))
    for k in range(ph.n_intervals):
        C.add("kinematic_box_midpoint", midpoint(k_.quat[k], k_.beta[k], k_.foot[k],
                                                 k_.foot[k + 1], k_.com[k], k_.com[k + 1]),
              lower, upper, k)
