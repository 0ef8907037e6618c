"""Quick checks on a task before any NLP is built: say no fast, with the real reason.

Two kinds, both raising :class:`TaskError` naming the key and the limit:
- necessary conditions of any plan (the start or goal out of the leg's reach of the terrain or
  off the map, the body inside the terrain, a turn the per-interval bound cannot make in the
  knots given, an orientation angle that must be degrees, one step where a flight is needed);
- the planner's stated limits (``schedule.max_hop_length`` per flight,
  ``schedule.max_climb_per_flight`` between footholds, ``schedule.max_steps``): requests beyond
  them are refused rather than attempted for the whole wall time.
Passing them does not prove a plan exists; the solver decides that.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np

from hopper_planner import quaternion as Q
from hopper_planner.errors import TaskError
from hopper_planner.terrain.section import landable_points, section

if TYPE_CHECKING:
    from hopper_planner.task import Task

_DISK_SAMPLES = 21      # per axis, for the leg-reach search over the terrain
_BODY_FACE_SAMPLES = 5  # per body-box edge, for the body-inside-terrain check


def leg_reach(task: "Task") -> float:
    """Largest CoM-to-foot distance the kinematic box allows (farthest box corner)."""
    r = task.robot
    corner = np.abs(r.box_center) + np.asarray(r.kinematic_box_size) / 2.0
    return float(np.linalg.norm(corner))


def leg_reach_min(task: "Task") -> float:
    """Smallest CoM-to-foot distance the kinematic box allows (nearest box point)."""
    r = task.robot
    near = np.maximum(np.abs(r.box_center) - np.asarray(r.kinematic_box_size) / 2.0, 0.0)
    return float(np.linalg.norm(near))


def stance_travel(task: "Task") -> float:
    """Horizontal distance the CoM can cover while the foot stays put: across the leg's reach."""
    return 2.0 * leg_reach(task)


def max_travel(task: "Task", steps: int) -> float:
    """How far `steps` contact phases can carry the CoM: each stance across the leg's reach,
    each flight at most ``schedule.max_hop_length``."""
    return steps * stance_travel(task) + (steps - 1) * task.schedule.max_hop_length


def required_turns(task: "Task", steps: int, knots: int) -> list[tuple[int, int, int, float]]:
    """For each orientation target in knot order: (index, knot before, knot of the target, turn
    needed in rad). The lifted quaternions keep their sign along the plan, so the turn from q_a
    to q_b is 2 arccos(q_a · q_b) — 2π for a full turn, which ends at -q_a."""
    from hopper_planner.phases import PhaseSchedule

    flights = PhaseSchedule(steps, knots).flight_phases
    q0 = np.asarray(task.initial.orientation)
    targets = sorted((flights[c.flight_phase].knot_at(c.at), i, c.target(q0))
                     for i, c in enumerate(task.constraints.orientation)
                     if c.flight_phase < len(flights))
    out, previous_knot, previous_q = [], 0, q0
    for knot, i, q in targets:
        turn = 2.0 * float(np.arccos(np.clip(np.dot(previous_q, q), -1.0, 1.0)))
        out.append((i, previous_knot, knot, turn))
        previous_knot, previous_q = knot, q
    return out


def flight_intervals_between(steps: int, knots: int, a: int, b: int) -> int:
    """Number of flight intervals between knots a and b of the schedule."""
    from hopper_planner.phases import PhaseSchedule

    return sum(1 for i in PhaseSchedule(steps, knots).flight_intervals if a <= i < b)


def _terrain_distance(task: "Task", com: np.ndarray, reach: float) -> float:
    """Distance from com (3,) to the nearest sampled terrain point within horizontal reach."""
    offsets = np.linspace(-reach, reach, _DISK_SAMPLES)
    dx, dy = np.meshgrid(offsets, offsets)
    xy = np.stack([com[0] + dx.ravel(), com[1] + dy.ravel()], axis=-1)
    heights = task.terrain.height(xy)
    d = np.sqrt(dx.ravel() ** 2 + dy.ravel() ** 2 + (com[2] - heights) ** 2)
    return float(d.min())


def body_depth(task: "Task", com: np.ndarray, quat: np.ndarray) -> float:
    """How deep the body box at pose (com, quat) reaches into the sharp terrain (<= 0: clear)."""
    points = task.robot.body_surface_points(_BODY_FACE_SAMPLES)
    world = com + Q.rotate(np.broadcast_to(quat, (len(points), 4)), points)
    return float(np.max(task.terrain.height(world[:, :2]) - world[:, 2]))


