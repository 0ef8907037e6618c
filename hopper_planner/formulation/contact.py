"""(d) Contact: every contact location lies on the terrain surface, eq. (2), imposed at the
landing knot that starts its contact phase (the foot then stays there: zero limb velocity in
contact, implicit in using one variable per contact phase), on ground no steeper than the
friction cone can stand on, with a margin (|∇ surface| <= ``foothold_slope_share`` μ). Which
footholds the clearance between knots allows (the ground around them flat enough) is in
:mod:`.clearance`.
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext


def build(nlp: NlpContext) -> None:
    stance = nlp.knots.stance
    xy = nlp.rows([r[:2] for r in stance])
    z = nlp.rows([r[2] for r in stance])
    surface = nlp.faces.surface(xy)
    gradient = nlp.faces.surface_gradient(xy)
    slope2 = ca.sum1(gradient * gradient)
    # strictly inside the cone: on ground exactly as steep as mu the weight needs all the
    # friction there is, and such footholds made IPOPT crawl (a 0.7 slope with mu 0.7)
    mu2 = (nlp.task.robot.friction_coefficient * nlp.task.formulation.clearance.foothold_slope_share) ** 2
    for i, phase in enumerate(nlp.phases.contact_phases):
        nlp.constraints.add("foot_on_terrain", z[i] - surface[i], 0.0, 0.0, phase.start)  # eq. (2)
        nlp.constraints.add("foothold_slope", slope2[i], -ca.inf, mu2, phase.start)
