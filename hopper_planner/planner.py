"""plan(task) -> Plan: build (or reuse) the NLP, guess, solve with IPOPT, read the knots out."""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Literal, Optional, Union

import numpy as np

from hopper_planner import integrators as I
from hopper_planner.formulation import Formulation, assign_gaps
from hopper_planner.formulation import terminal
from hopper_planner.formulation.objective import is_feasibility_problem
from hopper_planner.initial_guess import build_initial_guess, guess_from_plan, plan_fits
from hopper_planner.lru import LruCache
from hopper_planner.plan import Plan, SolverStats
from hopper_planner.problem_cache import DiskCache
from hopper_planner.schema import to_dict
from hopper_planner.solver import (PROJECTED_STATUS, STALLED_STATUS, CompiledProblem, StopFlag,
                                   TryLimit, accepted)
from hopper_planner.errors import SolveError, TaskError
from hopper_planner.schedule_search import (Candidate, candidate_knots, coarse_knots,
                                            recorded_schedule, search)
from hopper_planner.task import Task, with_schedule
from hopper_planner.warm_shift import moved_to_goal, shifted_solution


def structure_key(task: Task) -> str:
    """What must match for two tasks to share one compiled NLP (all but start and goal)."""
    data = {name: to_dict(getattr(task, name)) for name in
            ("robot", "schedule", "constraints", "cost", "solver", "formulation")}
    # the bands' numbers are parameters (formulation/gaps.py); which flight crosses each is not
    gaps = [(g.flight_phase, g.forward) for g in assign_gaps(task)]
    return repr((data, task.terrain.structure_key(), terminal.structure(task), gaps))


