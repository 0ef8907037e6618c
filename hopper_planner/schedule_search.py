"""The number of steps (contact phases) and knots per phase, when the task leaves them to the
planner (``schedule.steps: auto``, ``schedule.knots_per_phase: auto``).

The paper takes both as given ("we select 3 steps and 10 knots per phase"). Here they follow
from the task:
- the fewest flights the task needs: one per gap the way crosses, one more than the highest
  flight an orientation target or a gap crossing names, and enough for the distance at
  ``schedule.max_hop_length`` per flight;
- a nominal count from the distance at ``schedule.nominal_hop_length`` per flight;
- knots per phase: ``nominal_knots_per_phase``, more where a flight must turn through a large
  angle (each flight interval turning at most ``turn_utilisation`` x ``max_turn_per_interval``).
Candidates are tried nominal first (or, for a warm start, the step count of the plan it starts
from), then one more, one fewer, two more, ... within
``[fewest, max_steps]``. With automatic knots each step count is tried twice: with the nominal
knots, then — a different problem and guess, not more time on the same one — with
``coarse_knots_per_phase`` in the phases that need no extra knots for a turn (towr_stairs:
5 steps x 10 stalls at 0.8 in its rotation after 60 iterations, 5 x 7 converges in 28). Each
is prechecked (and refused with the reason), then solved with
what is left of ``solver.max_wall_time``, which covers every try and build, for at most
``schedule.max_tries`` solves (each but the last cut at ``max_iterations_per_try``, or
earlier when it stalls). The first
plan that succeeds is returned, with a report of every candidate; if none does, the try with
the smallest remaining violation.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Union

import numpy as np

from hopper_planner.errors import TaskError
from hopper_planner.reachability import auto_knots, stance_travel
from hopper_planner.solver import TryLimit
from hopper_planner.task import Task, with_schedule

REFUSED, FAILED, CHOSEN, SKIPPED = "refused", "failed", "chosen", "not tried"
Knots = Optional[Union[int, tuple[int, ...]]]  # one for all phases, one per phase, or none fits
Candidate = tuple[int, Knots]  # (steps, knots per phase)


@dataclass
class Attempt:
    """One candidate schedule and what became of it."""

    steps: int
    knots_per_phase: Optional[Union[int, tuple[int, ...]]]  # one for all phases, or per phase
    outcome: str            # chosen | failed | refused | not tried
    detail: str
    iterations: int = 0
    build_time_s: float = 0.0
    solve_time_s: float = 0.0
    error: Optional[TaskError] = None  # why a candidate was refused

    def line(self) -> str:
        k = self.knots_per_phase
        knots = "" if not k else f" x {k}" if isinstance(k, int) else (
            f" x {k[0]}" if len(set(k)) == 1 else " x " + "/".join(map(str, k)))
        steps = f"{self.steps} step{'s' if self.steps != 1 else ''}"
        cost = (f" ({self.iterations} iterations, build {self.build_time_s:.2f} s, solve "
                f"{self.solve_time_s:.2f} s)" if self.outcome in (CHOSEN, FAILED) else "")
        return f"{steps}{knots}: {self.outcome}{cost}: {self.detail}"


@dataclass
class ScheduleReport:
    """How the schedule was chosen: ``automatic`` when the task left it to the planner."""

    automatic: bool
    reason: str = ""
    attempts: list[Attempt] = field(default_factory=list)
    steps: Optional[int] = None            # the schedule of the plan returned
    knots_per_phase: Optional[Union[int, tuple[int, ...]]] = None

    @property
    def chosen(self) -> Optional[Attempt]:
        return next((a for a in self.attempts if a.outcome == CHOSEN), None)

    def summary(self) -> str:
        head = f"schedule {'chosen automatically' if self.automatic else 'as given'}"
        head += f" ({self.reason})" if self.reason else ""
        return "\n".join([head] + [f"  {a.line()}" for a in self.attempts])

    def to_json_dict(self) -> dict:
        k = self.knots_per_phase
        return {"automatic": self.automatic, "reason": self.reason, "steps": self.steps,
                "knots_per_phase": list(k) if isinstance(k, tuple) else k,
                "attempts": [{key: (list(v) if isinstance(v, tuple) else v)
                              for key, v in a.__dict__.items() if key != "error"}
                             for a in self.attempts]}


def _distance(task: Task) -> float:
    return float(np.linalg.norm(np.asarray(task.goal.com[:2]) - np.asarray(task.initial.com[:2])))


def fewest_steps(task: Task) -> tuple[int, str]:
    """The fewest contact phases the task can have, and why."""
    c0, cf = np.asarray(task.initial.com[:2]), np.asarray(task.goal.com[:2])
    s = task.schedule
    needs = [(0, "")]
    crossed = [g for g in task.terrain.gaps_along(c0, cf)
               if min(g.coordinate(c0), g.coordinate(cf)) < (g.start + g.end) / 2
               < max(g.coordinate(c0), g.coordinate(cf))]
    if crossed:
        needs.append((len(crossed), f"{len(crossed)} gap(s) to cross"))
    for c in task.constraints.orientation:
        needs.append((c.flight_phase + 1, f"an orientation target in flight {c.flight_phase}"))
    for g in task.constraints.gap_crossings or []:
        needs.append((g.flight_phase + 1, f"gap {g.gap} crossed in flight {g.flight_phase}"))
    distance = _distance(task)
    over = distance - stance_travel(task)
    if over > 0.0:
        flights = math.ceil(over / (s.max_hop_length + stance_travel(task)))
        needs.append((flights, f"{distance:.2f} m at most {s.max_hop_length} m per flight"))
    flights, why = max(needs)
    return flights + 1, why


def candidate_steps(task: Task) -> tuple[list[int], str]:
    """Step counts to try, in order, and the reasoning behind the first."""
    s = task.schedule
    if isinstance(s.steps, int):
        return [s.steps], "steps as given"
    low, why = fewest_steps(task)
    distance = _distance(task)
    nominal = min(max(low, math.floor(distance / s.nominal_hop_length + 0.5) + 1), s.max_steps)
    order, offset = [nominal], 1
    while len(order) < s.max_steps:
        above, below = nominal + offset, nominal - offset
        if above <= s.max_steps:
            order.append(above)
        if below >= low:
            order.append(below)
        if above > s.max_steps and below < low:
            break
        offset += 1
    reason = (f"{distance:.2f} m to go at about {s.nominal_hop_length} m per flight: "
              f"{nominal} steps first" + (f"; at least {low} for {why}" if why else ""))
    return [n for n in order if low <= n <= s.max_steps], reason


def candidate_knots(task: Task, steps: int) -> Optional[Union[int, tuple[int, ...]]]:
    """Knots per phase of the candidate with `steps` contact phases (None: no count up to
    max_knots_per_phase turns fast enough)."""
    s = task.schedule
    knots = s.knots_per_phase if s.knots_per_phase != "auto" else auto_knots(task, steps)
    return tuple(knots) if isinstance(knots, list) else knots


def coarse_knots(task: Task, knots: Optional[Union[int, tuple[int, ...]]]
                 ) -> Optional[tuple[int, ...]]:
    """The second candidate of a step count whose knots are automatic (`knots`, one per
    phase): ``coarse_knots_per_phase`` in every phase at the nominal count (turning flights
    keep theirs). None when the knots are the task's own, or the variant is no different."""
    s = task.schedule
    if s.knots_per_phase != "auto" or not isinstance(knots, tuple):
        return None
    coarse = tuple(s.coarse_knots_per_phase if k == s.nominal_knots_per_phase else k
                   for k in knots)
    return None if coarse == knots else coarse


