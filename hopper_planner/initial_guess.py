"""The automatic initial guess: "linearly spaced positions of the CoM and limb" (Section III).

Built from the task alone, with no per-task tuning: contact locations evenly spaced from start
to goal (moved out of gaps to the side their flight assigns), the foot on an arc over the
terrain envelope in flight, the CoM the nominal height above it, orientations turning at a
constant rate towards each orientation target, and forces carrying the weight.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from hopper_planner import quaternion as Q
from hopper_planner.formulation import Formulation, GapAssignment, assign_gaps
from hopper_planner.errors import TaskError
from hopper_planner.guess_dynamics import cone_gains, consistent_com
from hopper_planner.plan import Plan
from hopper_planner.task import Task
from hopper_planner.terrain.section import section

_ARC_SAMPLES = 25  # points along a flight to find the highest terrain under it


def landing_dilation(t: Task) -> float:
    """The dilation a typical touchdown sees: the foot radius plus the spacing of the samples
    of a nominal flight interval (nominal hop over nominal knots, M samples)."""
    s, c = t.schedule, t.formulation.clearance
    return c.foot_radius + s.nominal_hop_length / (s.nominal_knots_per_phase * c.samples_per_interval)


def contact_stations(t: Task, gaps: list[GapAssignment]) -> np.ndarray:
    """Guessed contact locations (n_contacts, 3): evenly spaced along the way from start to
    goal, kept on the side of each gap its flight assigns, and moved to the nearest landable
    ground (terrain/section.py: no wall, crest or edge within the landing dilation)."""
    n = t.schedule.steps
    way = section(t, t.formulation.gap_detection.step, landing_dilation(t))
    length = float(way.s[-1])
    ideal = np.linspace(0.0, length, n) if n > 1 else np.zeros(1)
    low, high = np.full(n, 0.0), np.full(n, length)
    margin = t.formulation.clearance.gap_edge_margin
    offset = float(way.direction @ way.start)
    for g in gaps:  # bands run along the way: their coordinate is offset + s
        for i in range(n):
            if g.before(i):
                high[i] = min(high[i], g.band.start - margin - offset)
            else:
                low[i] = max(low[i], g.band.end + margin - offset)
    stations = np.clip(ideal, low, high)
    last = n - 1
    for i in range(n):
        if i == last and n > 1:
            continue  # the last foothold stays under the goal (at rest the CoM stands on it)
        allowed = way.landable & (way.s >= low[i]) & (way.s <= high[i])
        if allowed.any() and not way.landable_at(stations[i]):
            candidates = way.s[allowed]
            stations[i] = float(candidates[np.argmin(np.abs(candidates - stations[i]))])
    xy = way.xy(stations)
    z = t.terrain.numeric("surface", xy)
    return np.column_stack([xy, z])


def _flight_bump(t: Task, a: np.ndarray, b: np.ndarray, intervals: int) -> float:
    """Apex height of the foot arc above the chord from a to b (3,), clearing the envelope
    (dilated as the clearance dilates it for a flight of `intervals` intervals)."""
    s = np.linspace(0.0, 1.0, _ARC_SAMPLES)
    chord = a[None, :] + s[:, None] * (b - a)[None, :]
    clearance = t.formulation.clearance
    per_interval = np.linalg.norm(b[:2] - a[:2]) / intervals
    dilation = clearance.foot_radius + per_interval / clearance.samples_per_interval
    envelope = t.terrain.numeric("envelope", chord[:, :2], dilation)
    need = np.max(envelope - chord[:, 2])
    return max(0.0, need) + t.guess.flight_clearance


def _orientation_guess(t: Task) -> tuple[np.ndarray, np.ndarray]:
    """Knot orientations (N+1, 4) turning at a constant rate to each orientation target, and
    the cumulative turn angle (N+1,) they describe (which quaternions alone lose mod 2π)."""
    ph = t.phases
    q0 = np.asarray(t.initial.orientation)
    quats = np.tile(q0, (ph.n_knots, 1))
    turned = np.zeros(ph.n_knots)
    k = np.arange(ph.n_knots)
    for c in t.constraints.orientation:
        flight = ph.flight_phases[c.flight_phase]
        target = flight.knot_at(c.at)
        rate = c.angle / max(target - flight.start, 1)
        angle = np.clip(k - flight.start, 0, flight.end - flight.start) * rate
        turn = np.array([Q.from_axis_angle(c.axis_vector(), a) for a in angle])
        quats = Q.multiply(turn, quats)
        turned += np.abs(angle)
    if t.goal.orientation is not None and not t.constraints.orientation:
        quats = Q.slerp(q0, np.asarray(t.goal.orientation), np.linspace(0, 1, ph.n_knots))
        turned = Q.angle_between(quats, q0)
    for i in range(1, ph.n_knots):  # keep consecutive quaternions in one hemisphere
        if np.dot(quats[i], quats[i - 1]) < 0.0:
            quats[i] = -quats[i]
    return quats, turned


def _flight_time(t: Task, bump: float, turn: float) -> float:
    """Guessed flight duration: long enough to rise by `bump` ballistically, and to turn by
    `turn` at ``schedule.turn_utilisation`` of the largest turn per interval."""
    s = t.schedule
    ballistic = math.sqrt(8.0 * bump / t.robot.gravity)
    per_interval = s.turn_utilisation * s.max_turn_per_interval
    rotating = turn / per_interval * s.dt_max
    return max(ballistic, rotating)


def build_initial_guess(form: Formulation, t: Task) -> np.ndarray:
    """The guess vector x0 for `form`, for task `t` (of the structure `form` was built for)."""
    ph = t.phases
    r = t.robot
    stations = contact_stations(t, assign_gaps(t))
    travel = stations[-1, :2] - stations[0, :2]
    direction = travel / np.linalg.norm(travel) if np.linalg.norm(travel) > 1e-9 else np.zeros(2)
    lean = 0.5 * r.kinematic_box_size[0] / 2.0  # CoM shift over the foot during stance
    quats, turned = _orientation_guess(t)

    dt = np.full(ph.n_intervals, np.clip(t.guess.dt, t.schedule.dt_min, t.schedule.dt_max))
    foot = np.zeros((ph.n_knots, 3))
    com = np.zeros((ph.n_knots, 3))
    for phase in ph.phases:
        span = np.arange(phase.start, phase.end + 1)
        k_phase = phase.end - phase.start
        s = (span - phase.start) / k_phase
        if phase.kind == "contact":
            j = phase.index
            foot[span] = stations[j]
            start_xy = stations[j, :2] - (lean * direction if j > 0 else 0.0)
            end_xy = stations[j, :2] + (lean * direction if j < t.schedule.steps - 1 else 0.0)
            if j == 0:
                start_xy = np.asarray(t.initial.com[:2])
            if j == t.schedule.steps - 1:
                end_xy = np.asarray(t.goal.com[:2])
            com[span, :2] = start_xy + s[:, None] * (end_xy - start_xy)
            com[span, 2] = stations[j, 2] + r.nominal_height
            continue
        a, b = stations[phase.index], stations[phase.index + 1]
        bump = _flight_bump(t, a, b, k_phase)
        flight_time = _flight_time(t, bump, float(turned[phase.end] - turned[phase.start]))
        dt[phase.intervals] = np.clip(flight_time / k_phase, t.schedule.dt_min, t.schedule.dt_max)
        flight_time = float(np.sum(dt[phase.intervals]))
        rise = max(bump, r.gravity * flight_time ** 2 / 8.0)
        start_xy = a[:2] + lean * direction
        end_xy = b[:2] - lean * direction
        com[span, :2] = start_xy + s[:, None] * (end_xy - start_xy)
        com[span, 2] = (a[2] + s * (b[2] - a[2])) + r.nominal_height + 4.0 * s * (1.0 - s) * rise
    com[0] = t.initial.com
    com[-1] = t.goal.com
    # the sketch made dynamically consistent (guess_dynamics): ballistic flights, pushing stances
    com, force = consistent_com(t, com, dt, foot, t.guess.force_weight, t.guess.leg_rounds)
    for phase in ph.flight_phases:
        # the foot rides at the centre of the leg box, corrected to meet the contact locations
        span = np.arange(phase.start, phase.end + 1)
        s = (span - phase.start) / (phase.end - phase.start)
        a, b = stations[phase.index], stations[phase.index + 1]
        leg = Q.rotate(quats[span], np.broadcast_to(r.box_center, (span.size, 3)))
        riding = com[span] + leg
        foot[span] = (riding + (1.0 - s)[:, None] * (a - riding[0])[None, :]
                      + s[:, None] * (b - riding[-1])[None, :])
    return _pack(form, t, com, quats, foot, force, dt, stations)


def _pack(form: Formulation, t: Task, com: np.ndarray, quats: np.ndarray, foot: np.ndarray,
          force: np.ndarray, dt: np.ndarray, stations: np.ndarray) -> np.ndarray:
    """The vector x of knot arrays — com, quats (N+1, 4; consecutive ones in one hemisphere),
    foot, force (N+1, 3), dt (N,), stations (steps, 3): the contact locations — with the
    NLP's own variables derived from them: β by the inverse Cayley map of each increment
    (eq. 15), γ from the forces in the terrain frames at the stations (eq. 4), the limb
    velocities from the flight foot's motion."""
    ph = t.phases
    alpha = Q.multiply(Q.conjugate(quats[:-1]), quats[1:])
    beta = Q.cayley_inverse(alpha)
    contact = list(ph.contact_set)
    normals, tangents = _terrain_frames(t, stations[[ph.stance_of_knot[k] for k in contact], :2])
    return form.variables.pack({
        "com": com[1:], "quat": quats[1:], "beta": beta, "dt": dt,
        "gamma": cone_gains(t, force[contact], normals, tangents),
        "stance": stations, "flight_foot": foot[list(ph.flight_set)],
        "limb_velocity": np.array([(foot[k + 1] - foot[k]) / dt[k]
                                   for k in ph.flight_intervals]).reshape(-1, 3),
    })


