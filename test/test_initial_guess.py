"""The guess's dynamically consistent CoM (guess_dynamics): its translational equations hold,
checked against the independent numpy writing of eqs. (12)-(13) (test/independent.py)."""
from types import SimpleNamespace

import numpy as np
import pytest

import independent
from hopper_planner import resources
from hopper_planner.guess_dynamics import consistent_com
from hopper_planner.schema import merge
from hopper_planner.task import task_from_dict


def _task(name: str, **over):
    return task_from_dict(merge(resources.load_yaml(resources.task_path(name)), over), name=name)


def _sketch(task, seed: int):
    rng = np.random.default_rng(seed)
    n = task.phases.n_intervals
    dt = rng.uniform(task.schedule.dt_min, task.schedule.dt_max, n)
    sketch = np.linspace(task.initial.com, task.goal.com, n + 1) + rng.normal(0.0, 0.05, (n + 1, 3))
    return dt, sketch


@pytest.mark.parametrize("name, over", [
    ("obstacle", {}),
    ("somersault", {}),
    ("gap", {"formulation": {"impulse_split": "linear"}}),
    ("obstacle", {"goal": {"rest": True}, "formulation": {"impulse_split": "linear"}}),
    ("obstacle", {"goal": {"velocity": [0.0, 0.5, 0.0]}}),
])
def test_the_guessed_com_and_forces_satisfy_the_translational_equations(name, over):
    """Eqs. (13) and (12) to rounding, the goal position (and final velocity / rest force
    where the task asks), no force in flight — for random knot durations and a noisy sketch.
    Planted bug (F⁻ weight h/3 instead of h/6 on f_{k+1} in the linear split): the three
    linear-split cases fail, eq13 off by 0.02-0.03 m/s."""
    task = _task(name, **over)
    dt, sketch = _sketch(task, seed=3)
    feet = sketch - np.array([0.0, 0.0, task.robot.nominal_height])
    com, force = consistent_com(task, sketch, dt, feet, task.guess.force_weight, rounds=1)
    n = task.phases.n_knots
    plan = SimpleNamespace(com=com, force=force, dt=dt, foot=feet, n_knots=n,
                           quat_wxyz=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)))
    residuals = independent.dynamics_residuals(task, plan)
    assert residuals["eq13"] < 1e-9 and residuals["eq12"] < 1e-9, residuals
    assert np.abs(com[-1] - np.asarray(task.goal.com)).max() < 1e-9
    assert np.abs(com[0] - np.asarray(task.initial.com)).max() == 0.0
    flight = [k for k in range(n) if k not in set(task.phases.contact_set)]
    assert np.abs(force[flight]).max(initial=0.0) == 0.0
    if task.goal.final_velocity is not None:
        v, _ = independent.final_velocities(task, plan)
        assert np.abs(v - np.asarray(task.goal.final_velocity)).max() < 1e-9
    if task.goal.rest:
        assert np.abs(force[-1] - task.robot.weight * np.array([0.0, 0.0, 1.0])).max() < 1e-6
    # and it is the sketch's nearest such motion, not any: stances carry about the weight
    stance = list(task.phases.contact_set)
    assert np.median(force[stance, 2]) > 0.3 * task.robot.weight
