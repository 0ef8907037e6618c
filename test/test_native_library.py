"""Native libraries in the disk cache (hopper_planner/native_library.py, problem_cache.py,
cache_worker.py): a library restores the problem its entry holds and plans exactly as the
serialised entry and a cold build do (on analytic features and on a grid's deferred faces);
a library of other code, or one that does not load, is never used; a compile that fails is
noted and not tried again; the background worker writes the entry and the library for a
planner that writes none itself (planner_node's), without the planner waiting for it."""
from __future__ import annotations

import os
import time

import pytest

from hopper_planner import cache_worker, problem_cache
from hopper_planner.native_library import CompilerOptions
from hopper_planner.planner import Planner, structure_key
from hopper_planner.problem_cache import DiskCache
from hopper_planner.task import load_task, with_schedule
from hopper_planner.terrain.height_map import sample_terrain
from plan_helpers import on_grid, same_plan

MB = 1024 * 1024
COMPILER = CompilerOptions("cc", ("-O0", "-shared", "-fPIC"), 600.0)
WORKER_WAIT_S = 300.0  # a 3 x 4 gap problem compiles in about 8 s here


def _small_task():
    """The gap task with 3 steps of 4 knots (11 IPOPT iterations): a library of a few MB."""
    return with_schedule(load_task("gap"), 3, 4)


def _on_a_grid(task):
    """`task` on its own terrain sampled as a 5 cm height map (deferred terrain faces)."""
    return on_grid(task, sample_terrain(task.terrain, 0.05, (-1.0, 1.0), (-2.5, 2.5)))


def _wait_for_workers(disk: DiskCache) -> None:
    deadline = time.monotonic() + WORKER_WAIT_S
    while disk.pending_jobs() and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not disk.pending_jobs(), "the background worker did not finish"


@pytest.mark.parametrize("terrain", ["features", "grid"])
def test_a_library_restores_the_problem_and_plans_as_the_entry_and_a_cold_build(tmp_path,
                                                                                  terrain):
    task = _small_task() if terrain == "features" else _on_a_grid(_small_task())
    disk = DiskCache(tmp_path, 512 * MB, COMPILER)
    built = Planner(cache_size=1, disk_cache=disk)
    cold = built.plan(task, store=False)
    assert cold.solver.success and cold.solver.build_source == "built"
    key = structure_key(task)
    built._write(key, built.compile(task)[0].form)
    from_entry = Planner(cache_size=1, disk_cache=disk).plan(task, store=False)
    assert from_entry.solver.build_source == "disk"
    disk.store_library(key, built.compile(task)[0].form)
    assert disk.library_state(key) == "ready"
    assert disk.library_path(key).is_file() and disk.library_path(key, ".lib").is_file()
    restored = Planner(cache_size=1, disk_cache=disk)
    plan = restored.plan(task, store=False)
    assert plan.solver.build_source == "library" and plan.solver.success
    restored.store_pending()
    assert restored.library_state == "ready"  # said, and no worker asked for it again
    assert not disk.pending_jobs()
    same_plan(plan, cold)
    same_plan(plan, from_entry)


def test_a_library_of_other_code_or_one_that_does_not_load_is_never_used(tmp_path,
                                                                          monkeypatch):
    task = _small_task()
    key = structure_key(task)
    disk = DiskCache(tmp_path, 512 * MB, COMPILER)
    planner = Planner(cache_size=1, disk_cache=disk)
    reference = planner.plan(task, store=False)
    planner._write(key, planner.compile(task)[0].form)
    disk.store_library(key, planner.compile(task)[0].form)
    library, layout = disk.library_path(key), disk.library_path(key, ".lib")

    library.write_bytes(b"not a shared library")
    found = disk.load(key)
    assert found.snapshot is not None and not found.library and found.reason == "hit"
    assert not library.exists() and not layout.exists()  # the broken library is deleted

    disk.store_library(key, planner.compile(task)[0].form)
    old_library = disk.library_path(key)
    monkeypatch.setattr(problem_cache, "source_digest", lambda: "changed formulation code")
    assert disk.library_path(key) != old_library  # another header: never looked up
    assert disk.load(key).reason.startswith("stale entry discarded")
    assert not old_library.exists()  # discarded with the stale entry it belongs to
    again = Planner(cache_size=1, disk_cache=disk).plan(task, store=False)
    assert again.solver.build_source == "built"
    same_plan(again, reference)