class Planner:
    """Plans tasks, keeping the last few compiled problems in memory and, unless `disk_cache`
    is None, every one on disk (:mod:`hopper_planner.problem_cache`; "config": the configured
    one). No global state."""

    def __init__(self, cache_size: int = 4,
                 disk_cache: Union[DiskCache, None, Literal["config"]] = "config",
                 write_disk: bool = True):
        """`write_disk` False: entries are left to the disk cache's background worker (which
        builds them again in its own process) instead of being serialised here — planner_node,
        whose solves must not wait for a write."""
        self._cache: LruCache[CompiledProblem] = LruCache(cache_size)
        self.disk_cache = DiskCache.from_config() if disk_cache == "config" else disk_cache
        self.write_disk = write_disk
        self.disk_warning = ""  # why the last entry could not be written, if it could not
        self.library_state = ""  # the last stored structure's native library (problem_cache)
        # structures made since the last store_pending: key, the Formulation to write (None:
        # restored from disk, or written by the worker), the task they are of
        self._pending: list[tuple[str, Optional[Formulation], Task]] = []
        self._pending_lock = threading.Lock()

    @property
    def cache_size(self) -> int:
        return self._cache.size

    def resize(self, cache_size: int) -> None:
        """Keep at most `cache_size` compiled problems from now on (the oldest go first)."""
        self._cache.resize(cache_size)

    def compile(self, task: Task, key: Optional[str] = None) -> tuple[CompiledProblem, float, str]:
        """The compiled problem for this task's structure (`key`, when known), the time spent
        making it (0 when it was in memory) and where it came from: "memory", "disk" or
        "built"."""
        key = key or structure_key(task)
        source = ["memory"]

        def make() -> CompiledProblem:
            form, source[0] = self._formulation(task, key)
            return CompiledProblem(form, task.solver, stop_when_feasible=(
                task.solver.stop_at_first_feasible and is_feasibility_problem(task)),
                stall=(task.schedule.stall_window, task.schedule.stall_factor))

        start = time.perf_counter()
        problem, made = self._cache.get_or_make(key, make)
        elapsed = time.perf_counter() - start if made else 0.0
        if made:
            problem.build_seconds = elapsed
        return problem, elapsed, source[0]

    def _formulation(self, task: Task, key: str) -> tuple[Formulation, str]:
        """Restored from the disk cache when a valid entry is there, else built (and kept)."""
        if self.disk_cache is not None:
            found = self.disk_cache.load(key)
            if found.snapshot is not None:
                self._remember(key, None, task)  # its library: asked for after the solve
                return (Formulation.restore(task, found.snapshot),
                        "library" if found.library else "disk")
        form = Formulation(task)
        if self.disk_cache is not None:  # written after the solve (store_pending): 1-2 s
            # kept for the write only: a Formulation holds its whole SX graph
            self._remember(key, form if self.write_disk else None, task)
        return form, "built"

    def _remember(self, key: str, form: Optional[Formulation], task: Task) -> None:
        with self._pending_lock:
            self._pending.append((key, form, task))

    def store_pending(self) -> int:
        """Write the problems built since the last call to the disk cache (serialising one
        takes about as long as building it; not with `write_disk` False) and ask its
        background worker for their native libraries; returns how many there were."""
        with self._pending_lock:
            pending, self._pending = self._pending, []
        self.library_state = ""
        for key, form, task in pending:
            if form is not None and self.write_disk:
                self._write(key, form)
            self.library_state = self.disk_cache.request(key, task)
        return len(pending)

    def _write(self, key: str, form: Formulation) -> None:
        self.disk_warning = self.disk_cache.store(key, form.snapshot()) or ""

    def plan(self, task: Task, stop: Optional[StopFlag] = None, store: bool = True,
             warm_start: Optional[Plan] = None, warm_along: float = 0.0) -> Plan:
        """Solve `task` — choosing its schedule when it says ``auto`` — within
        ``solver.max_wall_time`` in all. The Plan's ``solver.success`` says whether it may be
        used; ``plan.schedule`` says which schedules were tried and why. Raises TaskError when
        no candidate schedule passes the prechecks. Problems built meanwhile go to the disk
        cache afterwards, outside the time budget — or, with `store` False, at the caller's
        :meth:`store_pending`.

        `warm_start`: a plan this one replans (the robot moved along it, the map or goal
        changed a little): a candidate schedule of its structure starts from its solution
        instead of the task's guess — half the iterations from a state 0.1 s along the
        paper's plans (bench/latency.py), and for a goal moved by up to 0.8 m
        (docs/formulation.md "Warm starts"). If that solve fails, the candidate is solved
        again from the guess in what is left of the budget. An automatic schedule tries the
        warm plan's step count first; other candidates start from the guess.

        `warm_along`: how far (s) along `warm_start` the task's start lies (the robot's
        progress since the plan's start state): its solution is shifted by that much in time
        (hopper_planner.warm_shift) — 8 → 4 iterations for the gap 0.1 s along."""
        try:
            return self._plan(task, stop, warm_start, warm_along)
        finally:
            if store:
                self.store_pending()

    def _plan(self, task: Task, stop: Optional[StopFlag], warm: Optional[Plan],
              along: float) -> Plan:
        plan, report = search(task, lambda t, deadline, limit: self.plan_schedule(
            t, stop, deadline, limit, warm, along), lambda: stop is not None and stop.is_set(),
            prefer=_preferred_candidate(task, warm))
        if plan is None:
            refused = [a for a in report.attempts if a.error is not None]
            tried = "; ".join(a.line() for a in report.attempts)
            if len(report.attempts) == len(refused):  # the task itself: every candidate refused
                if len(refused) == 1:
                    raise refused[0].error
                raise TaskError("schedule.steps", "no schedule passes the prechecks: " + tried)
            raise SolveError(f"no plan within solver.max_wall_time "
                             f"({task.solver.max_wall_time} s): {tried}")
        plan.schedule = report
        if not plan.solver.success and report.automatic:
            plan.solver.message += " | tried: " + "; ".join(a.line() for a in report.attempts)
        return plan

    def plan_schedule(self, task: Task, stop: Optional[StopFlag] = None,
                      deadline: Optional[float] = None, limit: Optional[TryLimit] = None,
                      warm: Optional[Plan] = None, along: float = 0.0) -> Plan:
        """Solve `task` with its (concrete) schedule, stopping at `deadline` or at `limit`;
        from `warm`'s solution when it is of this structure (shifted `along` s in time when
        it can be), or from its knots when it was read from a file (no solution vector) and
        has this schedule's knots."""
        key = structure_key(task)
        problem, build_time, source = self.compile(task, key)
        form = problem.form
        form.functions.use_terrain(task.terrain)  # a same-window map: the compiled NLP, its data
        lbx, ubx = form.bounds(task)
        params = form.parameter_values(task)
        start = _warm_start(form, task, key, warm, along)
        if start is not None and start.x.shape == lbx.shape:
            x0 = np.clip(start.x, lbx, ubx)  # the new goal's bounds (c) hold from the start
            outcome = problem.solve(x0, params, lbx, ubx, stop, deadline, limit,
                                    warm=np.clip(start.project_from, lbx, ubx))
            plan = extract_plan(form, task, outcome, build_time, source)
            plan.solver.warm_start, plan.solver.warm_shift_s = True, start.shift_s
            if plan.solver.success or (stop is not None and stop.is_set()) or (
                    deadline is not None and time.perf_counter() >= deadline):
                plan.solution = (key, outcome.x)
                return plan
            # a warm start that fails is no verdict on the task: the guess gets its turn in
            # what is left of the budget (the iterations and time of both are reported)
            first = plan.solver
        else:
            first = None
        outcome = problem.solve(build_initial_guess(form, task), params, lbx, ubx, stop,
                                deadline, limit)
        plan = extract_plan(form, task, outcome, build_time, source)
        if first is not None:
            st = plan.solver
            st.iterations += first.iterations
            st.solve_time_s += first.solve_time_s
            st.message += (f" (from the task's guess, after the warm start from the previous "
                           f"plan failed: {first.message})")
        plan.solution = (key, outcome.x)
        return plan


