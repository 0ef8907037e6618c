"""Task files: the schema, the errors that name the key, and the command line."""
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from hopper_planner import resources
from hopper_planner.errors import TaskError
from hopper_planner.plan import JSON_KEYS, SOLVER_KEYS, load_plan
from hopper_planner.task import load_task, task_from_dict

BASE = resources.load_yaml(resources.task_path("obstacle"))


def with_change(path: str, value):
    """A copy of the obstacle task with one dotted key set (value None deletes it)."""
    data = json.loads(json.dumps(BASE))
    node = data
    keys = path.split(".")
    for key in keys[:-1]:
        node = node.setdefault(key, {}) if not key.isdigit() else node[int(key)]
    last = keys[-1]
    if value is None:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return data


@pytest.mark.parametrize("path, value, key, reason", [
    ("robot.massa", 80.0, "robot.massa", "unknown key"),
    ("robot.mass", "heavy", "robot.mass", "expected a number"),
    ("robot.mass", -1.0, "robot.mass", "must be > 0"),
    ("robot.mass", float("nan"), "robot.mass", "finite"),
    ("robot.inertia", [1.0, 1.0], "robot.inertia", "expected 3 numbers"),
    ("robot.inertia", [1.0, 1.0, 5.0], "robot.inertia", "triangle inequality"),
    ("robot.friction_coefficient", 0.0, "robot.friction_coefficient", "must be > 0"),
    ("robot.kinematic_box_size", [0.6, -0.6, 0.2], "robot.kinematic_box_size[1]", "must be > 0"),
    ("schedule.knots_per_phase", 0, "schedule.knots_per_phase", "must be >= 2"),
    ("schedule.steps", 2.5, "schedule.steps", "expected an integer"),
    ("schedule.dt_max", 0.001, "schedule.dt_max", "must be >= dt_min"),
    ("initial.orientation", [1.0, 1.0, 0.0, 0.0], "initial.orientation", "unit quaternion"),
    ("initial.velocity", None, "initial.velocity", "required key is missing"),
    ("goal", None, "goal.com", "required key is missing"),
    ("goal.rest", "yes", "goal.rest", "expected true or false"),
    ("goal.velocity", [1.0, 0.0, 0.0], "goal.velocity", None),  # fine without rest: no error
    ("goal.max_tilt", 0.0, "goal.max_tilt", "must be > 0"),
    ("schedule.steps", "many", "schedule.steps", "must be one of auto"),
    ("schedule.steps", 13, "schedule.steps", "more than max_steps"),
    ("constraints.orientation", [{"flight_phase": 0, "at": "middle", "axis": "x", "angle": 180}],
     "constraints.orientation[0].angle", "angles are in radians"),
    ("goal.com", [0.0, 0.9, float("inf")], "goal.com[2]", "finite"),
    ("goal.com", [0.0, 0.9, 0.1], "goal.com", "above the terrain"),
    ("goal.com", [0.0, 200.0, 1.1], "goal.com", "cover at most"),
    ("terrain.features.0.type", "volcano", "terrain.features[0].type", "must be one of"),
    ("terrain.features.0.span", "wide", "terrain.features[0].span", "expected a number"),
    ("solver.linear_solver", "ma57", "solver.linear_solver", "must be one of"),
    ("constraints.orientation", [{"flight_phase": 5, "at": "middle", "axis": "x", "angle": 3.1}],
     "constraints.orientation[0].flight_phase", "only 2 flight phases"),
    ("constraints.orientation", [{"flight_phase": 0, "at": "noon", "axis": "x", "angle": 3.1}],
     "constraints.orientation[0].at", "must be one of"),
])
def test_bad_task_files_name_the_key(path, value, key, reason):
    if reason is None:
        task_from_dict(with_change(path, value))
        return
    with pytest.raises(TaskError) as error:
        task_from_dict(with_change(path, value))
    assert error.value.key == key
    assert reason in str(error.value)


def test_rest_contradicting_a_final_velocity_is_refused():
    data = with_change("goal.rest", True)
    data["goal"]["velocity"] = [0.5, 0.0, 0.0]
    with pytest.raises(TaskError, match="contradicts goal.rest"):
        task_from_dict(data)


def test_shipped_tasks_parse_with_paper_values():
    for name in ("obstacle", "gap", "somersault"):
        task = load_task(name)
        assert task.robot.mass == 80.0 and task.robot.friction_coefficient == 0.7
        assert task.robot.inertia == (2.6167, 2.6167, 1.2)
        assert np.allclose(task.robot.box_lower, [-0.3, -0.3, -1.2])
        assert np.allclose(task.robot.box_upper, [0.3, 0.3, -1.0])
        assert task.initial.com == (0.0, -1.4, 1.1) and task.goal.com == (0.0, 0.9, 1.1)
    assert (load_task("obstacle").schedule.steps, load_task("obstacle").schedule.knots_per_phase) == (3, 10)
    assert (load_task("gap").schedule.steps, load_task("gap").schedule.knots_per_phase) == (3, 8)
    assert (load_task("somersault").schedule.steps, load_task("somersault").schedule.knots_per_phase) == (4, 15)


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hopper_planner.cli", *args],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def test_cli_writes_json_with_exactly_the_documented_keys(tmp_path):
    out = tmp_path / "plan.json"
    result = _run("gap", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert "succeeded" in result.stdout
    data = json.loads(out.read_text())
    assert list(data) == list(JSON_KEYS)
    assert set(data["solver"]) == set(SOLVER_KEYS)
    n = len(data["t"])
    assert all(len(data[k]) == n for k in ("com", "quat_wxyz", "omega_body", "foot", "force", "contact"))
    assert all(len(row) == 4 for row in data["quat_wxyz"])
    assert all(isinstance(c, bool) for c in data["contact"])
    plan = load_plan(out)
    assert plan.solver.success and plan.solver.max_violation <= 5e-5


@pytest.mark.parametrize("content, needle", [
    ("robot: {mass: [1, 2]\n", "malformed YAML"),
    ("- just\n- a list\n", "mapping"),
    (yaml.safe_dump(with_change("robot.mass", 0)), "robot.mass: must be > 0"),
    (yaml.safe_dump(with_change("extra", 1)), "extra: unknown key"),
])
def test_cli_reports_bad_files_without_traceback(tmp_path, content, needle):
    path = tmp_path / "task.yaml"
    path.write_text(content)
    result = _run(str(path))
    assert result.returncode == 2
    assert needle in result.stderr
    assert "Traceback" not in result.stderr


def test_cli_unknown_task_name_lists_the_shipped_ones():
    result = _run("volcano")
    assert result.returncode == 2 and "obstacle" in result.stderr and "Traceback" not in result.stderr