def plan_fits(t: Task, plan: Plan) -> Optional[str]:
    """None when `plan`'s knots can start task `t`'s NLP (as many knots, contact at the same
    knots), else why not."""
    ph = t.phases
    if plan.n_knots != ph.n_knots:
        return f"the plan has {plan.n_knots} knots, the task's schedule {ph.n_knots}"
    if not np.array_equal(np.asarray(plan.contact, bool), np.asarray(ph.in_contact(), bool)):
        return "the plan's contact knots are not the task's schedule's"
    return None


def guess_from_plan(form: Formulation, t: Task, plan: Plan) -> np.ndarray:
    """The vector x of a plan's knots (a plan file: a warm start across processes), for task
    `t` of the same schedule (:func:`plan_fits`); the start and goal are the new task's bounds
    (the planner clips x into them). Raises TaskError when the plan does not fit."""
    why = plan_fits(t, plan)
    if why is not None:
        raise TaskError("warm_start", why)
    ph = t.phases
    quats = np.asarray(plan.quat_wxyz, float).copy()
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    for i in range(1, quats.shape[0]):  # keep consecutive quaternions in one hemisphere
        if np.dot(quats[i], quats[i - 1]) < 0.0:
            quats[i] = -quats[i]
    foot = np.asarray(plan.foot, float)
    stations = np.array([foot[phase.start] for phase in ph.phases if phase.kind == "contact"])
    dt = np.clip(np.diff(plan.t), t.schedule.dt_min, t.schedule.dt_max)
    return _pack(form, t, np.asarray(plan.com, float), quats, foot,
                 np.asarray(plan.force, float), dt, stations)


def _terrain_frames(t: Task, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Normals (M, 3) and tangents (M, 2, 3) of the smooth surface at points (M, 2), the frame
    of eq. (4) (t1 in the x-z plane, t2 = n x t1), by central differences."""
    step = t.formulation.gap_detection.step
    ex, ey = np.array([step, 0.0]), np.array([0.0, step])
    surface = lambda p: t.terrain.numeric("surface", p)  # noqa: E731
    hx = (surface(xy + ex) - surface(xy - ex)) / (2 * step)
    hy = (surface(xy + ey) - surface(xy - ey)) / (2 * step)
    n = np.stack([-hx, -hy, np.ones_like(hx)], -1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    t1 = np.stack([np.ones_like(hx), np.zeros_like(hx), hx], -1)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    return n, np.stack([t1, np.cross(n, t1)], axis=1)
