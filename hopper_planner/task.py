"""Tasks: robot, terrain, initial state, goal, phase schedule, extra constraints, cost, solver.

A task file is YAML with the sections below; every section is merged over
``config/defaults.yaml`` and parsed strictly (unknown keys, wrong types, NaN/inf and physically
impossible values raise :class:`~hopper_planner.errors.TaskError` naming the key).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Optional, Sequence, Union

import numpy as np
import yaml

from hopper_planner import quaternion as Q
from hopper_planner import resources
from hopper_planner.errors import TaskError
from hopper_planner.limits import check_intervals, check_limits, load_limits
from hopper_planner.model import RobotModel
from hopper_planner.phases import PhaseSchedule
from hopper_planner.schema import Vector, merge, parse, spec
from hopper_planner.terrain import Terrain, TerrainSpec
from hopper_planner.options import (CostWeights, FormulationOptions, GuessOptions, SolverOptions,
                                    ValidationOptions)
from hopper_planner.terrain.features import feature_terrain

_UNIT_NORM_TOLERANCE = 1e-3  # quaternions typed by hand carry a few digits


def _unit_quaternion(values: Vector, key: str) -> Vector:
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > _UNIT_NORM_TOLERANCE:
        raise TaskError(key, f"must be a unit quaternion (w, x, y, z); its norm is {norm:.6g}")
    return tuple(v / norm for v in values)


@dataclass(frozen=True)
class InitialState:
    com: Vector = field(metadata=spec(length=3))
    velocity: Vector = field(metadata=spec(length=3))
    orientation: Vector = field(metadata=spec(length=4))
    angular_velocity: Vector = field(metadata=spec(length=3, doc="body frame"))

    def check(self, key: str) -> None:
        object.__setattr__(self, "orientation",
                           _unit_quaternion(self.orientation, f"{key}.orientation"))


@dataclass(frozen=True)
class Goal:
    """The desired final state (c) — the CoM, and optionally how the plan must end."""

    com: Vector = field(metadata=spec(length=3))
    rest: bool = field(metadata=spec(doc="end standing still, upright"))
    max_tilt: float = field(metadata=spec(gt=0.0, le=math.pi, doc="rad, body z from vertical"))
    orientation: Optional[Vector] = field(default=None, metadata=spec(length=4))
    velocity: Optional[Vector] = field(default=None, metadata=spec(length=3, doc="m/s, world"))
    angular_velocity: Optional[Vector] = field(default=None,
                                               metadata=spec(length=3, doc="rad/s, body"))

    def check(self, key: str) -> None:
        if self.orientation is not None:
            object.__setattr__(self, "orientation",
                               _unit_quaternion(self.orientation, f"{key}.orientation"))
        if self.rest:
            for name in ("velocity", "angular_velocity"):
                value = getattr(self, name)
                if value is not None and any(v != 0.0 for v in value):
                    raise TaskError(f"{key}.{name}", f"contradicts {key}.rest: true (a plan "
                                    f"that ends at rest ends with zero {name.replace('_', ' ')})")

    @property
    def final_velocity(self) -> Optional[np.ndarray]:
        """CoM velocity the last knot must have (world, (3,)), or None when free."""
        if self.rest:
            return np.zeros(3)
        return None if self.velocity is None else np.asarray(self.velocity, float)

    @property
    def final_angular_velocity(self) -> Optional[np.ndarray]:
        """Body angular velocity the last knot must have ((3,)), or None when free."""
        if self.rest:
            return np.zeros(3)
        return None if self.angular_velocity is None else np.asarray(self.angular_velocity, float)


Auto = Literal["auto"]


@dataclass(frozen=True)
class ScheduleOptions:
    """The phase schedule: how many contact phases ("steps") and knots, and the time bounds.

    ``steps`` and ``knots_per_phase`` may be ``auto``: the planner then chooses them
    (:mod:`hopper_planner.schedule_search`) within ``max_steps`` and ``max_knots_per_phase``.
    """

    steps: Union[int, Auto] = field(metadata=spec(ge=1, doc="contact phases, or auto"))
    knots_per_phase: Union[int, Auto, list[int]] = field(
        metadata=spec(ge=2, doc="intervals per phase (one for all, or one per phase), or auto"))
    dt_min: float = field(metadata=spec(gt=0.0))
    dt_max: float = field(metadata=spec(gt=0.0))
    max_turn_per_interval: float = field(metadata=spec(gt=0.0, le=math.pi))
    max_stance_tilt_per_interval: float = field(metadata=spec(gt=0.0, le=math.pi))
    max_steps: int = field(metadata=spec(ge=1))
    max_knots_per_phase: int = field(metadata=spec(ge=2))
    nominal_knots_per_phase: int = field(metadata=spec(ge=2))
    coarse_knots_per_phase: int = field(metadata=spec(ge=2))
    nominal_hop_length: float = field(metadata=spec(gt=0.0))
    max_hop_length: float = field(metadata=spec(gt=0.0))
    max_climb_per_flight: float = field(metadata=spec(gt=0.0))
    max_drop_per_flight: float = field(metadata=spec(gt=0.0))
    turn_utilisation: float = field(metadata=spec(gt=0.0, le=1.0))
    max_iterations_per_try: int = field(metadata=spec(ge=1))
    stall_window: int = field(metadata=spec(ge=0, doc="iterations; 0: never stop a stalled try"))
    stall_factor: float = field(metadata=spec(gt=0.0, le=1.0))
    max_tries: int = field(metadata=spec(ge=1))
    max_turn_error: float = field(metadata=spec(gt=0.0))

    def check(self, key: str) -> None:
        if self.dt_max < self.dt_min:
            raise TaskError(f"{key}.dt_max", f"must be >= dt_min ({self.dt_min})")
        if isinstance(self.steps, int) and self.steps > self.max_steps:
            raise TaskError(f"{key}.steps", f"{self.steps} is more than max_steps ({self.max_steps})")
        knots = self.knots_per_phase
        if knots != "auto" and max(knots if isinstance(knots, list) else [knots]) > self.max_knots_per_phase:
            raise TaskError(f"{key}.knots_per_phase", f"{knots} is more than "
                            f"max_knots_per_phase ({self.max_knots_per_phase})")
        if isinstance(knots, list) and isinstance(self.steps, int) and len(knots) != 2 * self.steps - 1:
            raise TaskError(f"{key}.knots_per_phase", f"{len(knots)} values for "
                            f"{2 * self.steps - 1} phases ({self.steps} steps)")
        if self.nominal_hop_length > self.max_hop_length:
            raise TaskError(f"{key}.nominal_hop_length", f"must be <= max_hop_length "
                            f"({self.max_hop_length})")

    @property
    def is_auto(self) -> bool:
        return self.steps == "auto" or self.knots_per_phase == "auto"

    def phases(self) -> PhaseSchedule:
        if self.is_auto:
            raise ValueError("an automatic schedule has no phases until the planner chooses it")
        knots = self.knots_per_phase
        return PhaseSchedule(self.steps, tuple(knots) if isinstance(knots, list) else knots)


_AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


@dataclass(frozen=True)
class OrientationConstraint:
    """Orientation at one knot of a flight phase: a turn of ``angle`` about the world ``axis``
    applied to the initial orientation, q = q_axis(angle) ⊗ q_0 (the somersault of Case 3)."""

    flight_phase: int = field(metadata=spec(ge=0, doc="0 = first flight"))
    at: Literal["start", "middle", "end"]
    axis: Union[Literal["x", "y", "z"], Vector] = field(metadata=spec(length=3))
    angle: float = field(metadata=spec(doc="rad"))

    def axis_vector(self) -> np.ndarray:
        vector = np.asarray(_AXES[self.axis] if isinstance(self.axis, str) else self.axis)
        return vector / np.linalg.norm(vector)

    def check(self, key: str) -> None:
        if not isinstance(self.axis, str) and np.linalg.norm(self.axis) < 1e-9:
            raise TaskError(f"{key}.axis", "must be a non-zero vector")
        if abs(self.angle) > 2.0 * math.pi + 1e-9:
            raise TaskError(f"{key}.angle", f"{self.angle:g} is beyond 2π: angles are in "
                            f"radians ({self.angle:g} degrees would be "
                            f"{math.radians(self.angle):.4f})")

    def target(self, initial: np.ndarray) -> np.ndarray:
        """Target unit quaternion (4,) given the initial orientation (4,)."""
        return Q.multiply(Q.from_axis_angle(self.axis_vector(), self.angle), initial)


@dataclass(frozen=True)
class GapCrossing:
    """Assign gap number ``gap`` (in the order of the terrain's gaps) to flight ``flight_phase``."""

    gap: int = field(metadata=spec(ge=0))
    flight_phase: int = field(metadata=spec(ge=0))


@dataclass(frozen=True)
class Constraints:
    orientation: list[OrientationConstraint] = field(default_factory=list)
    gap_crossings: Optional[list[GapCrossing]] = None  # None: assigned automatically


@dataclass(frozen=True)
class TaskFile:
    """The schema of a task file after merging with the defaults."""

    robot: RobotModel
    initial: InitialState
    goal: Goal
    terrain: TerrainSpec
    schedule: ScheduleOptions
    constraints: Constraints
    cost: CostWeights
    solver: SolverOptions
    formulation: FormulationOptions
    guess: GuessOptions
    validation: ValidationOptions
    name: str = "task"


@dataclass(frozen=True)
class Task:
    """Everything the formulation needs; ``terrain`` may come from a file or a height map."""

    name: str
    robot: RobotModel
    terrain: Terrain
    initial: InitialState
    goal: Goal
    schedule: ScheduleOptions
    constraints: Constraints
    cost: CostWeights
    solver: SolverOptions
    formulation: FormulationOptions
    guess: GuessOptions
    validation: ValidationOptions

    @property
    def phases(self) -> PhaseSchedule:
        return self.schedule.phases()

    def replace(self, **changes: Any) -> "Task":
        return dataclasses.replace(self, **changes)


def task_from_dict(data: Any, name: str = "task", terrain: Optional[Terrain] = None,
                   base_dir: Optional[Path] = None) -> Task:
    """Parse a task dictionary (merged over the defaults) and check it; raises TaskError.

    With `terrain` given (a height map, or a terrain object to reuse across tasks so that the
    compiled NLP can be reused), the ``terrain`` section is not needed and not used. A
    ``terrain.height_map`` file is found from `base_dir` (the task file's folder).
    """
    if not isinstance(data, dict):
        raise TaskError("(top level)", f"a task must be a mapping of sections, got {type(data).__name__}")
    merged = merge(resources.defaults(), data)
    merged.setdefault("name", name)
    if terrain is not None:
        merged["terrain"] = {"ground_height": 0.0, "features": []}
    parsed: TaskFile = parse(TaskFile, merged)
    limits = load_limits()  # checked before anything is built
    check_limits(parsed.robot, parsed.initial, limits)
    check_intervals(parsed.schedule.steps, parsed.schedule.knots_per_phase, limits)
    if terrain is None and parsed.terrain.height_map is not None:
        terrain = _grid_terrain(parsed, base_dir)
    elif terrain is None:
        terrain = feature_terrain(parsed.terrain, parsed.formulation.terrain_smoothing,
                                  parsed.formulation.gap_detection, "terrain")
    fields = {f.name: getattr(parsed, f.name) for f in dataclasses.fields(TaskFile)}
    fields["terrain"] = terrain
    task = Task(**fields)
    check_task(task)
    return task


def _grid_terrain(parsed: "TaskFile", base_dir: Optional[Path]) -> Terrain:
    """A task file's gridded terrain, by the planner node's path: on the map, cropped,
    smoothed (terrain/height_map.py)."""
    from hopper_planner.terrain.height_map import load_height_map, planning_terrain

    if parsed.terrain.features:
        raise TaskError("terrain.features", "a terrain is either features or a height_map, "
                        "not both")
    options = parsed.formulation.height_map
    grid = load_height_map(parsed.terrain.height_map, base_dir, "terrain.height_map", options)
    return planning_terrain(grid, np.asarray(parsed.initial.com[:2]), np.asarray(parsed.goal.com[:2]),
                            options, options.map_margin, options.crop_margin,
                            options.crop_quantum, parsed.formulation.gap_detection)


def load_task(name_or_path: str) -> Task:
    """Load a shipped task by name (``obstacle``) or a task file by path; raises TaskError."""
    path = resources.task_path(name_or_path)
    if not path.is_file():
        shipped = ", ".join(resources.task_names())
        raise TaskError("", f"no task file {str(path)!r} (shipped tasks: {shipped})")
    try:
        data = resources.load_yaml(path)
    except yaml.YAMLError as error:
        raise TaskError("", f"{path}: malformed YAML: {error}".replace("\n", " ")) from None
    return task_from_dict(data, Path(path).stem, base_dir=Path(path).parent)


def check_task(task: Task) -> None:
    """Cross-section checks; the reachability ones are necessary conditions, not sufficient.
    An automatic schedule is checked again per candidate by :func:`check_concrete`."""
    from hopper_planner.reachability import check_reachable

    gaps = task.terrain.gaps_along(np.asarray(task.initial.com[:2]), np.asarray(task.goal.com[:2]))
    for i, g in enumerate(task.constraints.gap_crossings or []):
        if g.gap >= len(gaps):
            raise TaskError(f"constraints.gap_crossings[{i}].gap",
                            f"the terrain has {len(gaps)} gaps (numbered from 0)")
    check_reachable(task)
    if not task.schedule.is_auto:
        check_concrete(task)


def check_concrete(task: Task) -> None:
    """Checks of a task whose schedule is chosen (steps and knots_per_phase are numbers)."""
    from hopper_planner.reachability import check_schedule

    n_flights = len(task.phases.flight_phases)
    for i, c in enumerate(task.constraints.orientation):
        if c.flight_phase >= n_flights:
            raise TaskError(f"constraints.orientation[{i}].flight_phase",
                            f"there are only {n_flights} flight phases (numbered from 0)")
    for i, g in enumerate(task.constraints.gap_crossings or []):
        if g.flight_phase >= n_flights:
            raise TaskError(f"constraints.gap_crossings[{i}].flight_phase",
                            f"there are only {n_flights} flight phases (numbered from 0)")
    check_schedule(task)


def with_schedule(task: Task, steps: int, knots_per_phase: Union[int, Sequence[int]]) -> Task:
    """`task` with a concrete schedule (checked); knots one for all phases or one per phase."""
    knots = knots_per_phase if isinstance(knots_per_phase, int) else [int(k) for k in knots_per_phase]
    if isinstance(knots, list) and len(set(knots)) == 1:
        knots = knots[0]
    check_intervals(steps, knots, load_limits())
    concrete = task.replace(schedule=dataclasses.replace(task.schedule, steps=steps,
                                                         knots_per_phase=knots))
    check_concrete(concrete)
    return concrete
