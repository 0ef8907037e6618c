"""(d) Contact: every contact location lies on the terrain surface, eq. (2), imposed at the
landing knot that starts its contact phase (the foot then stays there: zero limb velocity in
contact, implicit in using one variable per contact phase). Footholds must also be places the
between-knot clearance can leave from and arrive at: the terrain's ρ-neighbourhood may rise at
most ``landing_flatness`` above the surface there.
"""
from __future__ import annotations

import casadi as ca

from hopper_planner.formulation.context import NlpContext


def build(nlp: NlpContext) -> None:
    t, ph, C = nlp.task, nlp.phases, nlp.constraints
    clearance = t.formulation.clearance
    stance = nlp.knots.stance
    xy = nlp.rows([r[:2] for r in stance])
    z = nlp.rows([r[2] for r in stance])
    surface = t.terrain.surface(xy)
    envelope = t.terrain.envelope(xy, clearance.foot_dilation)
    for i, phase in enumerate(ph.contact_phases):
        C.add("foot_on_terrain", z[i] - surface[i], 0.0, 0.0, phase.start)        # eq. (2)
        C.add("landing_flatness", envelope[i] - surface[i], -ca.inf,
              clearance.landing_flatness, phase.start)
