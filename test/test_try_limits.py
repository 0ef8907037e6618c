"""The iteration callback's stops: a feasibility problem ends at the best iterate within the
constraint tolerance when IPOPT wanders away from it, and a try of an automatic schedule
gives way once it stalls — each checked on iterates fed to the callback, then on a task."""
import casadi as ca
import numpy as np
import pytest

from hopper_planner.planner import Planner
from hopper_planner.solver import TryLimit, _IterationCallback
from hopper_planner.task import task_from_dict


def _callback(feasible_within=1e-9, keep_within=2.5e-5, grace=3, limit=None):
    cb = _IterationCallback(1, 1, 0)
    cb.reset()
    cb.feasible_within, cb.keep_within, cb.grace, cb.limit = (feasible_within, keep_within,
                                                              grace, limit)
    # one variable in [-1, 1], one constraint g = 0: the violation is |g|
    cb.bounds = (np.array([-1.0]), np.array([1.0]), np.array([0.0]), np.array([0.0]))
    return cb


def _feed(cb, violations):
    """Iterates whose constraint is violated by each value in turn; the iteration that asked
    IPOPT to stop (1-based), or None."""
    names = ca.nlpsol_out()
    for i, v in enumerate(violations):
        arg = [ca.DM(0, 0)] * len(names)
        arg[names.index("x")] = ca.DM([0.0])
        arg[names.index("g")] = ca.DM([v])
        if cb.eval(arg)[0]:
            return i + 1
    return None


def test_the_first_iterate_within_the_stop_tolerance_ends_the_solve():
    cb = _callback()
    assert _feed(cb, [1.0, 1e-3, 1e-10, 1e-12]) == 3
    assert cb.feasible_stop and cb.kept is None and not cb.use_kept


def test_a_feasible_iterate_ipopt_leaves_behind_is_the_solution():
    """Met the tolerance at iterations 2 and 3, then left it: stop at once, with the best
    iterate within tolerance (not the last one)."""
    cb = _callback()
    stopped = _feed(cb, [1.0, 2e-5, 1e-5, 1e-2, 1e-1, 1e-1, 1e-1])
    assert stopped == 4 and cb.feasible_stop and cb.use_kept
    assert cb.kept[0] == pytest.approx(1e-5) and float(cb.kept[3][0]) == pytest.approx(1e-5)


def test_closing_in_goes_on_to_the_stop_tolerance_and_lingering_ends_after_the_grace():
    cb = _callback(grace=3)
    assert _feed(cb, [1.0, 2e-5, 1e-7, 1e-10]) == 4 and not cb.use_kept  # IPOPT's own, exact
    cb = _callback(grace=3)
    assert _feed(cb, [1.0, 2e-5, 1e-5, 1e-5, 1e-5, 1e-5]) == 5


def test_a_try_stalls_when_its_violation_does_not_halve_within_the_window():
    limit = TryLimit(iterations=100, stall_window=5, stall_factor=0.5)
    assert _feed(_callback(limit=limit), [1.0, 0.9, 0.8, 0.7, 0.65, 0.6, 0.58, 0.57]) == 6
    # halving every 5 iterations is progress, and without a limit nothing stalls
    steady = [0.87 ** i for i in range(30)]
    assert _feed(_callback(limit=limit), steady) is None
    assert _feed(_callback(), [0.6] * 30) is None


def test_a_stalled_candidate_gives_way_to_the_next():
    """Three 0.15 m stairs with 4 steps plateau near a 0.6 m violation; the search stops that
    try long before max_iterations_per_try and plans with the next candidate."""
    data = {
        "initial": {"com": [0.0, 0.0, 1.1], "velocity": [0, 0, 0],
                    "orientation": [0.70710678, 0.0, 0.0, 0.70710678],
                    "angular_velocity": [0, 0, 0]},
        "goal": {"com": [0.0, 2.5, 1.55], "rest": True},
        "terrain": {"ground_height": 0.0, "features": [
            {"type": "block", "axis": "y", "start": 0.75, "end": 10.0, "height": 0.15},
            {"type": "block", "axis": "y", "start": 1.25, "end": 10.0, "height": 0.15},
            {"type": "block", "axis": "y", "start": 1.75, "end": 10.0, "height": 0.15}]},
        "solver": {"max_wall_time": 30.0}}
    plan = Planner().plan(task_from_dict(data))
    first, *rest = [a for a in plan.schedule.attempts if a.outcome in ("chosen", "failed")]
    assert first.steps == 4 and first.outcome == "failed" and "stalled after" in first.detail
    assert first.iterations < 60  # max_iterations_per_try is 100
    assert plan.solver.success and rest[-1].outcome == "chosen"


def test_an_iteration_that_would_end_past_the_deadline_is_not_begun(monkeypatch):
    """Iterations 1 s apart, a deadline 2.5 s after the first: the third (at 2 s) stops the
    solve, since the next one would end at 3 s; a budget is the time until the answer."""
    import hopper_planner.solver as solver

    clock = iter(float(t) for t in range(100))
    monkeypatch.setattr(solver.time, "perf_counter", lambda: next(clock))
    cb = _callback(feasible_within=None)
    cb.deadline = 2.5
    assert _feed(cb, [1.0, 0.9, 0.8, 0.7, 0.6]) == 3 and cb.out_of_time
