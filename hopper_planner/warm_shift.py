"""The previous solution shifted in time, or moved to a nudged goal: warm starts of replans.

A replan from the state `s` seconds along a plan keeps the plan's schedule (same knots, same
contact pattern), so its solution vector fits the new NLP. Used as it is, its first phase
still starts from the old start state: the start's dynamics rows are off by what the robot did
in those `s` seconds. Shifted, the first contact phase's knots are spread over what is left of
it, [s, T1] (T1 its end), and take the plan's dense motion there: the CoM and orientation of
the quintic / Cayley interpolation (hopper_planner.dense), β by the inverse Cayley map of each
new increment (eq. 15), the contact-force gains γ (eq. 4) linear in time as the plan's forces
are between knots, and interval durations that sum to T1 - s with the plan's spacing kept in
shape (:func:`_respaced`). Every later knot keeps its values, so the motion after the first
take-off is the plan's own. Measured (bench/solve_times.py, 0.1 s along): iterations shifted /
unshifted gap 3 / 8, obstacle 3 / 5, somersault 4 / 5, their rest-goal tasks 4 / 13, 8 / 8,
8 / 9.

Only the first phase is shifted: a start past its end minus K1 · dt_min (the robot took off, or
the phase would need intervals below the bound (i)) is not a shift of this schedule, and the
solution is used unshifted.

A goal moved by Δ (:func:`moved_to_goal`): clipped into the new goal's bounds the last knot
alone would jump by Δ. Instead every knot's CoM moves by w(t) Δ, w = 3σ² - 2σ³ of σ = t / T
(0 at the start, 1 at the goal, no slope at either end, so the start's and a rest goal's
velocities are kept), each contact location by w at its stance's middle (the last by Δ: a rest
goal's foot stays under the CoM) onto the terrain's surface there, the flight foot between
its two contact locations' moves, and the limb velocities with the foot.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from hopper_planner import dense
from hopper_planner import quaternion as Q
from hopper_planner.formulation import Formulation
from hopper_planner.plan import Plan
from hopper_planner.task import Task


def shiftable(task: Task, plan: Plan, seconds: float) -> bool:
    """Whether the first contact phase of `plan` (on `task`'s schedule) outlasts `seconds` by
    at least K1 · dt_min, and the plan has the knot velocities its dense motion needs."""
    first = task.phases.phases[0]
    if not seconds > 0.0 or plan.velocity.shape != plan.com.shape:
        return False
    rest = float(plan.t[first.end]) - float(seconds)
    return rest >= (first.end - first.start) * task.schedule.dt_min


def shifted_solution(form: Formulation, task: Task, plan: Plan, x: np.ndarray,
                     seconds: float) -> Optional[np.ndarray]:
    """Solution vector `x` (n,) of `plan` with its first contact phase shifted to start
    `seconds` into the plan (module docstring); None when it cannot be (:func:`shiftable`).
    `task` is the replan's task (same schedule); `x` is not modified."""
    if not shiftable(task, plan, seconds):
        return None
    ph = task.phases
    end = ph.phases[0].end  # the first take-off knot; knots 0..end are respaced
    times = _respaced(np.asarray(plan.t[:end + 1], float), float(seconds),
                      task.schedule.dt_min)  # (end + 1,)
    motion = dense.sample(plan, task.robot, times)
    v = form.variables.unpack(np.array(x, float, copy=True))  # unpack gives views of its input
    # rows of com/quat are knots 1..N; knot 0 is the start (parameters of the NLP)
    quats = motion.quat_wxyz.copy()
    quats[-1] = v["quat"][end - 1]  # the take-off knot, exactly and with its sign
    for k in range(end - 1, -1, -1):  # one hemisphere along the phase, ending at x's sign
        if np.dot(quats[k], quats[k + 1]) < 0.0:
            quats[k] = -quats[k]
    v["com"][:end - 1] = motion.com[1:end]
    v["quat"][:end - 1] = quats[1:end]
    v["beta"][:end] = Q.cayley_inverse(Q.multiply(Q.conjugate(quats[:-1]), quats[1:]))
    v["dt"][:end] = np.diff(times).reshape(v["dt"][:end].shape)
    _shift_gains(v["gamma"], ph.contact_set, end, plan, times)
    return form.variables.pack(v)


def _respaced(knots_t: np.ndarray, seconds: float, dt_min: float) -> np.ndarray:
    """Knot times (K1 + 1,) of a first phase over [seconds, T1] with the plan's spacing
    `knots_t` (K1 + 1,) kept in shape: every interval's excess over dt_min shrunk by one factor
    (the plan's short intervals, near the take-off, stay its short ones, none below dt_min;
    on a ridge map's replan this took 5 iterations, a uniform spacing 11, no shift 7)."""
    dt = np.diff(knots_t)
    slack = knots_t[-1] - dt.size * dt_min
    factor = (knots_t[-1] - seconds - dt.size * dt_min) / slack if slack > 0.0 else 0.0
    return seconds + np.concatenate([[0.0], np.cumsum(dt_min + (dt - dt_min) * factor)])


def _shift_gains(gamma: np.ndarray, contact_set: tuple[int, ...], end: int, plan: Plan,
                 times: np.ndarray) -> None:
    """γ rows (len(contact_set), 4) of the first phase's knots, in place: linear in time
    between the plan's knots, as its forces are; the take-off knot has no γ (it is in the
    landing set) and its force, the plan's, ends the interpolation."""
    rows = [i for i, k in enumerate(contact_set) if k < end]
    old = gamma[rows]  # (end, 4) at the plan's knot times t[0..end-1]
    scale = np.linalg.norm(plan.force[end - 1])
    last = old[-1] * (np.linalg.norm(plan.force[end]) / scale if scale > 0.0 else 0.0)
    knots_t = np.asarray(plan.t[:end + 1], float)
    table = np.vstack([old, last])  # (end + 1, 4)
    for j in range(gamma.shape[1]):
        gamma[rows, j] = np.interp(times[:end], knots_t, table[:, j])


def moved_to_goal(form: Formulation, task: Task, x: np.ndarray) -> Optional[np.ndarray]:
    """Solution vector `x` (n,) of a plan on `task`'s schedule whose goal CoM was elsewhere,
    moved to `task`'s goal (module docstring); None when the goal did not move or the schedule
    has no flight. `x` is not modified."""
    v = form.variables.unpack(np.array(x, float, copy=True))  # views of the copy
    delta = np.asarray(task.goal.com, float) - v["com"][-1]
    ph = task.phases
    if not np.any(delta) or not ph.flight_phases:
        return None
    t = np.concatenate([[0.0], np.cumsum(v["dt"].ravel())])  # (N + 1,) knot times
    w = _first_flight_ramp(t, ph.flight_phases[0].start, ph.flight_phases[0].end)
    v["com"] += w[1:, None] * delta[None, :]
    stations = v["stance"]
    stations[1:, :2] += delta[None, :2]  # every contact after the first flight, rigidly
    stations[1:, 2] = task.terrain.numeric("surface", stations[1:, :2])
    move = w[:, None] * delta[None, :]  # (N + 1, 3): the foot rides with the body in flight
    v["flight_foot"] += move[list(ph.flight_set)]
    intervals = np.asarray(ph.flight_intervals, int)
    v["limb_velocity"] += (move[intervals + 1] - move[intervals]) / v["dt"].ravel()[intervals, None]
    return form.variables.pack(v)


def _first_flight_ramp(t: np.ndarray, start: int, end: int) -> np.ndarray:
    """Weights (N + 1,) of the move per knot: 0 up to the first flight's take-off knot
    `start`, 3σ² - 2σ³ of σ = (t - t_start) / (t_end - t_start) over the flight, 1 from its
    landing knot `end` on."""
    sigma = np.clip((t - t[start]) / (t[end] - t[start]), 0.0, 1.0)
    return sigma * sigma * (3.0 - 2.0 * sigma)
