"""The automatic schedule (steps and knots per phase) and the prechecks that say no fast."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hopper_planner import resources
from hopper_planner.errors import TaskError
from hopper_planner.reachability import auto_knots, required_turns
from hopper_planner.schedule_search import candidate_steps, fewest_steps
from hopper_planner.task import load_task, task_from_dict, with_schedule

BIN = Path(sys.executable).parent
UPRIGHT = [1.0, 0.0, 0.0, 0.0]


def flat_goal(distance: float, **extra) -> dict:
    data = {"initial": {"com": [0.0, 0.0, 1.1], "velocity": [0, 0, 0], "orientation": UPRIGHT,
                        "angular_velocity": [0, 0, 0]},
            "goal": {"com": [0.0, distance, 1.1], "rest": True},
            "terrain": {"ground_height": 0.0, "features": []}}
    for section, values in extra.items():
        data.setdefault(section, {}).update(values)
    return data


def test_candidate_steps_grow_with_the_distance_and_start_from_the_nominal_hop():
    nominal = load_task("obstacle_rest").schedule.nominal_hop_length
    first = [candidate_steps(task_from_dict(flat_goal(d)))[0][0] for d in (0.2, 1.0, 4.0, 8.0)]
    assert first == [max(1, int(np.floor(d / nominal + 0.5)) + 1) for d in (0.2, 1.0, 4.0, 8.0)]
    order, reason = candidate_steps(task_from_dict(flat_goal(4.0)))
    assert order[:3] == [first[2], first[2] + 1, first[2] - 1] and "m to go" in reason
    assert len(order) == len(set(order)) and max(order) <= 12


def test_a_gap_or_a_flip_needs_a_flight():
    assert fewest_steps(load_task("gap_rest"))[0] >= 2
    assert fewest_steps(load_task("somersault_rest"))[0] >= 2
    assert fewest_steps(task_from_dict(flat_goal(0.3)))[0] == 1


def test_auto_knots_follow_the_turn_each_flight_must_make():
    """The somersault's π by the middle of flight 0 means about 2π over that flight: it gets
    enough intervals to turn at turn_utilisation of the bound and to keep the integrator's
    error Θ³ / (6 n²) within max_turn_error — and it alone; the other phases keep the nominal
    count. The plan's rest tilt leaves room for that error."""
    from hopper_planner.formulation.terminal import planned_tilt
    from hopper_planner.reachability import turn_lag

    task = load_task("somersault_rest")
    s = task.schedule
    knots = auto_knots(task, 4)
    nominal = s.nominal_knots_per_phase
    assert knots[0] == nominal and all(k == nominal for k in knots[2:])
    flight = knots[1]
    theta = 2 * np.pi
    assert flight * s.turn_utilisation * s.max_turn_per_interval >= np.pi / 0.5 * 0.5
    assert theta ** 3 / (6 * flight ** 2) <= s.max_turn_error
    assert theta ** 3 / (6 * (flight - 1) ** 2) > s.max_turn_error  # the fewest that do
    ((_, before, knot, turn),) = required_turns(task, 4, knots)
    assert turn == pytest.approx(np.pi, abs=1e-6) and knot - knots[0] == flight // 2
    concrete = with_schedule(task, 4, knots)
    assert turn_lag(concrete) == pytest.approx(theta ** 3 / (6 * flight ** 2))
    assert planned_tilt(concrete) == pytest.approx(task.goal.max_tilt - turn_lag(concrete))
    assert auto_knots(load_task("obstacle_rest"), 4) == (nominal,) * 7


def test_a_full_turn_is_a_turn_of_2_pi_not_zero():
    data = resources.load_yaml(resources.task_path("somersault"))
    data["constraints"]["orientation"][0].update(angle=2 * np.pi, at="end", axis="z")
    task = task_from_dict(data)
    ((_, _, _, turn),) = required_turns(task, 4, 15)
    assert turn == pytest.approx(2 * np.pi, abs=1e-6)


