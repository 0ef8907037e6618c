"""Variables (A)-(E) of Section II-B on the knots of the phase schedule, with their bounds (i),
(j), and the initial state (b) as parameters: c_0 and q_0 are constants of the NLP (the
paper's "implicitly enforced").
"""
from __future__ import annotations

import casadi as ca

from hopper_planner import quaternion as Q
from hopper_planner.formulation.context import KnotVariables, NlpContext

N_RAYS = 4  # vertex form of the linearised friction cone, eq. (4): ±t1, ±t2


def xy_bounds(nlp: NlpContext) -> tuple[list[float], list[float]]:
    """Horizontal bounds of every position variable: where the terrain's smooth faces are
    valid (a gridded map), less the map margin; unbounded on analytic terrain."""
    terrain = nlp.task.terrain
    if terrain.extent() is None:
        return [-ca.inf, -ca.inf], [ca.inf, ca.inf]
    m = nlp.task.formulation.height_map.map_margin
    x0, x1, y0, y1 = terrain.valid_extent()
    return [x0 + m, y0 + m], [x1 - m, y1 - m]


def declare(nlp: NlpContext) -> KnotVariables:
    """Declare the decision variables and the initial-state parameters."""
    t, ph, V = nlp.task, nlp.phases, nlp.variables
    n_int = ph.n_intervals
    xy_lo, xy_hi = xy_bounds(nlp)
    lo3 = [xy_lo[0], xy_lo[1], -ca.inf]
    hi3 = [xy_hi[0], xy_hi[1], ca.inf]
    com = V.add("com", n_int, 3, lo3, hi3)
    # unit by the Cayley update; a loose box on the components steadies IPOPT's iterates
    bound = t.formulation.quaternion_component_bound
    quat = V.add("quat", n_int, 4, -bound, bound)
    beta = V.add("beta", n_int, 3, -ca.inf, ca.inf)
    dt = V.add("dt", n_int, 1, t.schedule.dt_min, t.schedule.dt_max)                  # (i)
    gamma = V.add("gamma", len(ph.contact_set), N_RAYS, 0.0, t.robot.force_gain_max)  # (j)
    stance = V.add("stance", len(ph.contact_phases), 3, lo3, hi3)
    flight_foot = V.add("flight_foot", len(ph.flight_set), 3, lo3, hi3)
    limb_velocity = V.add("limb_velocity", len(ph.flight_intervals), 3, -ca.inf, ca.inf)

    c0 = nlp.params.add("initial_com", 3)
    q0 = nlp.params.add("initial_orientation", 4)
    flight_index = {k: i for i, k in enumerate(ph.flight_set)}
    foot = [stance[ph.stance_of_knot[k]] if ph.stance_of_knot[k] is not None
            else flight_foot[flight_index[k]] for k in range(ph.n_knots)]
    return KnotVariables(com=[c0] + com, quat=[q0] + quat, beta=beta,
                         alpha=[Q.cayley(b) for b in beta], dt=dt, gamma=gamma, stance=stance,
                         flight_foot=flight_foot, limb_velocity=limb_velocity, foot=foot)