def _preferred_candidate(task: Task, warm: Optional[Plan]) -> Optional[Candidate]:
    """The (steps, knots) candidate of `warm`'s schedule when it would start from `warm` (same
    structure, or a file plan's knots fit), for the automatic schedule to try first; else
    None."""
    steps = None if warm is None else recorded_schedule(warm)[0]
    if not task.schedule.is_auto or not isinstance(steps, int):
        return None
    for knots in (candidate_knots(task, steps), coarse_knots(task, candidate_knots(task, steps))):
        if knots is None:
            continue
        try:
            concrete = with_schedule(task, steps, knots)
        except TaskError:
            continue
        if warm.solution is not None:
            if structure_key(concrete) == warm.solution[0]:
                return steps, knots
        elif plan_fits(concrete, warm) is None:
            return steps, knots
    return None


@dataclass(frozen=True)
class WarmStart:
    """Where a warm solve starts: IPOPT from `x` (n,), shifted `shift_s` in time; the warm
    projection from `project_from` (n,): `x` moved to a goal that moved, else `x`."""

    x: np.ndarray
    shift_s: float
    project_from: np.ndarray


def _warm_start(form: Formulation, task: Task, key: str, warm: Optional[Plan], along: float
                ) -> Optional[WarmStart]:
    """The start of a solve of structure `key` from `warm`: its solution when it is of that
    structure, shifted `along` s when it can be (hopper_planner.warm_shift; else unshifted);
    for a plan without one (read from a file) its knots, when they fit the schedule; else None
    (the task's guess). The projection starts from it moved to the task's goal
    (``solver.warm_goal_move``; docs/formulation.md "Warm projection"): goals moved up to
    0.1 m across the hop then project; IPOPT keeps the unmoved start, from which it took
    fewer iterations than from a moved one."""
    if warm is None:
        return None
    if warm.solution is None:
        x = guess_from_plan(form, task, warm) if plan_fits(task, warm) is None else None
        return None if x is None else WarmStart(x, 0.0, x)
    if warm.solution[0] != key:
        return None
    shifted = shifted_solution(form, task, warm, warm.solution[1], along)
    x, shift = (warm.solution[1], 0.0) if shifted is None else (shifted, float(along))
    moved = moved_to_goal(form, task, x) if task.solver.warm_goal_move else None
    return WarmStart(x, shift, x if moved is None else moved)


