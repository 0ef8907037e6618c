"""A new map's terrain made ready before the goal that follows it (planner_node, on a
LatestWorker of its own: test_worker.py): a grid terrain's
prepare() makes the splines a plan evaluates, once even when two threads ask at the same
time, and the terrain still pickles (a disk-cache job carries it); the node prepares the
terrain of the newest goal's window when a new map arrives."""
from __future__ import annotations

import pickle
import threading
import time

import numpy as np

from hopper_planner.task import load_task
from hopper_planner.terrain.grid import GridTerrain
from hopper_planner.terrain.height_map import sample_terrain

SPLINES = ("tensor_surface", "tensor_envelope", "tensor_floor")


def _ridge_terrain() -> GridTerrain:
    task = load_task("obstacle")
    grid = sample_terrain(task.terrain, 0.02, (-0.6, 0.6), (-1.0, 1.0))
    return GridTerrain(grid.heights, grid.resolution, grid.origin, task.formulation.height_map)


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
