"""(g) The foot above the terrain, eq. (5) — at flight knots and between them, the paper's
warning in Case 1 ("the interpolated motion might intersect the obstacle") — and the body.

Between knots the foot and the CoM move linearly. On each interval, M = ``samples_per_interval``
(foot) or ``body_samples_per_interval`` (body) segments split the motion into M + 1 evenly
spaced samples (both ends included); their
horizontal spacing is L / M for an interval that travels L horizontally. Every point of the
interval is within L / M of the two samples around it and no lower than the lower of them, so
requiring at every sample

    foot:  z >= E_{r_f + L/M}(xy) + foot_margin
    body:  z - r_b >= E_{r_b + L/M}(xy) + body_margin   (r_b: sphere enclosing the cuboid)

keeps the whole foot path (a disk of radius r_f = ``foot_radius``) and the whole body sphere
(through a cylinder around it) above the sharp terrain, whatever the travel per interval: a
fast swing only widens the envelope its samples must clear (the dilation is a function of the
motion, no longer a cap on it). E_d is the terrain envelope, an upper bound of the sharp
terrain's maximum over a disk of radius d (terrain/).

Where the foot leaves or meets the ground (lift-off, touchdown) it is on the surface, not above
the envelope: there the first (last) sample is dropped, and instead the ground within the
dilation d of that flight interval must lie within ``landing_flatness`` of the surface's
tangent plane at the foothold (slope g = |∇ surface|):

    E_d(p) - s(p) - g d <= landing_flatness     (nothing rises above the plane: no wall)
    s(p) - g d - F_d(p) <= landing_flatness     (nothing falls away below it: no crest, edge)

with F_d the terrain's floor (a lower bound of its minimum over the disk). On a planar slope
both are zero, so any slope is a foothold (the friction cone decides whether it holds, see
:mod:`.contact`); next to a wall, on a ridge's crest or a step's edge they are not. Then the
segment from the foothold to the next sample, both above the tangent plane and the terrain
within d, stays clear too.
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext


def travel(a, b, smoothing: float):
    """Horizontal distance between two points, smoothed at zero (a differentiable norm)."""
    return ca.sqrt(ca.sumsqr(b[:2] - a[:2]) + smoothing * smoothing)


def _envelope(nlp: NlpContext, xy, dilations: list, knots: list):
    """The envelope at points (2, M) with per-point dilations; where the terrain's envelope
    has a largest dilation (a gridded map), the dilations are kept below it."""
    terrain = nlp.task.terrain
    top = terrain.max_dilation()
    if top is not None:
        for d, k in zip(dilations, knots):
            nlp.constraints.add("dilation_range", d, -ca.inf, top, k)
    return nlp.faces.envelope(xy, ca.horzcat(*dilations))


def build(nlp: NlpContext) -> None:
    t, ph, C, k_ = nlp.task, nlp.phases, nlp.constraints, nlp.knots
    opt = t.formulation.clearance
    m = opt.samples_per_interval
    fractions = [j / m for j in range(m + 1)]
    on_ground = ph.in_contact()
    radius = t.robot.body_radius

    # the foot during every flight interval
    points, dilations, knots = [], [], []
    ends = []  # (foothold, dilation, knot) at lift-off and touchdown
    for k in ph.flight_intervals:
        a, b = k_.foot[k], k_.foot[k + 1]
        d = opt.foot_radius + travel(a, b, opt.travel_smoothing) / m
        for s in fractions:
            if (s == 0.0 and on_ground[k]) or (s == 1.0 and on_ground[k + 1]):
                ends.append((a if s == 0.0 else b, d, k if s == 0.0 else k + 1))
                continue
            points.append(a + s * (b - a))
            dilations.append(d)
            knots.append(k)
    if points:
        foot = nlp.rows(points)
        clear = foot[2, :] - _envelope(nlp, foot[:2, :], dilations, knots)
        for j, k in enumerate(knots):
            C.add("foot_clearance", clear[j], opt.foot_margin, ca.inf, k)
    if ends:
        feet = nlp.rows([p for p, _, _ in ends])
        xy = feet[:2, :]
        d = ca.horzcat(*[d for _, d, _ in ends])
        knots_at = [k for _, _, k in ends]
        surface = nlp.faces.surface(xy)
        gradient = nlp.faces.surface_gradient(xy)
        slope = ca.sqrt(ca.sum1(gradient * gradient) + opt.travel_smoothing ** 2)
        rise = _envelope(nlp, xy, [d[j] for j in range(d.shape[1])], knots_at) - surface - slope * d
        drop = surface - slope * d - nlp.faces.floor(xy, d)
        # a sensed map's uncertainty and envelope reach are allowed on top
        # (terrain.landing_allowance); the uncertainty is a parameter: maps of one window share
        # the compiled NLP
        uncertainty = nlp.params.add("map_uncertainty", 1)
        extra = uncertainty + t.terrain.envelope_reach() * slope
        for j, k in enumerate(knots_at):
            C.add("landing_flatness", ca.vertcat(rise[j], drop[j]) - extra[j], -ca.inf,
                  opt.landing_flatness, k)

    # the body sphere during every interval
    points, dilations, knots = [], [], []
    mb = opt.body_samples_per_interval
    for k in range(ph.n_intervals):
        a, b = k_.com[k], k_.com[k + 1]
        d = radius + travel(a, b, opt.travel_smoothing) / mb
        for s in [j / mb for j in range(mb + 1)]:
            points.append(a + s * (b - a))
            dilations.append(d)
            knots.append(k)
    body = nlp.rows(points)
    clear = body[2, :] - radius - _envelope(nlp, body[:2, :], dilations, knots)
    for j, k in enumerate(knots):
        C.add("body_clearance", clear[j], opt.body_margin, ca.inf, k)