def candidates(task: Task, steps: list[int]) -> list[Candidate]:
    """(steps, knots per phase) to try, in order: each step count of `steps` with its
    :func:`candidate_knots`, then with its :func:`coarse_knots` when it has them."""
    out: list[Candidate] = []
    for n in steps:
        knots = candidate_knots(task, n)
        out.append((n, knots))
        coarse = coarse_knots(task, knots)
        if coarse is not None:
            out.append((n, coarse))
    return out


def _intervals(steps: int, knots: Union[int, tuple[int, ...]]) -> int:
    """Knot intervals of a schedule: 2 steps - 1 phases of `knots` intervals each."""
    return sum(knots) if isinstance(knots, tuple) else (2 * steps - 1) * knots


def search(task: Task, solve: Callable[[Task, float, Optional[int]], "object"],
           stopped: Callable[[], bool], prefer: Optional[Candidate] = None
           ) -> tuple[Optional[object], ScheduleReport]:
    """Try the candidate schedules of `task` within its wall-time budget; `prefer`: a
    (steps, knots) candidate tried first when it is one (that of the plan a warm start comes
    from: its structure is compiled and its solution close, where the nominal one may need a
    build).

    `solve(concrete_task, deadline, limit)` returns a Plan (``plan.solver.success`` says
    whether it may be used); an automatic schedule gives each try at most
    ``schedule.max_iterations_per_try`` iterations, and none once it stalls
    (``stall_window``, ``stall_factor``), while other candidates wait. `stopped()` is
    true once the request was preempted. Returns the chosen plan (or the last failed one, or
    None when nothing was solved) and the report.
    """
    s = task.schedule
    deadline = time.perf_counter() + task.solver.max_wall_time
    steps, reason = candidate_steps(task)
    order = candidates(task, steps)
    if prefer is not None and prefer in order and order[0] != prefer:
        order = [prefer] + [c for c in order if c != prefer]
        reason += f"; but {prefer[0]} before them: the plan it starts from has {prefer[0]}"
    report = ScheduleReport(automatic=s.is_auto, reason=reason)
    failed: list[tuple[object, int, int]] = []
    tries = 0
    build_rate = None  # seconds of build per knot interval, from the last build
    for index, (n, knots) in enumerate(order):
        if knots is None:
            report.attempts.append(Attempt(n, None, REFUSED, "no knots_per_phase up to "
                                           f"max_knots_per_phase ({s.max_knots_per_phase}) "
                                           "turns fast enough for the orientation targets"))
            continue
        if stopped() or time.perf_counter() >= deadline or tries >= s.max_tries:
            why = ("preempted" if stopped() else "solver.max_wall_time spent on earlier tries"
                   if time.perf_counter() >= deadline else f"schedule.max_tries ({s.max_tries}) "
                   "reached")
            report.attempts.append(Attempt(n, knots, SKIPPED, why))
            continue
        try:
            concrete = with_schedule(task, n, knots)
        except TaskError as error:
            report.attempts.append(Attempt(n, knots, REFUSED, str(error), error=error))
            continue
        expected = build_rate * _intervals(n, knots) if build_rate else 0.0
        if tries and time.perf_counter() + expected >= deadline:
            # a build cannot be interrupted: do not start one the budget cannot hold
            report.attempts.append(Attempt(n, knots, SKIPPED, "solver.max_wall_time left "
                                           f"({max(0.0, deadline - time.perf_counter()):.1f} s) "
                                           f"is less than its build (about {expected:.1f} s)"))
            continue
        tries += 1
        last_try = tries >= s.max_tries or index == len(order) - 1
        limit = (TryLimit(s.max_iterations_per_try, s.stall_window, s.stall_factor)
                 if s.is_auto and not last_try else None)
        plan = solve(concrete, deadline, limit)
        st = plan.solver
        if st.build_time_s > 0.0:  # a fresh build (a cache hit reports 0)
            build_rate = st.build_time_s / _intervals(n, knots)
        if s.is_auto and not st.success and st.iterations == 0 and time.perf_counter() >= deadline:
            report.attempts.append(Attempt(n, knots, SKIPPED, "solver.max_wall_time spent "
                                           "while building it", build_time_s=st.build_time_s))
            continue
        report.attempts.append(Attempt(n, knots, CHOSEN if st.success else FAILED, st.message,
                                       st.iterations, st.build_time_s, st.solve_time_s))
        if st.success:
            report.steps, report.knots_per_phase = n, knots
            return plan, report
        failed.append((plan, n, knots))
    if not failed:
        return None, report
    plan, n, knots = min(failed, key=lambda f: f[0].solver.max_violation)  # the nearest miss
    report.steps, report.knots_per_phase = n, knots
    return plan, report


def recorded_schedule(plan) -> tuple[Optional[int], Any]:
    """(steps, knots_per_phase) a plan was solved with: its ScheduleReport's or, for a plan
    read from JSON, that report's dictionary; None where it does not say."""
    schedule = plan.schedule
    if isinstance(schedule, dict):
        return schedule.get("steps"), schedule.get("knots_per_phase")
    return getattr(schedule, "steps", None), getattr(schedule, "knots_per_phase", None)


def concrete_task(task: Task, plan) -> Task:
    """The task with the schedule its plan was solved with (a plan JSON records it)."""
    if not task.schedule.is_auto:
        return task
    steps, knots = recorded_schedule(plan)
    if steps is None or knots is None:
        raise TaskError("schedule.steps", "the task leaves the schedule to the planner, and the "
                        "plan does not say which one it used")
    return with_schedule(task, int(steps), knots if isinstance(knots, (list, tuple)) else int(knots))
