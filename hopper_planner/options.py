"""Option sections shared by task files and node parameters: cost, solver, formulation,
initial guess and validation. Values come from config/defaults.yaml; there are no defaults in
code."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from hopper_planner.errors import TaskError
from hopper_planner.schema import spec
from hopper_planner.terrain.base import GapDetection
from hopper_planner.terrain.features import SmoothingOptions
from hopper_planner.terrain.grid import GridOptions


@dataclass(frozen=True)
class CostWeights:
    force: float = field(metadata=spec(ge=0.0))
    limb_velocity: float = field(metadata=spec(ge=0.0))
    duration: float = field(metadata=spec(ge=0.0))


@dataclass(frozen=True)
class SolverOptions:
    constraint_tolerance: float = field(metadata=spec(gt=0.0))
    max_iterations: int = field(metadata=spec(ge=1))
    max_wall_time: float = field(metadata=spec(gt=0.0))
    print_level: int = field(metadata=spec(ge=0, le=12))
    linear_solver: Literal["mumps", "spral"]
    optimality_tolerance: float = field(metadata=spec(gt=0.0))
    mu_strategy: Literal["adaptive", "monotone"] = field()
    stop_at_first_feasible: bool = field()
    feasible_stop_tolerance: float = field(metadata=spec(gt=0.0))
    feasible_grace_iterations: int = field(metadata=spec(ge=0))
    hessian: Literal["auto", "exact", "limited-memory"] = field()
    limited_memory_history: int = field(metadata=spec(ge=1))
    quasi_newton_max_iterations: int = field(metadata=spec(ge=1))
    polish_steps: int = field(metadata=spec(ge=0))
    polish_regularisation: float = field(metadata=spec(gt=0.0))
    warm_projection_steps: int = field(metadata=spec(ge=0))
    warm_goal_move: bool = field()
    warm_projection_within: float = field(metadata=spec(gt=0.0))
    projection_halvings: int = field(metadata=spec(ge=0))
    projection_slow_in_a_row: int = field(metadata=spec(ge=0))
    projection_slow_ratio: float = field(metadata=spec(gt=0.0, le=1.0))

    def check(self, key: str) -> None:
        if self.feasible_stop_tolerance > self.constraint_tolerance:
            raise TaskError(f"{key}.feasible_stop_tolerance",
                            f"must be <= constraint_tolerance ({self.constraint_tolerance})")


@dataclass(frozen=True)
class ClearanceOptions:
    samples_per_interval: int = field(metadata=spec(ge=1))
    body_samples_per_interval: int = field(metadata=spec(ge=1))
    foot_radius: float = field(metadata=spec(ge=0.0))
    foot_margin: float = field(metadata=spec(ge=0.0))
    body_margin: float = field(metadata=spec(ge=0.0))
    landing_flatness: float = field(metadata=spec(gt=0.0))
    foothold_slope_share: float = field(metadata=spec(gt=0.0, le=1.0))
    gap_edge_margin: float = field(metadata=spec(ge=0.0))
    travel_smoothing: float = field(metadata=spec(gt=0.0))


@dataclass(frozen=True)
class HeightMapOptions(GridOptions):
    map_margin: float = field(metadata=spec(ge=0.0))
    crop_margin: float = field(metadata=spec(ge=0.0))
    crop_quantum: float = field(metadata=spec(gt=0.0))


@dataclass(frozen=True)
class FormulationOptions:
    impulse_split: Literal["paper", "linear"]
    quaternion_component_bound: float = field(metadata=spec(ge=1.0))
    clearance: ClearanceOptions
    terrain_smoothing: SmoothingOptions
    height_map: HeightMapOptions
    gap_detection: GapDetection


@dataclass(frozen=True)
class GuessOptions:
    flight_clearance: float = field(metadata=spec(ge=0.0))
    dt: float = field(metadata=spec(gt=0.0))
    force_weight: float = field(metadata=spec(gt=0.0))
    leg_rounds: int = field(metadata=spec(ge=0))


@dataclass(frozen=True)
class SimulationOptions:
    method: str
    rtol: float
    atol: float
    samples_per_interval: int


@dataclass(frozen=True)
class ValidationOptions:
    method: str
    rtol: float = field(metadata=spec(gt=0.0))
    atol: float = field(metadata=spec(gt=0.0))
    samples_per_interval: int = field(metadata=spec(ge=1))
    force_tolerance: float = field(metadata=spec(ge=0.0))
    foot_speed_tolerance: float = field(metadata=spec(ge=0.0))
    friction_tolerance: float = field(metadata=spec(ge=0.0))
    contact_height_tolerance: float = field(metadata=spec(ge=0.0))
    penetration_tolerance: float = field(metadata=spec(ge=0.0))
    kinematic_tolerance: float = field(metadata=spec(ge=0.0))
    body_face_samples: int = field(metadata=spec(ge=2))
    max_com_rmse: float = field(metadata=spec(gt=0.0))
    max_orientation_error: float = field(metadata=spec(gt=0.0))
    max_goal_error: float = field(metadata=spec(gt=0.0))
    max_final_speed_error: float = field(metadata=spec(gt=0.0))
    max_final_angular_speed_error: float = field(metadata=spec(gt=0.0))
    rest_hold_time: float = field(metadata=spec(gt=0.0))
    max_rest_drift: float = field(metadata=spec(gt=0.0))

    def simulation(self) -> SimulationOptions:
        return SimulationOptions(self.method, self.rtol, self.atol, self.samples_per_interval)
