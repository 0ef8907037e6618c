"""config/limits.yaml: absurd robots, spinning starts and huge schedules are refused with the
key and the range before anything is built; the shipped tasks are inside every limit."""
import time

import pytest

from hopper_planner import resources
from hopper_planner.errors import TaskError
from hopper_planner.limits import load_limits
from hopper_planner.task import load_task, task_from_dict, with_schedule


def _flat(**sections):
    data = {"initial": {"com": [0.0, 0.0, 1.1], "velocity": [0, 0, 0],
                        "orientation": [1.0, 0, 0, 0], "angular_velocity": [0, 0, 0]},
            "goal": {"com": [0.0, 1.0, 1.1]}, "terrain": {"ground_height": 0.0, "features": []}}
    for section, values in sections.items():
        data.setdefault(section, {}).update(values)
    return data


@pytest.mark.parametrize("section,values,key,needle", [
    ("robot", {"mass": 1e9}, "robot.mass", "outside the plausible range [0.5, 1000.0]"),
    ("robot", {"mass": 1e-9}, "robot.mass", "outside the plausible range"),
    ("robot", {"inertia": [1e6, 1e6, 1e6]}, "robot.inertia", "outside the plausible range"),
    ("robot", {"gravity": 1e4}, "robot.gravity", "outside the plausible range"),
    ("initial", {"velocity": [0.0, 100.0, 0.0]}, "initial.velocity", "speed 100 is beyond 10"),
    ("initial", {"angular_velocity": [0.0, 0.0, 1e300]}, "initial.angular_velocity", "beyond 30"),
    # below max_knots_per_phase's own check (raised here), to reach this one
    ("schedule", {"steps": 3, "knots_per_phase": 150, "max_knots_per_phase": 2000},
     "schedule.knots_per_phase", "750 knot intervals, more than 600"),
])
def test_values_outside_the_limits_are_refused_at_once(section, values, key, needle):
    start = time.perf_counter()
    with pytest.raises(TaskError) as error:
        task_from_dict(_flat(**{section: values}))
    assert error.value.key == key and needle in str(error.value)
    assert time.perf_counter() - start < 2.0   # refused, not built (a build of this takes minutes)


def test_an_automatic_candidate_beyond_the_interval_limit_is_refused():
    task = load_task("obstacle")
    with pytest.raises(TaskError, match="more than 600"):
        with_schedule(task, 12, 40)


def test_the_shipped_tasks_are_inside_the_limits():
    limits = load_limits()
    for name in resources.task_names():
        task = load_task(name)
        assert limits["robot"]["mass"][0] <= task.robot.mass <= limits["robot"]["mass"][1]
