"""The disk cache of compiled problems (hopper_planner/problem_cache.py): a fresh planner
(a fresh process, as far as the cache can tell) restores a structure another one built, for a
new map of the same window too, and plans exactly as a cold build does; an entry whose header
does not match — another CasADi version, changed formulation code, another structure under
its name — or that is corrupt is rebuilt, never used."""
from __future__ import annotations

import casadi
import numpy as np
import pytest

from hopper_planner import problem_cache
from hopper_planner.planner import Planner
from hopper_planner.problem_cache import DiskCache
from hopper_planner.task import load_task, with_schedule
from hopper_planner.terrain.height_map import HeightGrid
from plan_helpers import on_grid, same_plan

MB = 1024 * 1024


def _ridge_task(height: float):
    """The obstacle task on a 5 cm ridge map of one window (`height` changes the data only)."""
    base = with_schedule(load_task("obstacle"), 3, 8)
    ys, xs = np.mgrid[-3.0:3.0001:0.05, -2.0:2.0001:0.05]
    grid = HeightGrid(np.maximum(0.0, height * (1.0 - np.abs(ys) / 0.15)), 0.05, (-2.0, -3.0))
    return on_grid(base, grid)


def test_a_same_window_map_is_restored_from_disk_and_plans_like_a_cold_build(tmp_path):
    disk = DiskCache(tmp_path, 512 * MB)
    first = Planner(cache_size=1, disk_cache=disk).plan(_ridge_task(0.4))
    assert first.solver.success and first.solver.build_source == "built"
    assert len(list(tmp_path.glob("*.nlp"))) == 1
    # another planner (nothing in memory), another map of the window: restored, not built
    warm = Planner(cache_size=1, disk_cache=disk).plan(_ridge_task(0.5))
    assert warm.solver.build_source == "disk"
    cold = Planner(cache_size=1, disk_cache=None).plan(_ridge_task(0.5))
    assert cold.solver.build_source == "built"
    assert warm.solver.success
    same_plan(warm, cold)
    crossing = np.argmin(np.abs(warm.foot[:, 1]))
    assert warm.foot[crossing, 2] > 0.5          # the new map's higher ridge is cleared


@pytest.mark.parametrize("change", ["casadi", "code"])
def test_a_stale_entry_is_rebuilt_never_used(tmp_path, monkeypatch, change):
    task = with_schedule(load_task("obstacle"), 3, 8)
    disk = DiskCache(tmp_path, 512 * MB)
    reference = Planner(cache_size=1, disk_cache=disk).plan(task)
    (entry,) = tmp_path.glob("*.nlp")
    if change == "casadi":
        monkeypatch.setattr(casadi, "__version__", casadi.__version__ + "-other")
    else:
        monkeypatch.setattr(problem_cache, "source_digest", lambda: "changed formulation code")
    assert disk.load(problem_key(task)).reason.startswith("stale entry discarded")
    assert not entry.exists()                    # discarded ...
    again = Planner(cache_size=1, disk_cache=disk).plan(task)
    assert again.solver.build_source == "built"  # ... and rebuilt
    same_plan(again, reference)
    assert disk.load(problem_key(task)).reason == "hit"   # the new entry is valid


def test_another_structure_under_an_entrys_name_or_a_corrupt_entry_is_rebuilt(tmp_path):
    disk = DiskCache(tmp_path, 512 * MB)
    small, other = with_schedule(load_task("obstacle"), 3, 8), with_schedule(load_task("obstacle"), 3, 6)
    Planner(cache_size=1, disk_cache=disk).plan(small)
    (entry,) = tmp_path.glob("*.nlp")
    entry.rename(disk.path(problem_key(other)))  # a hash collision, as far as names go
    plan = Planner(cache_size=1, disk_cache=disk).plan(other)
    assert plan.solver.build_source == "built" and plan.solver.success
    assert plan.n_knots == 3 * 6 + 2 * 6 + 1     # its own structure, not the 8-knot one
    disk.path(problem_key(other)).write_bytes(b"not a pickle")
    assert disk.load(problem_key(other)).reason.startswith("unreadable entry discarded")
    assert Planner(cache_size=1, disk_cache=disk).plan(other).solver.build_source == "built"


def test_the_directory_is_trimmed_least_recently_used_first(tmp_path):
    disk = DiskCache(tmp_path, 512 * MB)
    planner = Planner(cache_size=1, disk_cache=disk)
    tasks = [with_schedule(load_task("obstacle"), 2, n) for n in (4, 5)]
    for task in tasks:
        planner.plan(task)
    sizes = sorted(p.stat().st_size for p in tmp_path.glob("*.nlp"))
    assert len(sizes) == 2
    disk.max_bytes = sizes[-1]                  # room for one entry only
    disk.load(problem_key(tasks[0]))            # the first is now the most recently used
    disk._trim()
    assert [p.name for p in tmp_path.glob("*.nlp")] == [disk.path(problem_key(tasks[0])).name]


def test_the_cache_directory_comes_from_the_environment_or_is_off(monkeypatch, tmp_path):
    monkeypatch.setenv(problem_cache.ENV, str(tmp_path / "here"))
    assert DiskCache.from_config().directory == tmp_path / "here"
    monkeypatch.setenv(problem_cache.ENV, "off")
    assert DiskCache.from_config() is None
    monkeypatch.delenv(problem_cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert DiskCache.from_config().directory == tmp_path / "xdg" / "hopper_planner" / "nlp"


def problem_key(task) -> str:
    from hopper_planner.planner import structure_key
    return structure_key(task)


def _hessian_made(planner: Planner, task) -> bool:
    """Whether the compiled problem of `task` has made (or deserialised) its Hessian piece."""
    pieces = planner.compile(task)[0].form.functions.pieces
    return pieces.is_made("hess_lag" if "hess_lag" in pieces else "hess")


@pytest.mark.parametrize("terrain", ["features", "grid"])
def test_with_hessian_auto_the_hessian_is_made_only_when_needed(tmp_path, terrain):
    """solver.hessian auto: neither a fresh build nor a disk-cache hit takes second derivatives
    while L-BFGS solves; writing the entry makes the Hessian (it is on disk for a fallback),
    and a fallback to the exact Hessian makes it."""
    import dataclasses

    base = with_schedule(load_task("obstacle"), 3, 8) if terrain == "features" else _ridge_task(0.4)
    task = base.replace(solver=dataclasses.replace(base.solver, hessian="auto"))
    disk = DiskCache(tmp_path, 512 * MB)
    built = Planner(cache_size=1, disk_cache=disk)
    plan = built.plan(task, store=False)
    assert plan.solver.success and plan.solver.hessian == "limited-memory"
    assert not _hessian_made(built, task)
    built.store_pending()
    assert _hessian_made(built, task)  # the entry holds it

    restored = Planner(cache_size=1, disk_cache=disk)
    again = restored.plan(task)
    assert again.solver.build_source == "disk" and not _hessian_made(restored, task)
    same_plan(again, plan)

    cut = task.replace(solver=dataclasses.replace(task.solver, quasi_newton_max_iterations=2))
    fallback = Planner(cache_size=1, disk_cache=None)
    late = fallback.plan(cut)
    assert late.solver.success and late.solver.hessian == "exact", late.solver.message
    assert _hessian_made(fallback, cut)
