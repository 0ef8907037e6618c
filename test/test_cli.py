"""Every command the README promises, run as a user runs it (a subprocess), and the README's
accuracy table checked against a fresh validation."""
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import independent as ind
from hopper_planner.plan import load_plan
from hopper_planner.validation import validate
from ros_helpers import node_env

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent
TASKS = Path(__file__).parent / "tasks"
PNG = b"\x89PNG\r\n\x1a\n"


def _run(command: str, *args, cwd=None, env=None, timeout=300):
    return subprocess.run([str(BIN / command), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=timeout)


def test_hopper_validate_passes_a_saved_plan_and_fails_a_tampered_one(tmp_path):
    out = tmp_path / "plan.json"
    assert _run("hopper-plan", "obstacle", "--out", out).returncode == 0
    good = _run("hopper-validate", out)
    assert good.returncode == 0, good.stdout + good.stderr
    assert "FEASIBLE" in good.stdout and "INFEASIBLE" not in good.stdout
    data = json.loads(out.read_text())
    k = int(np.argmax([f[2] for f in data["force"]]))
    data["force"][k][1] += 2.0 * data["force"][k][2]  # far outside the friction cone
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    result = _run("hopper-validate", bad)
    assert result.returncode == 1
    assert "INFEASIBLE" in result.stdout and "FAIL friction_cone" in result.stdout
    missing = _run("hopper-validate", tmp_path / "none.json")
    assert missing.returncode == 2 and "Traceback" not in missing.stderr


def test_hopper_plan_validate_and_plot_write_the_table_and_the_figures(tmp_path):
    figures = tmp_path / "figs"
    result = _run("hopper-plan", "gap", "--validate", "--plot", figures)
    assert result.returncode == 0, result.stderr
    assert "validation: FEASIBLE" in result.stdout and "paper" in result.stdout
    written = sorted(figures.glob("*.png"))
    assert [p.name for p in written] == sorted(
        f"gap_{n}.png" for n in ("snapshots", "com_height", "complementarity", "forces",
                                 "quaternion"))
    for path in written:
        assert path.read_bytes()[:8] == PNG and path.stat().st_size > 10_000


def test_a_custom_task_file_plans_and_its_plan_reloads(tmp_path):
    out = tmp_path / "wall.json"
    result = _run("hopper-plan", TASKS / "wall_swing.yaml", "--out", out)
    assert result.returncode == 0, result.stderr
    assert "task wall_swing" in result.stdout
    plan = load_plan(out)
    assert plan.solver.success and plan.n_knots == 5 * 6 + 1


def _readme_accuracy() -> dict[str, tuple[list[float], float, float]]:
    """The README's `hopper-plan TASK --validate` table: {task: (CoM RMSE, max theta with the
    foot torque, max theta with the knot torques replayed)}."""
    text = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\| (obstacle|gap|somersault) \| \[([^\]]+)\] \| \[[^\]]+\] \| "
                      r"([0-9.e-]+) \| ([0-9.e-]+) \|", text, flags=re.M)
    return {name: ([float(v) for v in rmse.split(",")], float(theta), float(replay))
            for name, rmse, theta, replay in rows}


def test_the_readme_accuracy_table_holds(solved):
    table = _readme_accuracy()
    assert set(table) == {"obstacle", "gap", "somersault"}
    for name, (rmse, theta, replay) in table.items():
        task, plan = solved[name]
        metrics = validate(task, plan, task.validation).metrics
        # each number at most what the README says (to its printed digit), or round-off
        assert np.all(metrics.com_rmse <= np.maximum(1.5 * np.asarray(rmse), 1e-10)), (name, metrics.com_rmse)
        assert metrics.max_orientation_error <= max(1.05 * theta, 1e-3), (name, metrics.max_orientation_error)
        assert metrics.replay_max_orientation_error <= 1.05 * replay, (name, metrics.replay_max_orientation_error)


def test_the_papers_impulse_split_plans_with_its_own_torque_impulses(planner):
    """impulse_split: paper — eq. (11) for forces *and* knot torques; the plan satisfies the
    paper's equations written independently, and replaying its torques reproduces it."""
    import dataclasses

    from hopper_planner.task import load_task

    task = load_task("obstacle")
    task = task.replace(formulation=dataclasses.replace(task.formulation, impulse_split="paper"))
    plan = planner.plan(task)
    assert plan.solver.success, plan.solver.message
    res = ind.dynamics_residuals(task, plan)
    assert max(res.values()) <= 5e-5, res
    assert max(ind.torque_magnitudes(task, plan)) > 100.0  # the torque branch carried load
    verdict = validate(task, plan, task.validation)
    assert verdict.metrics.replay_max_orientation_error < 0.1


