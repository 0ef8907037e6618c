"""Shared fixtures: each shipped task is solved once per test session."""
from __future__ import annotations

import pytest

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