def test_too_few_knots_for_a_turn_are_refused_naming_the_key():
    data = resources.load_yaml(resources.task_path("somersault"))
    data["schedule"]["knots_per_phase"] = 4  # π by knot 6: 6 intervals x 0.6 rad = 3.6 ... ok
    data["constraints"]["orientation"][0].update(angle=2 * np.pi, at="middle")
    with pytest.raises(TaskError) as error:
        task_from_dict(data)
    assert error.value.key == "schedule.knots_per_phase" and "needs a turn of 6.28" in str(error.value)


def _cli(tmp_path, data):
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(data))
    return subprocess.run([str(BIN / "hopper-plan"), str(path)], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("case, needle", [
    ("far", "goal.com: is 30.00 m from the start, but 6 steps (schedule.max_steps) cover at most"),
    ("wall", "terrain: rises 3.00 m between landable ground"),
    ("degrees", "constraints.orientation[0].angle: -180 is beyond 2π: angles are in radians"),
    ("one step over a gap", "schedule.steps: 1 step has no flight, but the way crosses a gap"),
    ("body in the terrain", "initial.com: the body box there is"),
    ("drop", "terrain: drops 2.00 m between landable ground"),
    ("pit", "goal.com: no landable ground within the foot's reach (0.42 m) of (0.000, 1.000)"),
])
def test_impossible_requests_are_refused_before_any_solve(tmp_path, case, needle):
    data = flat_goal(2.0)
    if case == "far":
        data = flat_goal(30.0, schedule={"max_steps": 6})
    elif case == "wall":
        data["goal"]["com"] = [0.0, 2.0, 4.1]
        data["terrain"]["features"] = [{"type": "block", "axis": "y", "start": 1.0, "end": 5.0,
                                        "height": 3.0}]
    elif case == "degrees":
        data["constraints"] = {"orientation": [{"flight_phase": 0, "at": "middle", "axis": "x",
                                                "angle": -180}]}
    elif case == "one step over a gap":
        data["terrain"]["features"] = [{"type": "gap", "axis": "y", "start": 0.5, "end": 1.5,
                                        "depth": 3.0}]
        data["schedule"] = {"steps": 1}
    elif case == "drop":  # 2 m down from y = 1 on (a "gap" too wide to be one: a lower level)
        data["goal"]["com"] = [0.0, 2.0, -0.9]
        data["terrain"]["features"] = [{"type": "gap", "axis": "y", "start": 1.0, "end": 9.0,
                                        "depth": 2.0}]
    elif case == "pit":  # "stand there" at the bottom of a 3 m pit 1 m wide
        data["goal"]["com"] = [0.0, 1.0, -1.9]
        data["terrain"]["features"] = [{"type": "gap", "axis": "y", "start": 0.5, "end": 1.5,
                                        "depth": 3.0}]
    elif case == "body in the terrain":  # a 1.05 m block beside the start, 0.1 m from the body
        data["terrain"]["features"] = [{"type": "block", "axis": "x", "start": 0.05, "end": 0.5,
                                        "height": 1.05}]
    result = _cli(tmp_path, data)
    assert result.returncode == 2, result.stdout + result.stderr
    assert needle in result.stderr and "Traceback" not in result.stderr
    assert "solver" not in result.stdout  # refused before any solve


def test_candidates_that_fail_prechecks_are_dropped_and_the_next_tried(planner):
    """A 3 m goal with at most 4 steps and a short nominal hop: the nominal count (7) is capped
    at max_steps, and a plan is found among the candidates tried in order. (At most 3 steps,
    1.5 m flights from rest, the zero-cost problem's convergence is luck: 73 iterations with
    stance turns up to 0.6 rad per interval, stalled at 0.2.)"""
    data = flat_goal(3.0, schedule={"max_steps": 4, "nominal_hop_length": 0.5})
    task = task_from_dict(data)
    plan = planner.plan(task)
    report = plan.schedule
    assert [a.steps for a in report.attempts][0] == 4
    assert plan.solver.success and report.chosen.steps in (3, 4)
    assert "automatically" in report.summary()


def test_the_wall_time_budget_covers_every_try(planner):
    """Half a second is less than one build: no candidate is solved, and the error says the
    budget ran out (a SolveError, not a fault of the task)."""
    from hopper_planner.errors import SolveError

    with pytest.raises(SolveError, match=r"no plan within solver.max_wall_time \(0.5 s\)"):
        planner.plan(task_from_dict(flat_goal(7.0, solver={"max_wall_time": 0.5})))


def test_a_concrete_schedule_is_checked_again():
    task = load_task("gap_rest")
    with pytest.raises(TaskError, match="1 step has no flight"):
        with_schedule(task, 1, 10)


def test_a_build_the_remaining_budget_cannot_hold_is_not_started():
    """A build cannot be interrupted, so after a failed try the search estimates the next
    build from the last one (seconds per knot interval) and skips candidates that would
    overrun solver.max_wall_time, and says why (no timing is asserted: the calls are)."""
    import time
    from types import SimpleNamespace

    from hopper_planner.schedule_search import SKIPPED, search

    task = task_from_dict(flat_goal(3.2, solver={"max_wall_time": 1.0},
                                    schedule={"max_tries": 5}))
    calls = []

    def solve(concrete, deadline, limit):  # a build of 0.01 s per interval, then failure
        n = concrete.schedule.steps
        calls.append(n)
        build = 0.01 * (2 * n - 1) * 10
        time.sleep(build)
        return SimpleNamespace(solver=SimpleNamespace(
            success=False, iterations=10, build_time_s=build, solve_time_s=0.0,
            message="failed", max_violation=1.0))

    plan, report = search(task, solve, lambda: False)
    # 5 steps first (0.9 s); then 0.1 s is left, less than any other build (2 steps: 0.3 s)
    assert calls == [5], calls
    skipped = [a for a in report.attempts if a.outcome == SKIPPED]
    assert skipped and "is less than its build" in skipped[0].detail
    assert plan is not None and report.steps == 5     # the nearest miss is still reported


def test_each_step_count_is_tried_again_with_coarse_knots_where_nothing_turns():
    """Automatic knots: every step count is a candidate twice, the nominal knots first, then
    coarse_knots_per_phase in the phases at the nominal count — a turning flight keeps the
    knots its turn needs. Knots the task gives are its own: no second candidate."""
    from hopper_planner.schedule_search import candidates

    task = load_task("somersault_rest")
    s = task.schedule
    order = candidates(task, [4, 5])
    assert [n for n, _ in order] == [4, 4, 5, 5]
    nominal, coarse = order[0][1], order[1][1]
    assert nominal == auto_knots(task, 4)
    turning = [i for i, k in enumerate(nominal) if k != s.nominal_knots_per_phase]
    assert turning == [1]
    assert coarse[1] == nominal[1]
    assert all(k == s.coarse_knots_per_phase for i, k in enumerate(coarse) if i != 1)
    fixed = task_from_dict(flat_goal(2.0, schedule={"knots_per_phase": 10}))
    assert candidates(fixed, [3, 4]) == [(3, 10), (4, 10)]


def test_a_warm_start_prefers_the_knots_its_plan_was_solved_with():
    """A plan solved with the coarse knots warm-starts that very candidate: it is tried first
    (its structure is compiled, its solution close), not the nominal knots of its step
    count."""
    from types import SimpleNamespace

    from hopper_planner.planner import _preferred_candidate, structure_key
    from hopper_planner.schedule_search import candidate_knots, coarse_knots

    task = task_from_dict(flat_goal(2.0))
    knots = coarse_knots(task, candidate_knots(task, 3))
    key = structure_key(with_schedule(task, 3, knots))
    warm = SimpleNamespace(schedule=SimpleNamespace(steps=3, knots_per_phase=knots),
                           solution=(key, None))
    assert _preferred_candidate(task, warm) == (3, knots)
    nominal = structure_key(with_schedule(task, 3, candidate_knots(task, 3)))
    warm.solution = (nominal, None)
    assert _preferred_candidate(task, warm) == (3, candidate_knots(task, 3))
    warm.solution = ("another structure", None)
    assert _preferred_candidate(task, warm) is None
