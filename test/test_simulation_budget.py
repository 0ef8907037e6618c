"""The re-integration stops when its budget runs out or it is asked to stop (the simulator
node's bound on its work per verdict), and runs to the end otherwise."""
import threading
import time

import pytest

from hopper_planner.errors import BudgetExceeded
from hopper_planner.planner import plan as make_plan
from hopper_planner.simulation import Budget
from hopper_planner.task import load_task
from hopper_planner.validation import validate


@pytest.fixture(scope="module")
def solved():
    task = load_task("gap")
    return task, make_plan(task)


def test_an_expired_budget_or_a_stop_ends_the_validation(solved):
    task, plan = solved
    with pytest.raises(BudgetExceeded, match="time budget exceeded"):
        validate(task, plan, task.validation, budget=Budget(deadline=time.perf_counter()))
    stop = threading.Event()
    stop.set()
    with pytest.raises(BudgetExceeded, match="stopped"):
        validate(task, plan, task.validation, budget=Budget(stop=stop))
    verdict = validate(task, plan, task.validation,
                       budget=Budget(deadline=time.perf_counter() + 60.0, stop=threading.Event()))
    assert verdict.feasible
