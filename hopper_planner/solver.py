"""Solving the NLP with IPOPT: exact first derivatives (CasADi's AD), exact Hessian or L-BFGS.

One :class:`CompiledProblem` per problem *structure* (schedule, terrain, constraints, options):
the initial state, the goal CoM and the goal orientation enter as parameters and bounds, so a
new goal on the same terrain reuses the compiled solver. A stop flag, polled in IPOPT's
iteration callback, preempts a running solve.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Optional, Protocol

import casadi as ca
import numpy as np

from hopper_planner.formulation import Formulation
from hopper_planner.options import SolverOptions
from hopper_planner.polish import Steps, project

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# our status when the feasibility problem was stopped at its first feasible iterate
FEASIBLE_STOP_STATUS = "Feasible_Point_Found"
# ours when a try of an automatic schedule stopped making progress (TryLimit)
STALLED_STATUS = "Stalled"
# ours when a warm start was projected onto the constraints, with no IPOPT iteration
PROJECTED_STATUS = "Warm_Start_Projected"


class StopFlag(Protocol):
    def is_set(self) -> bool: ...


@dataclass(frozen=True)
class TryLimit:
    """How far one try of an automatic schedule may go while other candidates wait: at most
    `iterations`, and no further once it stalls — its smallest violation so far not below
    `stall_factor` times what it was `stall_window` iterations before."""

    iterations: int
    stall_window: int
    stall_factor: float


def bound_violation(x: np.ndarray, g: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                    lbg: np.ndarray, ubg: np.ndarray) -> float:
    """The largest violation of lbx <= x <= ubx (nx,) and lbg <= g <= ubg (ng,)."""
    return max(float(np.max(np.maximum(lbg - g, g - ubg), initial=0.0)),
               float(np.max(np.maximum(lbx - x, x - ubx), initial=0.0)))


class _IterationCallback(ca.Callback):
    """Counts iterations and asks IPOPT to stop (nonzero return) when the stop flag is set,
    the deadline passed (or would before another iteration as long as the last one ended),
    a try's limit is reached, or — for a feasibility problem (zero objective) — at the first
    iterate that meets every constraint and bound within ``feasible_within``: any such point
    is a solution, and IPOPT would otherwise wander on for tens of iterations (often out of
    feasibility again). An iterate within ``keep_within`` (the constraint tolerance) is kept;
    when a later one leaves that region, or ``grace`` iterations after the first none has
    reached ``feasible_within``, the best kept one is the solution (gap 0.6 m met the
    tolerance at iteration 9, then wandered on to 59). While IPOPT closes in (usually 1e-9
    within two iterations) it goes on: the plan stays exact."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        self.stop: Optional[StopFlag] = None
        self.feasible_within: Optional[float] = None
        self.keep_within: Optional[float] = None
        self.grace = 0
        self.bounds: Optional[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = None
        self.deadline: Optional[float] = None  # time.perf_counter() value
        self.limit: Optional[TryLimit] = None
        self.reset()
        self.construct("iteration_callback", {})

    def reset(self) -> None:
        """Forget the last solve's iterates and outcome flags."""
        self.iterations = 0
        self.last_call: Optional[float] = None  # time.perf_counter() of the last iteration
        self.feasible_stop = self.out_of_time = self.out_of_iterations = self.stalled = False
        self.use_kept = False  # the solution is the kept iterate, not IPOPT's last
        self.best: list[float] = []  # smallest violation up to each iterate (ours, recomputed)
        self.kept: Optional[tuple[float, int, np.ndarray, np.ndarray]] = None  # (v, k, x, g)

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        sizes = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng,
                 "lam_p": self.np_}
        return ca.Sparsity.dense(sizes[name], 1) if name in sizes else ca.Sparsity(0, 0)

    def eval(self, arg):
        self.iterations += 1
        now = time.perf_counter()
        # the last iteration's duration: one that would end past the deadline is not begun
        # (a budget is the time until the answer, not until the last iteration starts)
        step = now - self.last_call if self.last_call is not None else 0.0
        self.last_call = now
        if self.stop is not None and self.stop.is_set():
            return [1]
        if self.deadline is not None and now + step > self.deadline:
            self.out_of_time = True
            return [1]
        if self.limit is not None and self.iterations > self.limit.iterations:
            self.out_of_iterations = True
            return [1]
        if self.bounds is None:
            return [0]
        lbx, ubx, lbg, ubg = self.bounds
        x = np.asarray(arg[ca.nlpsol_out().index("x")]).ravel()
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        worst = bound_violation(x, g, lbx, ubx, lbg, ubg)
        if not np.all(np.isfinite(x)) or not np.isfinite(worst):
            worst = np.inf
        self.best.append(min(worst, self.best[-1]) if self.best else worst)
        if self.feasible_within is not None:
            if worst <= self.feasible_within:
                self.feasible_stop = True
                return [1]
            within = self.keep_within is not None and worst <= self.keep_within
            if within and (self.kept is None or worst < self.kept[0]):
                first = self.kept[1] if self.kept else self.iterations
                self.kept = (worst, first, x.copy(), g.copy())
            # IPOPT left the feasible region again, or lingers in it without closing in
            if self.kept is not None and (not within
                                          or self.iterations - self.kept[1] >= self.grace):
                self.feasible_stop = self.use_kept = True
                return [1]
        w = self.limit.stall_window if self.limit is not None else 0
        if w and len(self.best) > w and self.best[-1] > self.limit.stall_factor * self.best[-1 - w]:
            self.stalled = True
            return [1]
        return [0]