def check_reachable(task: "Task") -> None:
    """Checks that do not depend on the number of steps; raise TaskError."""
    with np.errstate(over="ignore", invalid="ignore"):  # absurd coordinates fail, not warn
        _check_positions(task)
        steps = task.schedule.steps if isinstance(task.schedule.steps, int) else task.schedule.max_steps
        _check_distance(task, steps, "schedule.max_steps" if steps != task.schedule.steps
                        else "schedule.steps")
        _check_climbs(task)  # after the distance check: the way is then of bounded length


def check_schedule(task: "Task") -> None:
    """Checks of a concrete schedule (steps and knots_per_phase chosen); raise TaskError."""
    s = task.schedule
    with np.errstate(over="ignore", invalid="ignore"):
        _check_distance(task, s.steps, "schedule.steps")
        _check_needs_flight(task)
        _check_turns(task)


def _check_positions(task: "Task") -> None:
    c0 = np.asarray(task.initial.com)
    cf = np.asarray(task.goal.com)
    extent = task.terrain.extent()
    if extent is not None:
        margin = task.formulation.height_map.map_margin
        x0, x1, y0, y1 = extent
        for key, point in (("initial.com", c0), ("goal.com", cf)):
            if not (x0 + margin <= point[0] <= x1 - margin and y0 + margin <= point[1] <= y1 - margin):
                raise TaskError(key, f"({point[0]:.3f}, {point[1]:.3f}) is off the height map, "
                                f"which covers x in [{x0:.3f}, {x1:.3f}], y in [{y0:.3f}, {y1:.3f}] "
                                f"(positions must stay {margin} m inside)")
    reach, reach_min = leg_reach(task), leg_reach_min(task)
    goal_q = task.goal.orientation if task.goal.orientation is not None else task.initial.orientation
    for key, point, quat in (("initial.com", c0, task.initial.orientation), ("goal.com", cf, goal_q)):
        ground = float(task.terrain.height(point[None, :2])[0])
        if point[2] - ground < reach_min:
            raise TaskError(key, f"CoM height {point[2]:.3f} m is only {point[2] - ground:.3f} m "
                            f"above the terrain; the leg box needs at least {reach_min:.3f} m")
        distance = _terrain_distance(task, point, reach)
        if distance > reach:
            raise TaskError(key, f"the nearest terrain is {distance:.3f} m from the CoM, beyond "
                            f"the leg's reach of {reach:.3f} m: the foot cannot stand there")
        depth = body_depth(task, point, np.asarray(quat))
        if depth > 0.0:
            raise TaskError(key, f"the body box there is {depth:.3f} m inside the terrain")
    _check_goal_foothold(task, cf)


def foot_reach_xy(task: "Task") -> float:
    """Horizontal distance from the CoM the foot can reach with the body upright (m)."""
    r = task.robot
    corner = np.abs(r.box_center[:2]) + np.asarray(r.kinematic_box_size[:2]) / 2.0
    return float(np.linalg.norm(corner))


def _check_goal_foothold(task: "Task", goal: np.ndarray) -> None:
    """Every plan ends in contact: some landable ground (outside gaps, flat enough, not too
    steep) must lie within the foot's horizontal reach of the goal — a "stand there" goal
    inside a 3 m pit ran the solver 12.8 s before failing."""
    reach = foot_reach_xy(task)
    step = task.formulation.clearance.foot_radius
    offsets = np.linspace(-reach, reach, _DISK_SAMPLES)
    dx, dy = np.meshgrid(offsets, offsets)
    disk = np.hypot(dx, dy) <= reach
    xy = goal[:2] + np.stack([dx[disk], dy[disk]], axis=1)
    if not landable_points(task, xy, step).any():
        raise TaskError("goal.com", f"no landable ground within the foot's reach ({reach:.2f} m) "
                        f"of ({goal[0]:.3f}, {goal[1]:.3f}): it lies in a gap or on ground too "
                        "rough or steep to stand on, and every plan ends standing")


def _check_climbs(task: "Task") -> None:
    limit = task.schedule.max_climb_per_flight
    way = section(task, task.formulation.clearance.foot_radius)
    climbs = way.climbs()
    if climbs and climbs[0][0] > limit:
        rise, a, b = climbs[0]
        raise TaskError("terrain", f"rises {rise:.2f} m between landable ground {a:.2f} m and "
                        f"{b:.2f} m along the way to the goal; one flight climbs at most "
                        f"{limit:.2f} m (schedule.max_climb_per_flight)")
    drop_limit = task.schedule.max_drop_per_flight
    drops = way.drops()
    if drops and drops[0][0] > drop_limit:
        drop, a, b = drops[0]
        raise TaskError("terrain", f"drops {drop:.2f} m between landable ground {a:.2f} m and "
                        f"{b:.2f} m along the way to the goal; one flight drops at most "
                        f"{drop_limit:.2f} m (schedule.max_drop_per_flight)")