def test_a_failed_compile_is_noted_and_not_tried_again(tmp_path):
    task = _small_task()
    key = structure_key(task)
    disk = DiskCache(tmp_path, 512 * MB, CompilerOptions("no-such-cc", ("-shared",), 60.0))
    planner = Planner(cache_size=1, disk_cache=disk)
    assert planner.plan(task).solver.success
    assert planner.library_state == "started"
    _wait_for_workers(disk)
    state = disk.library_state(key)
    assert state.startswith("failed: ") and "no C compiler 'no-such-cc'" in state, state
    assert disk.request(key, task) == state  # noted: no second worker
    assert not disk.pending_jobs()
    assert Planner(cache_size=1, disk_cache=disk).plan(task).solver.build_source == "disk"


def test_the_worker_writes_entry_and_library_for_a_planner_that_writes_none(tmp_path):
    """planner_node's planner (write_disk False) serialises nothing itself; the worker it
    starts builds the entry in its own process and compiles the library, and a fresh planner
    then restores the grid problem from the library and plans as the cold build did."""
    task = _on_a_grid(_small_task())
    key = structure_key(task)
    disk = DiskCache(tmp_path, 512 * MB, COMPILER)
    node = Planner(cache_size=1, disk_cache=disk, write_disk=False)
    cold = node.plan(task)
    assert cold.solver.success and node.library_state == "started"
    assert disk.request(key, task) == "pending"  # asked once, not once per goal
    _wait_for_workers(disk)
    assert disk.library_state(key) == "ready", disk.library_state(key)
    assert disk.path(key).is_file()  # the serialised entry, written by the worker
    plan = Planner(cache_size=1, disk_cache=disk).plan(task)
    assert plan.solver.build_source == "library"
    same_plan(plan, cold)


def test_a_job_file_that_is_no_job_fails_cleanly(tmp_path):
    job = tmp_path / "broken.job"
    job.write_bytes(b"not a pickle")
    assert cache_worker.run(job) == 1
    assert not job.exists()
    assert "did not unpickle" in (tmp_path / "broken.failed").read_text()
    assert cache_worker.main([]) == 2  # usage


def test_libraries_follow_config_cache_yaml_unless_the_environment_turns_them_off(monkeypatch,
                                                                                 tmp_path):
    monkeypatch.setenv(problem_cache.ENV, str(tmp_path))
    monkeypatch.setenv(problem_cache.LIBRARIES_ENV, "on")
    disk = DiskCache.from_config()
    assert disk.compiler is not None and disk.compiler.command == "cc"
    assert "-shared" in disk.compiler.flags and disk.nice == 19
    monkeypatch.setenv(problem_cache.LIBRARIES_ENV, "off")
    disk = DiskCache.from_config()
    assert disk.compiler is None and disk.library_state("any structure") == "off"
    assert disk.request("any structure", None) == "off" and not disk.pending_jobs()


def test_leftovers_of_a_stopped_worker_are_cleared_once_stale(tmp_path):
    disk = DiskCache(tmp_path, 512 * MB, COMPILER)
    old = time.time() - disk._stale_after() - 10.0
    build, temporary, job = tmp_path / "a.build", tmp_path / "b.so.tmp", tmp_path / "c.job"
    build.mkdir()
    (build / "pieces.c").write_text("int x;")
    temporary.write_bytes(b"")
    job.write_bytes(b"")
    fresh_build, fresh_job = tmp_path / "d.build", tmp_path / "e.job"
    fresh_build.mkdir()
    fresh_job.write_bytes(b"")
    for path in (build, temporary, job):
        os.utime(path, (old, old))
    assert disk.pending_jobs() == [fresh_job]  # the old job's worker is gone
    disk._trim()
    assert not build.exists() and not temporary.exists()
    assert fresh_build.exists()  # a worker may be compiling there


def test_a_worker_that_cannot_be_started_is_reported_not_raised(tmp_path, monkeypatch):
    disk = DiskCache(tmp_path, 512 * MB, COMPILER)

    def refuse(*args, **kwargs):
        raise OSError("no more processes")

    monkeypatch.setattr(problem_cache.subprocess, "Popen", refuse)
    state = disk.request("a structure", None)
    assert state.startswith("failed: the worker was not started") and "no more processes" in state
    assert not disk.pending_jobs()  # no job left behind to wait for
    unpicklable = disk.request("another structure", lambda: None)  # a lambda does not pickle
    assert unpicklable.startswith("failed: the worker was not started"), unpicklable
