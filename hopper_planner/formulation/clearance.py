"""(g) The foot above the terrain, eq. (5), at flight knots — and clearance between knots, the
paper's warning in Case 1 ("the interpolated motion might intersect the obstacle").

Between knots the foot and the CoM move linearly. At ``samples_per_interval`` = M evenly spaced
points of each interval (knots included) the foot must clear the terrain envelope dilated by
ρ_f, and the CoM must clear the envelope dilated by r + ρ_b by the body radius r (a sphere
enclosing the cuboid), while each interval's horizontal travel is at most M ρ. Then no point
between samples can be closer than the margin to the sharp terrain (docs/formulation.md).
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext


def _samples(a, b, fractions: list[float]) -> list:
    return [a + s * (b - a) for s in fractions]


def build(nlp: NlpContext) -> None:
    t, ph, C, k_ = nlp.task, nlp.phases, nlp.constraints, nlp.knots
    terrain, opt = t.terrain, t.formulation.clearance
    m = opt.samples_per_interval
    rho_f, rho_b = opt.foot_dilation, opt.body_dilation
    radius = t.robot.body_radius
    fractions = [j / m for j in range(1, m)]
    spaced = not terrain.is_flat()  # on flat terrain every envelope equals the terrain

    # foot: flight knots (eq. 5), then the samples inside every flight interval
    foot_points = [k_.foot[k] for k in ph.flight_set]
    foot_knots = list(ph.flight_set)
    for k in ph.flight_intervals:
        foot_points += _samples(k_.foot[k], k_.foot[k + 1], fractions)
    foot_clear = _clearance(nlp, foot_points, 0.0, rho_f)
    # body: a sphere of radius r about the CoM, at knots 1..N and inside every interval
    body_points = list(k_.com[1:])
    for k in range(ph.n_intervals):
        body_points += _samples(k_.com[k], k_.com[k + 1], fractions)
    body_clear = _clearance(nlp, body_points, radius, radius + rho_b)

    per = len(fractions)
    for j, k in enumerate(foot_knots):
        C.add("foot_clearance", foot_clear[j], opt.foot_margin, ca.inf, k)
    for i, k in enumerate(ph.flight_intervals):
        start = len(foot_knots) + i * per
        C.add("foot_clearance", foot_clear[start:start + per], opt.foot_margin, ca.inf, k)
        if spaced:
            a, b = k_.foot[k], k_.foot[k + 1]
            C.add("foot_sample_spacing", ca.sumsqr(b[:2] - a[:2]), -ca.inf, (m * rho_f) ** 2, k)
    n_knots = ph.n_knots - 1
    for j in range(n_knots):
        C.add("body_clearance", body_clear[j], opt.body_margin, ca.inf, j + 1)
    for k in range(ph.n_intervals):
        start = n_knots + k * per
        C.add("body_clearance", body_clear[start:start + per], opt.body_margin, ca.inf, k)
        if spaced:
            a, b = k_.com[k], k_.com[k + 1]
            C.add("body_sample_spacing", ca.sumsqr(b[:2] - a[:2]), -ca.inf, (m * rho_b) ** 2, k)


def _clearance(nlp: NlpContext, points: list, radius: float, dilation: float):
    """z - radius - E_dilation(xy) at every point, one batched terrain call; (1, M)."""
    if not points:
        return ca.SX(1, 0)
    p = nlp.rows(points)
    return p[2, :] - radius - nlp.task.terrain.envelope(p[:2, :], dilation)