def _check_distance(task: "Task", steps: int, key: str) -> None:
    travel = float(np.linalg.norm(np.asarray(task.goal.com[:2]) - np.asarray(task.initial.com[:2])))
    bound = max_travel(task, steps)
    if travel > bound:
        raise TaskError("goal.com", f"is {travel:.2f} m from the start, but {steps} steps "
                        f"({key}) cover at most {bound:.2f} m: each stance up to "
                        f"{stance_travel(task):.2f} m across the leg's reach, each flight up to "
                        f"{task.schedule.max_hop_length:.2f} m (schedule.max_hop_length)")


def _check_needs_flight(task: "Task") -> None:
    if task.schedule.steps > 1:
        return
    c0, cf = np.asarray(task.initial.com[:2]), np.asarray(task.goal.com[:2])
    gaps = task.terrain.gaps_along(c0, cf)
    crossed = [g for g in gaps if min(g.coordinate(c0), g.coordinate(cf)) < (g.start + g.end) / 2
               < max(g.coordinate(c0), g.coordinate(cf))]
    if crossed:
        raise TaskError("schedule.steps", f"1 step has no flight, but the way crosses a gap "
                        f"({crossed[0].start:.2f} to {crossed[0].end:.2f} m across it): at "
                        f"least 2 steps are needed")
    if task.constraints.orientation:
        raise TaskError("schedule.steps", "1 step has no flight for the orientation targets "
                        "(constraints.orientation): at least 2 steps are needed")


def _check_turns(task: "Task") -> None:
    s = task.schedule
    bound = s.max_turn_per_interval
    knots = tuple(s.knots_per_phase) if isinstance(s.knots_per_phase, list) else s.knots_per_phase
    for i, before, knot, turn in required_turns(task, s.steps, knots):
        intervals = knot - before
        if turn > intervals * bound + 1e-9:
            need = int(np.ceil(turn / bound - 1e-9))
            raise TaskError("schedule.knots_per_phase", f"constraints.orientation[{i}] needs a "
                            f"turn of {turn:.2f} rad within {intervals} intervals, but each "
                            f"interval turns at most {bound} rad (schedule.max_turn_per_interval)"
                            f": it needs at least {need} intervals there")


def _flight_turns(task: "Task", steps: int) -> dict[int, float]:
    """For every flight with an orientation target: the rotation it makes, extrapolated from
    its largest target to the whole flight (a target in the middle of a flight that must
    land upright again means about twice that turn over the flight)."""
    nominal = task.schedule.nominal_knots_per_phase
    share = {"start": 0.5, "middle": 0.5, "end": 1.0}  # of the flight done by the target
    out: dict[int, float] = {}
    for i, _, knot, turn in required_turns(task, steps, nominal):
        c = task.constraints.orientation[i]
        out[c.flight_phase] = max(out.get(c.flight_phase, 0.0), turn / share[c.at])
    return out


def auto_knots(task: "Task", steps: int) -> Optional[tuple[int, ...]]:
    """Knots per phase (one per phase) when the task leaves them to the planner: the nominal
    count, more in a flight that turns through Θ — enough intervals to turn at
    ``turn_utilisation`` of the per-interval bound, and enough that the Lie-group
    integrator's error, about Θ³ / (6 n²) for n intervals (it turns by θ per interval at a
    rate of sin θ / h), stays within ``schedule.max_turn_error``. None if a flight would need
    more than ``max_knots_per_phase``."""
    s = task.schedule
    knots = [s.nominal_knots_per_phase] * (2 * steps - 1)
    rate = s.turn_utilisation * s.max_turn_per_interval
    for flight, turn in _flight_turns(task, steps).items():
        need = max(s.nominal_knots_per_phase, int(np.ceil(turn / rate - 1e-9)),
                   int(np.ceil(np.sqrt(turn ** 3 / (6.0 * s.max_turn_error)) - 1e-9)))
        if need > s.max_knots_per_phase:
            return None
        knots[2 * flight + 1] = need
    return tuple(knots)


def turn_lag(task: "Task") -> float:
    """The orientation error the rotational integrator is expected to leave at the end of
    the task's (concrete) schedule: Σ over turning flights of Θ³ / (6 n²)."""
    s = task.schedule
    per_phase = task.phases.intervals_per_phase
    return float(sum(turn ** 3 / (6.0 * per_phase[2 * f + 1] ** 2)
                     for f, turn in _flight_turns(task, s.steps).items()))
