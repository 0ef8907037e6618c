"""Solving the NLP with IPOPT (exact first and second derivatives by CasADi's AD).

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

SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class StopFlag(Protocol):
    def is_set(self) -> bool: ...


class _IterationCallback(ca.Callback):
    """Counts iterations and asks IPOPT to stop when the flag is set (nonzero return)."""

    def __init__(self, nx: int, ng: int, np_: int):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_ = nx, ng, np_
        self.stop: Optional[StopFlag] = None
        self.iterations = 0
        self.construct("iteration_callback", {})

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
        return [1 if (self.stop is not None and self.stop.is_set()) else 0]


@dataclass
class SolveOutcome:
    x: np.ndarray
    g: np.ndarray
    status: str
    ipopt_success: bool
    iterations: int
    solve_time_s: float
    objective: float
    stopped: bool


class CompiledProblem:
    """An IPOPT solver for one formulation; thread-safe for one solve at a time."""

    def __init__(self, form: Formulation, options: SolverOptions):
        self.form = form
        self.options = options
        x, p = form.variables.vector(), form.parameter_vector()
        g = form.constraints.vector()
        self.callback = _IterationCallback(x.shape[0], g.shape[0], p.shape[0])
        ipopt = {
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
        self.solver = ca.nlpsol("hopper", "ipopt", {"x": x, "p": p, "f": form.objective, "g": g},
                                {"ipopt": ipopt, "print_time": False,
                                 "iteration_callback": self.callback,
                                 "error_on_fail": False})
        self._lock = threading.Lock()

    def solve(self, x0: np.ndarray, p: np.ndarray, lbx: np.ndarray, ubx: np.ndarray,
              stop: Optional[StopFlag] = None) -> SolveOutcome:
        lbg, ubg = self.form.constraints.bounds()
        with self._lock:
            self.callback.stop = stop
            self.callback.iterations = 0
            start = time.perf_counter()
            result = self.solver(x0=x0, p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
            elapsed = time.perf_counter() - start
            stats = self.solver.stats()
            self.callback.stop = None
        status = str(stats.get("return_status", "unknown"))
        return SolveOutcome(
            x=np.asarray(result["x"]).ravel(), g=np.asarray(result["g"]).ravel(), status=status,
            ipopt_success=status in SUCCESS_STATUSES,
            iterations=int(stats.get("iter_count", self.callback.iterations)),
            solve_time_s=elapsed, objective=float(result["f"]),
            stopped=status == "User_Requested_Stop")
