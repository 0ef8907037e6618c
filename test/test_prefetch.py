"""A new map's terrain made ready before the goal that follows it (planner_node): the
background runner keeps only the latest job and survives a failing one; a grid terrain's
prepare() makes the splines a plan evaluates, once even when two threads ask at the same
time, and the terrain still pickles (a disk-cache job carries it); the node prepares the
terrain of the newest goal's window when a new map arrives."""
from __future__ import annotations

import pickle
import threading
import time

import numpy as np

from hopper_planner.ros import common
from hopper_planner.task import load_task
from hopper_planner.terrain.grid import GridTerrain
from hopper_planner.terrain.height_map import sample_terrain

SPLINES = ("tensor_surface", "tensor_envelope", "tensor_floor")


def _ridge_terrain() -> GridTerrain:
    task = load_task("obstacle")
    grid = sample_terrain(task.terrain, 0.02, (-0.6, 0.6), (-1.0, 1.0))
    return GridTerrain(grid.heights, grid.resolution, grid.origin, task.formulation.height_map)


def test_the_runner_keeps_only_the_latest_job_and_outlives_a_failing_one():
    done, errors = [], []
    gate = threading.Event()
    runner = common.BackgroundLatest("test", errors.append)
    try:
        runner.offer(lambda: (gate.wait(10.0), done.append("first")))
        time.sleep(0.2)  # the first is running
        for name in ("second", "third", "fourth"):
            runner.offer(lambda name=name: done.append(name))
        gate.set()
        runner.offer(lambda: 1 / 0)
        deadline = time.monotonic() + 10.0
        while not errors and time.monotonic() < deadline:
            time.sleep(0.01)
        runner.offer(lambda: done.append("after the error"))
        deadline = time.monotonic() + 10.0
        while "after the error" not in done and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        assert runner.close(10.0)
    assert done[0] == "first" and "second" not in done and "third" not in done
    assert done[-1] == "after the error"
    assert len(errors) == 1 and isinstance(errors[0], ZeroDivisionError)
    runner.offer(lambda: done.append("closed"))  # offered after close: never run
    time.sleep(0.1)
    assert "closed" not in done


def test_prepare_makes_the_splines_once_for_two_threads_and_the_terrain_pickles(monkeypatch):
    terrain = _ridge_terrain()
    made = []
    fit = GridTerrain._make_spline

    def counted(self, kind):
        made.append(kind)
        time.sleep(0.05)  # widen the window in which a second thread would fit it too
        return fit(self, kind)

    monkeypatch.setattr(GridTerrain, "_make_spline", counted)
    threads = [threading.Thread(target=terrain.prepare) for _ in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(30.0)
    assert sorted(made) == sorted(["surface", "envelope", "floor"])
    assert all(key in terrain._functions for key in SPLINES)
    copy = pickle.loads(pickle.dumps(terrain))
    xy = np.array([[0.0, 0.0], [0.1, -0.3]])
    assert np.allclose(copy.numeric("envelope", xy, 0.05), terrain.numeric("envelope", xy, 0.05))
    copy.prepare()  # the copy has a lock of its own
