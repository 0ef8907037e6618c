"""Shared fixtures: each shipped task is solved once per test session.

The session's disk cache of compiled problems (hopper_planner/problem_cache.py) is a fresh
temporary directory, inherited by the node processes the tests start: a test run neither reads
nor fills the user's cache."""
from __future__ import annotations

import os
import tempfile

import pytest

from hopper_planner.problem_cache import ENV, LIBRARIES_ENV

os.environ[ENV] = tempfile.mkdtemp(prefix="hopper_planner_test_cache_")
os.environ[LIBRARIES_ENV] = "off"  # no background compiles beside the tests (test_native_library turns them on)

from hopper_planner.planner import Planner
from hopper_planner.task import load_task

SHIPPED = ("obstacle", "gap", "somersault")


@pytest.fixture(scope="session")
def planner() -> Planner:
    return Planner(cache_size=8)


@pytest.fixture(scope="session")
def solved(planner):
    """{task name: (task, plan)} for the shipped tasks, solved from the automatic guess."""
    out = {}
    for name in SHIPPED:
        task = load_task(name)
        out[name] = (task, planner.plan(task))
    return out
