"""The NLP's parameters p: what may change between solves of one compiled structure (the start
state, the goal's targets, a sensed map's uncertainty), each filled from a task by name.

Readers are looked up by name in :data:`READERS` (not stored as closures), so a compiled
problem restored from the disk cache (:mod:`hopper_planner.problem_cache`) fills its
parameters exactly as the freshly built one does.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import casadi as ca
import numpy as np

from hopper_planner.task import Task


def nearest_goal_orientation(task: Task) -> np.ndarray:
    """The goal quaternion with the sign that is reached by the shorter turn from the initial
    orientation: the plan's quaternions keep their sign, so -q would ask for an extra 2π."""
    q = np.asarray(task.goal.orientation, float)
    return q if np.dot(q, task.initial.orientation) >= 0.0 else -q


def gap_bands(task: Task) -> list[float]:
    """Direction, start and end of each crossed gap band (formulation/gaps.py)."""
    from hopper_planner.formulation.gaps import band_values  # gaps -> context -> parameters
    return band_values(task)


READERS: dict[str, Callable[[Task], Any]] = {
    "initial_com": lambda task: task.initial.com,
    "initial_orientation": lambda task: task.initial.orientation,
    "initial_velocity": lambda task: task.initial.velocity,
    "initial_angular_velocity": lambda task: task.initial.angular_velocity,
    "goal_orientation": nearest_goal_orientation,
    "goal_velocity": lambda task: task.goal.final_velocity,
    "goal_angular_velocity": lambda task: task.goal.final_angular_velocity,
    "map_uncertainty": lambda task: [task.terrain.height_uncertainty()],
    "gap_bands": gap_bands,
}


@dataclass
class Parameters:
    """Named NLP parameters, in the order of the parameter vector: ``names`` and ``sizes``
    (plain data, kept by the disk cache) and, while the NLP is being built, their symbols."""

    names: list[str] = field(default_factory=list)
    sizes: list[int] = field(default_factory=list)
    symbols: list[ca.SX] = field(default_factory=list)

    def add(self, name: str, size: int) -> ca.SX:
        if name not in READERS:
            raise KeyError(f"parameter {name!r} has no reader in formulation.parameters.READERS")
        sym = ca.SX.sym(name, size)
        self.names.append(name)
        self.sizes.append(size)
        self.symbols.append(sym)
        return sym

    @property
    def size(self) -> int:
        return int(sum(self.sizes))

    def vector(self) -> ca.SX:
        return ca.vertcat(*self.symbols) if self.symbols else ca.SX(0, 1)

    def values(self, task: Task) -> np.ndarray:
        """Numeric p (size,) for `task` (a task of the structure these were built for)."""
        if not self.names:
            return np.zeros(0)
        out = [np.asarray(READERS[name](task), float).ravel() for name in self.names]
        for name, size, value in zip(self.names, self.sizes, out):
            if value.size != size:
                raise ValueError(f"parameter {name}: {value.size} values, expected {size}")
        return np.concatenate(out)

    def stripped(self) -> "Parameters":
        """The same layout without symbols (picklable)."""
        return Parameters(list(self.names), list(self.sizes), [])
