"""Gauss-Newton projection onto the constraints of a feasibility problem.

Any point on the constraints solves a zero-cost problem, so a point near them is moved onto
them by the minimum-norm step dx with J_A dx = -r_A, where A are the equality rows and the
inequality rows outside their bounds (r: the distance to the bound) and J_A their Jacobian in
the variables not at a bound. Near the constraints each step squares the residual. A step is
halved (up to ``halvings`` times) until it lowers the largest violation; if none does, or
after ``slow_in_a_row`` slow steps in a row (halved, or leaving more than ``slow_ratio`` of
the violation), the projection ends at the best point seen.
Two uses (solver.py):

- the *polish*: IPOPT is stopped at its first feasible iterate (the iteration callback), and
  when it leaves the feasible region before it closes in to ``feasible_stop_tolerance``, the
  best iterate within half the constraint tolerance is kept — residuals of 1e-6 to 2.5e-5 (the
  dynamics, the rest goal's zero spin), taken to ~1e-14 here;
- the *warm projection*: a warm start (the previous plan, shifted in time, clipped into the new
  bounds) is projected before IPOPT is called; when that reaches ``feasible_stop_tolerance`` it
  is the plan, with no IPOPT iteration at all.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


@dataclass(frozen=True)
class Projection:
    """The result: x (n,), g (m,) at x, its largest violation and the steps taken."""

    x: np.ndarray
    g: np.ndarray
    violation: float
    steps: int


def _to_scipy(pattern: ca.Sparsity) -> Callable[[ca.DM], sp.csc_matrix]:
    """A converter of CasADi matrices of `pattern` to scipy CSC, its index arrays read once."""
    colind, row = (np.asarray(v, np.int64) for v in pattern.get_ccs())
    shape = pattern.shape
    return lambda m: sp.csc_matrix((np.asarray(m.nonzeros(), float), row, colind), shape=shape)


def _residual(g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows to hold, their residual): equality rows, and inequality rows beyond a bound,
    each measured from the bound it must meet."""
    equality = lbg == ubg
    below, above = g < lbg, g > ubg
    rows = np.flatnonzero(equality | below | above)
    target = np.where(g[rows] > ubg[rows], ubg[rows], lbg[rows])
    return rows, g[rows] - target


@dataclass(frozen=True)
class Steps:
    """How far a projection goes: at most `max_steps` Gauss-Newton steps, each solved through
    (J Jᵀ + `regularisation` I) and halved up to `halvings` times until it lowers the
    violation; it ends after `slow_in_a_row` slow steps in a row (0: never) — halved, or
    leaving more than `slow_ratio` of the violation before it: outside the region where full
    steps square the residual, IPOPT does better. No step is taken from a point whose
    violation is above `start_within`."""

    max_steps: int
    regularisation: float
    halvings: int = 0
    slow_in_a_row: int = 0
    slow_ratio: float = 1.0
    start_within: float = float("inf")  # no step from a point violating more than this


def project(jac_g: ca.Function, x: np.ndarray, p: np.ndarray, bounds: tuple[np.ndarray, ...],
            violation: Callable[[np.ndarray, np.ndarray], float], target: float,
            steps: Steps) -> Projection:
    """Project x (n,) onto the constraints of (x, p) -> (g, ∂g/∂x) = `jac_g` within
    ``bounds`` = (lbx, ubx, lbg, ubg), `violation`(x, g) the largest violation of a point, by
    Gauss-Newton `steps` (module docstring) until the violation is at most `target`; the best
    point seen."""
    lbx, ubx, lbg, ubg = bounds
    g, jac = jac_g(x, p)
    to_scipy = _to_scipy(jac.sparsity())
    g = np.asarray(g, float).ravel()
    best = Projection(x, g, violation(x, g), 0)
    slow = 0
    for step in range(1, steps.max_steps + 1):
        if best.violation <= target or best.violation > steps.start_within:
            break
        rows, r = _residual(best.g, lbg, ubg)
        free = np.flatnonzero((best.x > lbx) & (best.x < ubx))  # a variable at a bound stays
        J = to_scipy(jac)[rows][:, free]
        normal = (J @ J.T + steps.regularisation * sp.identity(rows.size)).tocsc()
        dx = np.zeros_like(best.x)
        dx[free] = -(J.T @ spla.splu(normal).solve(r))
        better = _lower(jac_g, best, dx, p, (lbx, ubx), violation, steps.halvings, step)
        if better is None:
            break
        before = best.violation
        best, jac, halving = better
        slow = slow + 1 if halving or best.violation > steps.slow_ratio * before else 0
        if steps.slow_in_a_row and slow >= steps.slow_in_a_row:
            break
    return best


def _lower(jac_g: ca.Function, at: Projection, dx: np.ndarray, p: np.ndarray,
           box: tuple[np.ndarray, np.ndarray], violation: Callable[[np.ndarray, np.ndarray], float],
           halvings: int, step: int) -> Optional[tuple[Projection, ca.DM, int]]:
    """The first of at.x + dx, at.x + dx/2, ... (`halvings` halvings), clipped into the
    variable bounds `box`, whose violation is below at's, with its Jacobian and how often
    the step was halved; None if none."""
    for halving in range(halvings + 1):
        x_new = np.clip(at.x + dx * 0.5 ** halving, *box)
        g_new, jac_new = jac_g(x_new, p)
        g_new = np.asarray(g_new, float).ravel()
        worst = violation(x_new, g_new)
        if np.isfinite(worst) and worst < at.violation:
            return Projection(x_new, g_new, worst, step), jac_new, halving
    return None