def test_hopper_demo_runs_the_main_job(tmp_path):
    env = dict(node_env(71), PYTHONPATH=os.environ.get("PYTHONPATH", ""))
    result = _run("hopper-demo", cwd=tmp_path, env=env, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "succeeded" in result.stdout and "FEASIBLE" in result.stdout
    assert len(list((tmp_path / "out" / "demo").glob("*.png"))) == 5  # figures.write_all


@pytest.mark.parametrize("command", ["hopper-plan", "hopper-demo", "planner_node",
                                     "simulator_node"])
def test_help_prints_usage_and_exits_without_running(command):
    """--help must not start a node or a demo (it did: planner_node --help just ran)."""
    result = _run(command, "--help", env=node_env(69), timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith("usage: " + command), result.stdout
    assert "[INFO]" not in result.stdout + result.stderr  # no node was created
    if command.endswith("_node"):
        assert "robot.mass = 80.0" in result.stdout and "frame_id = 'map' (read-only)" in \
            result.stdout
    if command == "hopper-plan":
        assert "exit status: 0 plan found" in result.stdout


def test_an_output_that_cannot_be_written_is_refused_before_the_solve(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    for option, target in (("--out", blocker / "plan.json"), ("--plot", blocker / "figs")):
        result = _run("hopper-plan", "obstacle", option, target)
        assert result.returncode == 2, result.stdout + result.stderr
        assert f"error: {option} {target}: cannot create" in result.stderr
        assert "Traceback" not in result.stderr and "solver" not in result.stdout
    for args, needle in ((("--plot", tmp_path / "f", "--format", "png,jpeg"), "--format png,jpeg"),
                         (("--animate", tmp_path / "a.mp4"), "a .gif file")):
        result = _run("hopper-plan", "obstacle", *args)
        assert result.returncode == 2 and needle in result.stderr, result.stderr
        assert "solver" not in result.stdout
    nested = tmp_path / "new" / "deeper" / "plan.json"  # a missing folder is created
    assert _run("hopper-plan", "obstacle", "--out", nested).returncode == 0
    assert load_plan(nested).n_knots == 51


def test_hopper_plan_leaves_its_problem_in_the_disk_cache_for_the_next_process(tmp_path):
    """The plan's report comes before the disk-cache write (the write is no longer part of the
    wait for the plan), but the write still happens: the next process restores the problem."""
    env = dict(os.environ, HOPPER_PLANNER_CACHE_DIR=str(tmp_path / "cache"))
    first = _run("hopper-plan", "gap", env=env)
    assert first.returncode == 0, first.stdout + first.stderr
    assert "(built)" in first.stdout
    assert list((tmp_path / "cache").iterdir()), "nothing written to the disk cache"
    second = _run("hopper-plan", "gap", env=env)
    assert second.returncode == 0, second.stdout + second.stderr
    assert "(disk)" in second.stdout, second.stdout


def test_hopper_plan_warm_starts_from_a_plan_file_and_says_when_it_cannot(tmp_path):
    """--warm-start PLAN.json: a nudged goal starts from the plan's knots (the summary says
    "warm start"); a plan of another schedule is not used, and the output says why; a file
    that is no plan is refused before anything is solved."""
    import yaml

    from hopper_planner import resources

    plan = tmp_path / "obstacle.json"
    assert _run("hopper-plan", "obstacle", "--out", plan).returncode == 0
    data = resources.load_yaml(resources.task_path("obstacle"))
    data["goal"]["com"][1] += 0.1
    nudged = tmp_path / "nudged.yaml"
    nudged.write_text(yaml.safe_dump(data))
    warm = _run("hopper-plan", nudged, "--warm-start", plan)
    assert warm.returncode == 0, warm.stdout + warm.stderr
    assert "(warm start)" in warm.stdout and "not used" not in warm.stdout, warm.stdout
    other = _run("hopper-plan", TASKS / "wall_swing.yaml", "--warm-start", plan)
    assert other.returncode == 0, other.stdout + other.stderr
    assert "not used (the plan has 51 knots, the task's schedule 31)" in other.stdout
    assert "(warm start)" not in other.stdout
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    refused = _run("hopper-plan", nudged, "--warm-start", bad)
    assert refused.returncode == 2 and "a plan file needs the keys" in refused.stderr
    assert "solver" not in refused.stdout and "Traceback" not in refused.stderr