def extract_plan(form: Formulation, task: Task, outcome, build_time: float,
                 build_source: str = "") -> Plan:
    """Knot arrays from the solution vector, with velocities from the discrete momenta."""
    r = task.robot
    outputs = form.output_function()(outcome.x, form.parameter_values(task))
    com, quat, foot, force, dt, lf, rf, lt, rt, alpha = [np.asarray(o) for o in outputs]
    dt = dt.ravel()
    t = np.concatenate([[0.0], np.cumsum(dt)])
    velocity = I.knot_velocities(r.mass, r.gravity, com.T, dt, lf.T, rf.T)
    omega = I.knot_angular_velocities(r.inertia_diagonal, alpha.T, dt, lt.T, rt.T)
    lbx, ubx = form.bounds(task)
    bound_violation = float(np.max(np.maximum(np.maximum(lbx - outcome.x, outcome.x - ubx), 0.0),
                                   initial=0.0))
    violation, group, knot = form.constraints.worst(outcome.g)
    if bound_violation > violation:
        violation, group, knot = bound_violation, "variable_bounds", None
    success = accepted(outcome, violation, task.solver.constraint_tolerance)
    if success:
        message = "plan satisfies every constraint within tolerance" + (
            " (first feasible iterate of the zero-cost problem)" if outcome.feasible_stop else "")
        if outcome.status == PROJECTED_STATUS and not outcome.polish_steps:
            message += " (the warm start as it was: it met every constraint, no IPOPT iteration)"
        elif outcome.status == PROJECTED_STATUS:
            message += (f" (the warm start projected onto the constraints in "
                        f"{outcome.polish_steps} Gauss-Newton steps, no IPOPT iteration)")
        elif outcome.polish_steps:
            message += (f" (projected onto the constraints in {outcome.polish_steps} "
                        f"Gauss-Newton steps from the kept iterate)")
    elif outcome.stopped:
        message = "preempted: the solve was stopped before it converged"
    elif outcome.status == STALLED_STATUS:
        message = (f"stalled after {outcome.iterations} iterations (its violation had not fallen "
                   f"below schedule.stall_factor = {task.schedule.stall_factor} of its value "
                   f"{task.schedule.stall_window} iterations before); largest remaining "
                   f"violation {violation:.3g} in {group or 'bounds'}"
                   + (f" at knot {knot}" if knot is not None else ""))
    else:
        message = (f"IPOPT returned {outcome.status} after {outcome.iterations} iterations; "
                   f"largest remaining violation {violation:.3g} in {group or 'bounds'}"
                   + (f" at knot {knot}" if knot is not None else ""))
    if outcome.fallback:
        message += (f" (exact Hessian, after the limited-memory solve ended: "
                    f"{outcome.fallback})")
    if outcome.projection:
        message += f" (IPOPT from the warm start: {outcome.projection})"
    if outcome.no_fallback:
        message += f" (limited-memory Hessian; {outcome.no_fallback})"
    stats = SolverStats(
        success=success, status=outcome.status, iterations=outcome.iterations,
        build_time_s=build_time, solve_time_s=outcome.solve_time_s, max_violation=violation,
        worst_constraint=group, worst_knot=knot, n_variables=form.variables.size,
        n_constraints=form.constraints.size, objective=outcome.objective, message=message,
        build_source=build_source, hessian=outcome.hessian, polish_steps=outcome.polish_steps)
    contact = np.asarray(form.phases.in_contact(), bool)
    return Plan(task=task.name, t=t, com=com.T, quat_wxyz=quat.T, omega_body=omega,
                foot=foot.T, force=force.T, contact=contact, solver=stats, velocity=velocity)


def plan(task: Task, stop: Optional[StopFlag] = None) -> Plan:
    """Plan one task with a fresh planner."""
    return Planner(cache_size=1).plan(task, stop)
