"""(a), (b) The dynamics of the CoM by discrete variational mechanics (Section II-C).

Translation: eq. (13) at knot 0 (with the initial velocity) and the forced discrete
Euler-Lagrange equation (12) at every interior knot. Rotation: the Lie-group update
q_{k+1} = q_k ⊗ cay(β_k) (eq. 15, "lifted": q_k are variables tied by this equality), eq. (16)
at knot 0 and eq. (14) — corrected as NOTES trap 1 says — at interior knots. The discrete forces
come from :func:`hopper_planner.integrators.force_impulses` / ``torque_impulses`` (eq. 11 or the
linear split). Equations are divided by m and by the largest principal inertia (scaling).
The per-interval turn bound |β| ≤ tan(θ_max/4) removes rotation aliasing (NOTES trap 2).
"""
from __future__ import annotations

import math

import casadi as ca

from hopper_planner import integrators as I
from hopper_planner import quaternion as Q
from hopper_planner.formulation.context import Impulses, NlpContext


def impulses(nlp: NlpContext) -> Impulses:
    """The discrete forces of every interval."""
    r, k_ = nlp.task.robot, nlp.knots
    m, g, split = r.mass, r.gravity, nlp.task.formulation.impulse_split
    interval = nlp.traced(
        "interval_impulses",
        lambda qa, qb, ca_, cb, pa, pb, fa, fb, hk: (
            *I.force_impulses(fa, fb, hk, split),
            *I.torque_impulses(qa, qb, ca_, cb, pa, pb, fa, fb, hk, m, g, split)),
        (4, 4, 3, 3, 3, 3, 3, 3, 1))
    out = Impulses([], [], [], [])
    c, q, p, f, h = k_.com, k_.quat, k_.foot, nlp.force, k_.dt
    for k in range(nlp.phases.n_intervals):
        fm, fp, tm, tp = interval(q[k], q[k + 1], c[k], c[k + 1], p[k], p[k + 1], f[k],
                                  f[k + 1], h[k])
        out.force_left.append(fm)
        out.force_right.append(fp)
        out.torque_left.append(tm)
        out.torque_right.append(tp)
    return out


def build(nlp: NlpContext) -> None:
    t, C, k_ = nlp.task, nlp.constraints, nlp.knots
    r = t.robot
    m, g, inertia = r.mass, r.gravity, r.inertia_diagonal
    i_max = float(inertia.max())
    n_int = nlp.phases.n_intervals
    c, q, h = k_.com, k_.quat, k_.dt
    imp = nlp.impulses = impulses(nlp)

    update = nlp.traced("quaternion_update",
                        lambda qa, qb, b: qb - Q.multiply(qa, Q.cayley(b)), (4, 4, 3))
    for k in range(n_int):  # eq. (15): the Lie-group update
        C.add("quaternion_update", update(q[k], q[k + 1], k_.beta[k]), 0.0, 0.0, k)

    # (b), eq. (13): m ċ_0 = p⁺_0
    v0 = nlp.params.add("initial_velocity", 3)
    C.add("translation_initial", v0 - I.translational_momentum_after(
        m, g, c[0], c[1], h[0], imp.force_left[0]) / m, 0.0, 0.0, 0)
    # (a), eq. (12): p⁻_k = p⁺_k
    del_translation = nlp.traced(
        "translation_del", lambda cp, ck, cn, hp, hk, fp, fm: (
            I.translational_momentum_before(m, g, cp, ck, hp, fp)
            - I.translational_momentum_after(m, g, ck, cn, hk, fm)) / m,
        (3, 3, 3, 1, 1, 3, 3))
    for k in range(1, n_int):
        C.add("translation", del_translation(c[k - 1], c[k], c[k + 1], h[k - 1], h[k],
                                             imp.force_right[k - 1], imp.force_left[k]),
              0.0, 0.0, k)

    # (b), eq. (16): I ω_0 + F⁻_0 = P⁺(α_0, h_0)
    w0 = inertia * nlp.params.add("initial_angular_velocity", 3)
    C.add("rotation_initial", (w0 + imp.torque_left[0] - I.body_momentum_after(
        inertia, k_.alpha[0], h[0])) / i_max, 0.0, 0.0, 0)
    # (a), eq. (14) corrected: P⁺(α_k) = P⁻(α_{k-1}) + F⁺_{k-1} + F⁻_k
    del_rotation = nlp.traced(
        "rotation_del", lambda bp, bk, hp, hk, tp, tm: (
            I.body_momentum_before(inertia, Q.cayley(bp), hp) + tp
            - I.body_momentum_after(inertia, Q.cayley(bk), hk) + tm) / i_max,
        (3, 3, 1, 1, 3, 3))
    for k in range(1, n_int):
        C.add("rotation", del_rotation(k_.beta[k - 1], k_.beta[k], h[k - 1], h[k],
                                       imp.torque_right[k - 1], imp.torque_left[k]),
              0.0, 0.0, k)

    # rotation aliasing (NOTES trap 2): at most max_turn_per_interval per interval. In stance
    # the body's roll and pitch (β about the body x and y axes) turn at most
    # max_stance_tilt_per_interval: the zero-cost problem otherwise tumbles the body there at
    # 4-5 rad/s, where the integrator's error grows fast (the torque turns with the body)
    bound = math.tan(t.schedule.max_turn_per_interval / 4.0) ** 2
    tilt = math.tan(t.schedule.max_stance_tilt_per_interval / 4.0) ** 2
    stance = set(range(n_int)) - set(nlp.phases.flight_intervals)
    for k, b in enumerate(k_.beta):
        C.add("turn_per_interval", ca.dot(b, b), -ca.inf, bound, k)
        if k in stance and tilt < bound:  # not as tight as the turn bound: no rows
            C.add("stance_tilt_per_interval", b[0] * b[0] + b[1] * b[1], -ca.inf, tilt, k)
