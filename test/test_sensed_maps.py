"""Sensed maps end to end: a task file with a gridded terrain, the export that writes one, and
plans on noisy maps that hold against the ground the map was sensed from."""
import numpy as np
import pytest

from hopper_planner.cli import plan_main
from hopper_planner.errors import TaskError
from hopper_planner.planner import Planner
from hopper_planner.schedule_search import concrete_task
from hopper_planner.task import load_task
from hopper_planner.terrain import GridTerrain
from hopper_planner.terrain.height_map import HeightGrid, planning_terrain
from hopper_planner.validation import validate

TASK = """name: hop_on_map
initial: {{com: [0.0, -0.8, 1.1], velocity: [0, 0, 0], orientation: [0.70710678, 0, 0, 0.70710678],
          angular_velocity: [0, 0, 0]}}
goal: {{com: [0.0, 0.8, 1.1]}}
schedule: {{steps: 3, knots_per_phase: 8}}
terrain:
  height_map: {{file: {file}, resolution: 0.05, origin: [-2.0, -3.0]}}
"""


def _noisy_flat(sigma: float, unknown: float, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    heights = rng.normal(0.0, sigma, (121, 81))  # y in [-3, 3], x in [-2, 2] at 5 cm
    heights[rng.random(heights.shape) < unknown] = np.nan
    return heights


def test_a_noisy_flat_map_plans_and_holds_against_the_true_ground(tmp_path):
    np.save(tmp_path / "noisy.npy", _noisy_flat(0.01, 0.05))
    (tmp_path / "task.yaml").write_text(TASK.format(file="noisy.npy"))
    task = load_task(str(tmp_path / "task.yaml"))
    assert isinstance(task.terrain, GridTerrain)
    assert task.terrain.noise_level() == pytest.approx(0.01, rel=0.25)
    plan = Planner(cache_size=1).plan(task)
    assert plan.solver.success, plan.solver.message
    concrete = concrete_task(task, plan)
    # the surface the foot lands on is the ground, not the noise (a bare spline of the cells
    # keeps about half of it: 5 mm)
    walked = np.random.default_rng(1).uniform([-0.5, -1.2], [0.5, 1.2], (2000, 2))
    assert np.std(task.terrain.surface(walked)) < 0.0025
    assert np.max(np.abs(plan.foot[plan.contact][:, 2])) < 0.008
    # validated against the flat ground it was sensed from, to the map's accuracy
    truth = concrete.replace(terrain=GridTerrain(np.zeros((121, 81)), 0.05, (-2.0, -3.0),
                                                 task.formulation.height_map))
    verdict = validate(truth, plan, task.validation,
                       map_uncertainty=task.terrain.height_uncertainty())
    assert verdict.feasible, verdict.failed()


def test_export_writes_a_grid_that_plans_like_the_features(tmp_path, capsys):
    out = tmp_path / "obstacle.npy"
    assert plan_main(["obstacle", "--export-height-map", str(out), "--resolution", "0.05"]) == 0
    printed = capsys.readouterr().out
    heights = np.load(out)
    origin = printed.split("origin: [")[1].split("]")[0]
    x0, y0 = (float(v) for v in origin.split(","))
    analytic = load_task("obstacle")
    rows, cols = heights.shape
    xs, ys = x0 + 0.05 * np.arange(cols), y0 + 0.05 * np.arange(rows)
    gx, gy = np.meshgrid(xs, ys)
    assert np.allclose(heights, analytic.terrain.height(np.stack([gx, gy], -1)))
    assert heights.max() == pytest.approx(0.55)          # the ridge's crest is on the grid
    # the grid covers the start/goal box plus the crop and map margins
    o = analytic.formulation.height_map
    assert xs[0] <= -(o.crop_margin + o.map_margin) + 1e-9
    assert ys[0] <= analytic.initial.com[1] - o.crop_margin - o.map_margin + 1e-9
    assert ys[-1] >= analytic.goal.com[1] + o.crop_margin + o.map_margin - 1e-9


@pytest.mark.parametrize("spec, message", [
    ("{file: missing.npy, resolution: 0.05, origin: [0, 0]}", "no such file"),
    ("{file: bad.npy, resolution: 0.05, origin: [0, 0]}", "not a NumPy"),
    ("{file: ok.npy, resolution: -1, origin: [0, 0]}", "resolution must be positive"),
    ("{file: ok.npy, resolution: 0.05, origin: [0]}", "origin"),
    ("{file: ok.npy, resolution: 0.05}", "missing"),
    ("{file: nan.npy, resolution: 0.05, origin: [-2, -3]}", "no known cell"),
])
def test_bad_height_map_entries_are_refused_naming_the_key(tmp_path, spec, message):
    np.save(tmp_path / "ok.npy", np.zeros((121, 81)))
    np.save(tmp_path / "nan.npy", np.full((121, 81), np.nan))
    (tmp_path / "bad.npy").write_text("not an array")
    text = TASK.replace("height_map: {{file: {file}, resolution: 0.05, origin: [-2.0, -3.0]}}",
                        "height_map: " + spec.replace("{", "{{").replace("}", "}}"))
    (tmp_path / "task.yaml").write_text(text.format())
    with pytest.raises(TaskError, match=message) as error:
        load_task(str(tmp_path / "task.yaml"))
    assert "terrain.height_map" in str(error.value)


def test_a_goal_off_the_map_is_refused_before_any_solve():
    grid = HeightGrid(np.zeros((41, 41)), 0.05, (0.0, 0.0))
    task = load_task("obstacle")
    o = task.formulation.height_map
    with pytest.raises(TaskError, match="off the height map"):
        planning_terrain(grid, np.array([1.0, 1.0]), np.array([5.0, 1.0]), o, o.map_margin,
                         o.crop_margin, o.crop_quantum)


def _ridge_map(height: float) -> HeightGrid:
    ys, xs = np.mgrid[-3.0:3.0001:0.05, -2.0:2.0001:0.05]
    return HeightGrid(np.maximum(0.0, height * (1.0 - np.abs(ys) / 0.15)), 0.05, (-2.0, -3.0))


def test_a_new_map_of_the_same_window_reuses_the_compiled_nlp_and_plans_like_a_cold_build():
    base = load_task("obstacle")
    o = base.formulation.height_map
    start, goal = np.asarray(base.initial.com[:2]), np.asarray(base.goal.com[:2])

    def on(height):
        terrain = planning_terrain(_ridge_map(height), start, goal, o, o.map_margin,
                                   o.crop_margin, o.crop_quantum, base.formulation.gap_detection)
        return base.replace(terrain=terrain)

    warm = Planner(cache_size=2)
    first = warm.plan(on(0.4))
    second = warm.plan(on(0.5))                 # new heights, same window
    assert first.solver.success and second.solver.success
    assert first.solver.build_time_s > 0.0 and second.solver.build_time_s == 0.0
    cold = Planner(cache_size=1, disk_cache=None).plan(on(0.5))  # truly cold: built
    assert cold.solver.build_time_s > 0.0
    assert second.solver.iterations == cold.solver.iterations
    assert np.allclose(second.com, cold.com, atol=1e-9) and np.allclose(second.foot, cold.foot, atol=1e-9)
    # the plan is the new map's: the foot clears the higher ridge
    crossing = np.argmin(np.abs(second.foot[:, 1]))
    assert second.foot[crossing, 2] > 0.5


def test_another_window_or_a_flat_map_is_a_new_structure():
    base = load_task("obstacle")
    o = base.formulation.height_map
    start, goal = np.asarray(base.initial.com[:2]), np.asarray(base.goal.com[:2])
    ridge = planning_terrain(_ridge_map(0.4), start, goal, o, o.map_margin, o.crop_margin,
                             o.crop_quantum)
    flat = planning_terrain(_ridge_map(0.0), start, goal, o, o.map_margin, o.crop_margin,
                            o.crop_quantum)
    wider = planning_terrain(_ridge_map(0.4), start, goal + [0.0, 0.6], o, o.map_margin,
                             o.crop_margin, o.crop_quantum)
    keys = {t.structure_key() for t in (ridge, flat, wider)}
    assert len(keys) == 3
    again = planning_terrain(_ridge_map(0.3), start, goal, o, o.map_margin, o.crop_margin,
                             o.crop_quantum)
    assert again.structure_key() == ridge.structure_key()


def test_a_point_exactly_on_the_margin_of_a_float32_map_is_accepted():
    from hopper_planner.terrain.height_map import require_on_map

    origin = (float(np.float32(-0.6)), float(np.float32(-2.2)))    # as a PointCloud2 has it
    grid = HeightGrid(np.zeros((196, 61)), float(np.float32(0.02)), origin)
    x0, x1, y0, y1 = -0.6, 0.6, -2.2, 1.7                           # the map the user made
    require_on_map(grid, {"goal.com": np.array([x1 - 0.3, y1 - 0.3])}, 0.3)
    require_on_map(grid, {"goal.com": np.array([x0 + 0.3, y0 + 0.3])}, 0.3)
    with pytest.raises(TaskError, match="off the height map"):
        require_on_map(grid, {"goal.com": np.array([x1 - 0.299, 0.0])}, 0.3)
