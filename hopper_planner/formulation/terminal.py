"""(c) The desired final state: the final CoM c_N = c_f (as bounds on c_N, see
:func:`goal_bounds`) and, when the task gives one, the final orientation.
"""
from __future__ import annotations

import numpy as np

from hopper_planner.formulation.context import NlpContext
from hopper_planner.formulation.orientation import orientation_target
from hopper_planner.nlp import Variables
from hopper_planner.task import Task


def build(nlp: NlpContext) -> None:
    t = nlp.task
    if t.goal.orientation is not None:
        goal = nlp.params.add("goal_orientation", 4, lambda task: task.goal.orientation)
        orientation_target(nlp, "goal_orientation", nlp.phases.n_intervals, goal)


def goal_bounds(variables: Variables, task: Task) -> tuple[np.ndarray, np.ndarray]:
    """Variable bounds with (c), c_N = c_f, applied: the goal CoM of `task`."""
    lower, upper = variables.bounds()
    block = variables.blocks["com"]
    last = block.start + (block.shape[0] - 1) * 3
    lower, upper = lower.copy(), upper.copy()
    lower[last:last + 3] = task.goal.com
    upper[last:last + 3] = task.goal.com
    return lower, upper