@dataclass
class SolveOutcome:
    x: np.ndarray
    g: np.ndarray
    status: str
    ipopt_success: bool
    iterations: int
    solve_time_s: float
    objective: float
    stopped: bool             # preempted by the stop flag
    feasible_stop: bool = False  # stopped at the first feasible iterate (zero objective)
    hessian: str = "exact"       # of the solve that gave x: "exact", "limited-memory" or
                                 # "none" (a projected warm start: Gauss-Newton, no Hessian)
    fallback: str = ""           # why a limited-memory solve gave way to this exact one
    polish_steps: int = 0        # Gauss-Newton steps onto the constraints (polish.py): of the
                                 # kept iterate after the solve, or of a projected warm start
    no_fallback: str = ""        # why a failed limited-memory solve got no exact one
    projection: str = ""         # why a warm start's projection gave way to IPOPT


def accepted(outcome: SolveOutcome, violation: float, tolerance: float) -> bool:
    """Whether a solve gave a plan: IPOPT converged (or the feasible stop), every value finite,
    and the recomputed largest `violation` of constraints and bounds within `tolerance`."""
    converged = outcome.ipopt_success or outcome.feasible_stop
    return converged and bool(np.all(np.isfinite(outcome.x))) and violation <= tolerance


class CompiledProblem:
    """IPOPT solvers for one formulation; thread-safe for one solve at a time.

    A feasibility problem (zero cost, stopped at its first feasible iterate) is solved with a
    limited-memory (L-BFGS) Hessian first when ``solver.hessian`` is auto: no Hessian to
    evaluate, and one factorisation per iteration where the exact Hessian's inertia is wrong
    at nearly every iteration (IPOPT then factorises 2-3 times). If that solve fails, the same
    start is solved again with the exact Hessian (made on first use), within the same limits.
    """

    def __init__(self, form: Formulation, options: SolverOptions, stop_when_feasible: bool,
                 stall: tuple[int, float] = (0, 1.0)):
        self.form = form
        self.options = options
        self.stop_when_feasible = stop_when_feasible
        self.stall = stall  # (window, factor) of the quasi-Newton solve's stall test
        self.quasi_newton = options.hessian == "limited-memory" or (
            options.hessian == "auto" and stop_when_feasible)
        self.callback = _IterationCallback(form.variables.size, form.constraints.size,
                                           form.parameters.size)
        self._ipopt = {
            "tol": options.optimality_tolerance,
            "constr_viol_tol": 0.5 * options.constraint_tolerance,
            "acceptable_constr_viol_tol": 0.5 * options.constraint_tolerance,
            "max_iter": options.max_iterations,
            "max_wall_time": options.max_wall_time,
            "print_level": options.print_level,
            "linear_solver": options.linear_solver,
            "mu_strategy": options.mu_strategy,
            "sb": "yes",
        }
        form.output_function()  # built now, with the solver, not after every solve
        self._solvers: dict[bool, ca.Function] = {}
        self._solver(self.quasi_newton)  # the one a solve starts with is made with the problem
        # s the problem took to make (Planner.compile sets it): what making the exact
        # Hessian later is taken to cost, when the L-BFGS solve fails near a deadline
        self.build_seconds = 0.0
        self._lock = threading.Lock()

    def _solver(self, quasi_newton: bool) -> ca.Function:
        """The IPOPT instance with an L-BFGS (`quasi_newton`) or the exact Hessian."""
        if quasi_newton not in self._solvers:
            # batched faces bring their own derivatives; L-BFGS needs no Hessian (none is made)
            nlp, derivatives = self.form.functions.problem(hessian=not quasi_newton)
            ipopt = dict(self._ipopt)
            if quasi_newton:
                ipopt.update(hessian_approximation="limited-memory",
                             limited_memory_max_history=self.options.limited_memory_history)
            self._solvers[quasi_newton] = ca.nlpsol(
                "hopper", "ipopt", nlp, {"ipopt": ipopt, "print_time": False,
                                         "iteration_callback": self.callback,
                                         "error_on_fail": False, **derivatives})
        return self._solvers[quasi_newton]

    def solve(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
              stop: Optional[StopFlag] = None, deadline: Optional[float] = None,
              limit: Optional[TryLimit] = None, warm: Optional[np.ndarray] = None
              ) -> "SolveOutcome":
        """Solve from x0; `deadline` (a time.perf_counter() value) and `limit` end the solve
        early (below IPOPT's own max_wall_time and max_iter). With a quasi-Newton first solve
        that fails, the exact Hessian's solve follows: its outcome, with both solves'
        iterations and time, and ``fallback`` saying why the first gave way. For a warm x0 (a
        previous plan's solution), `warm` (n,) — x0 itself or a variant of it — is first
        projected onto the constraints of a feasibility problem (:meth:`_project_start`):
        the plan when that reaches the feasible stop, else IPOPT starts from x0, the
        projection's time counted in its own."""
        if warm is None:
            return self._solve_ipopt(x0, p, lbx, ubx, stop, deadline, limit)
        projected, spent, why = self._project_start(warm, p, lbx, ubx, stop, deadline)
        if projected is not None:
            return projected
        outcome = self._solve_ipopt(x0, p, lbx, ubx, stop, deadline, limit)
        outcome.solve_time_s += spent
        outcome.projection = why
        return outcome

    def _project_start(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                       stop: Optional[StopFlag], deadline: Optional[float]
                       ) -> tuple[Optional["SolveOutcome"], float, str]:
        """A warm start x0 (n,) projected onto the constraints (polish.py): (the plan, 0, "")
        when the projection reaches ``feasible_stop_tolerance`` — any such point solves a
        feasibility problem — else (None, the seconds it took, why it gave way). Not tried
        for a problem with a cost, with ``warm_projection_steps`` 0, or once stopped or late."""
        o = self.options
        if (not self.stop_when_feasible or o.warm_projection_steps == 0
                or (stop is not None and stop.is_set())
                or (deadline is not None and time.perf_counter() >= deadline)):
            return None, 0.0, ""
        lbg, ubg = self.form.constraints.bounds()
        bounds = (np.asarray(lbx, float), np.asarray(ubx, float), lbg, ubg)
        violation = lambda x_, g_: bound_violation(x_, g_, *bounds)  # noqa: E731
        start = time.perf_counter()
        with self._lock:  # the Jacobian shares the NLP's face evaluation with other solves
            result = project(self.form.functions.jacobian(), np.asarray(x0, float), p, bounds,
                             violation, o.feasible_stop_tolerance, Steps(
                                 o.warm_projection_steps, o.polish_regularisation,
                                 o.projection_halvings, o.projection_slow_in_a_row,
                                 o.projection_slow_ratio, o.warm_projection_within))
        spent = time.perf_counter() - start
        if not (result.violation <= o.feasible_stop_tolerance  # NaN is no projection
                and np.all(np.isfinite(result.x))):
            if not result.violation <= o.warm_projection_within:
                return None, spent, (f"not projected: it violates the constraints by "
                                     f"{result.violation:.2g}, more than "
                                     f"solver.warm_projection_within")
            return None, spent, (f"its projection onto the constraints ended at violation "
                                 f"{result.violation:.2g} after {result.steps} of "
                                 f"{o.warm_projection_steps} Gauss-Newton steps")
        return SolveOutcome(
            x=result.x, g=result.g, status=PROJECTED_STATUS, ipopt_success=False, iterations=0,
            solve_time_s=spent, objective=0.0, stopped=False, feasible_stop=True,
            hessian="none", polish_steps=result.steps), 0.0, ""

    def _solve_ipopt(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
                     stop: Optional[StopFlag], deadline: Optional[float],
                     limit: Optional[TryLimit]) -> "SolveOutcome":
        """IPOPT from x0, L-BFGS first when that is the problem's choice (:meth:`solve`)."""
        if not self.quasi_newton:
            return self._solve(False, x0, p, lbx, ubx, stop, deadline, limit)
        window, factor = (limit.stall_window, limit.stall_factor) if limit else self.stall
        cap = self.options.quasi_newton_max_iterations
        first = self._solve(True, x0, p, lbx, ubx, stop, deadline, TryLimit(
            min(cap, limit.iterations) if limit else cap, window, factor))
        late = deadline is not None and time.perf_counter() >= deadline
        if self._converged(first, lbx, ubx) or first.stopped or late:
            return first
        if (False not in self._solvers and deadline is not None
                and deadline - time.perf_counter() < self.build_seconds):
            # its Hessian is made on first use, no iteration callback watching the clock
            first.no_fallback = (f"no exact-Hessian solve: making its Hessian, about "
                                 f"{self.build_seconds:.2f} s as the problem's build, would "
                                 f"end past the deadline")
            return first
        second = self._solve(False, x0, p, lbx, ubx, stop, deadline, limit)
        second.iterations += first.iterations
        second.solve_time_s += first.solve_time_s
        second.fallback = f"{first.status} after {first.iterations} iterations"
        return second

    def _converged(self, outcome: "SolveOutcome", lbx: np.ndarray, ubx: np.ndarray) -> bool:
        """Whether `outcome` is a plan (:func:`accepted`)."""
        lbg, ubg = self.form.constraints.bounds()
        worst = bound_violation(outcome.x, outcome.g, lbx, ubx, lbg, ubg)
        return accepted(outcome, worst, self.options.constraint_tolerance)

    def _solve(self, quasi_newton: bool, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray,
               ubx: np.ndarray, stop: Optional[StopFlag], deadline: Optional[float],
               limit: Optional[TryLimit]) -> "SolveOutcome":
        lbg, ubg = self.form.constraints.bounds()
        cb = self.callback
        with self._lock:
            solver = self._solver(quasi_newton)
            cb.reset()
            cb.stop, cb.deadline, cb.limit = stop, deadline, limit
            cb.feasible_within = (self.options.feasible_stop_tolerance
                                  if self.stop_when_feasible else None)
            cb.keep_within = 0.5 * self.options.constraint_tolerance
            cb.grace = self.options.feasible_grace_iterations
            cb.bounds = cb_bounds = (np.asarray(lbx, float), np.asarray(ubx, float), lbg, ubg)
            start = time.perf_counter()
            result = solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            stats = solver.stats()
            flags = (cb.feasible_stop, cb.out_of_time, cb.out_of_iterations, cb.stalled)
            kept = cb.kept if cb.use_kept else None
            cb.stop, cb.bounds, cb.deadline, cb.limit = None, None, None, None
        feasible_stop, out_of_time, out_of_iterations, stalled = flags
        x, g = np.asarray(result["x"]).ravel(), np.asarray(result["g"]).ravel()
        status = str(stats.get("return_status", "unknown"))
        user_stop = status == "User_Requested_Stop"
        if user_stop and feasible_stop:
            status = FEASIBLE_STOP_STATUS
            if kept is not None:
                x, g = kept[2], kept[3]  # IPOPT left it behind: the best iterate within tolerance
        elif user_stop and out_of_time:
            status, user_stop = "Maximum_WallTime_Exceeded", False
        elif user_stop and out_of_iterations:
            status, user_stop = "Maximum_Iterations_Exceeded", False
        elif user_stop and stalled:
            status, user_stop = STALLED_STATUS, False
        steps = 0
        if user_stop and feasible_stop:
            with self._lock:  # its Jacobian shares the NLP's face evaluation with a next solve
                x, g, steps = self._polish(x, g, p, cb_bounds, deadline)
        return SolveOutcome(
            x=x, g=g, status=status,
            ipopt_success=status in SUCCESS_STATUSES,
            iterations=int(stats.get("iter_count", cb.iterations)),
            solve_time_s=time.perf_counter() - start,  # the polish included
            objective=float(result["f"]),
            stopped=user_stop and not feasible_stop, feasible_stop=user_stop and feasible_stop,
            hessian="limited-memory" if quasi_newton else "exact", polish_steps=steps)

    def _polish(self, x: np.ndarray, g: np.ndarray, p: np.ndarray,
                bounds: tuple[np.ndarray, ...], deadline: Optional[float]
                ) -> tuple[np.ndarray, np.ndarray, int]:
        """A feasible stop short of feasible_stop_tolerance (a kept iterate, up to half the
        constraint tolerance) projected onto the constraints (polish.py): (x, g, steps taken)."""
        o = self.options
        violation = lambda x_, g_: bound_violation(x_, g_, *bounds)  # noqa: E731
        if (o.polish_steps == 0 or violation(x, g) <= o.feasible_stop_tolerance
                or (deadline is not None and time.perf_counter() >= deadline)):
            return x, g, 0
        result = project(self.form.functions.jacobian(), x, p, bounds, violation,
                         o.feasible_stop_tolerance, Steps(o.polish_steps, o.polish_regularisation,
                                                          o.projection_halvings))
        return result.x, result.g, result.steps
