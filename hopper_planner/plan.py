"""The Plan: knot trajectories of one solve plus the solver's statistics; JSON in and out.

JSON layout (world frame, z up; metres, newtons, seconds; N+1 knots):
  task: str, t: [N+1], com: [N+1][3], quat_wxyz: [N+1][4] (body to world),
  omega_body: [N+1][3] (rad/s, body frame), foot: [N+1][3], force: [N+1][3] (contact force on
  the robot, world frame), contact: [N+1] (bool: foot on the ground),
  solver: {success, status, iterations, build_time_s, solve_time_s, max_violation},
  schedule: {automatic, reason, steps, knots_per_phase, attempts: [...]} — how the number of
  steps was chosen (optional when reading: older files lack it).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import numpy as np

from hopper_planner.errors import HopperPlannerError

JSON_KEYS = ("task", "t", "com", "quat_wxyz", "omega_body", "foot", "force", "contact", "solver",
             "schedule")
OPTIONAL_KEYS = ("schedule",)
SOLVER_KEYS = ("success", "status", "iterations", "build_time_s", "solve_time_s", "max_violation")


@dataclass
class SolverStats:
    """What the solve did. ``max_violation`` is recomputed from the constraints, not IPOPT's."""

    success: bool
    status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    max_violation: float
    worst_constraint: str = ""
    worst_knot: Optional[int] = None
    n_variables: int = 0
    n_constraints: int = 0
    objective: float = 0.0
    message: str = ""
    build_source: str = ""  # "built", "disk" (a serialised disk-cache entry), "library" (its
    # native library, problem_cache.py) or "memory"
    warm_start: bool = False  # started from a previous plan's solution (Planner.plan warm_start)
    hessian: str = "exact"  # of the solve that gave the plan: "exact", "limited-memory" (L-BFGS)
    # or "none" (status Warm_Start_Projected: the warm start projected, no IPOPT iteration)
    warm_shift_s: float = 0.0  # the warm start's solution shifted by this much in time (warm_along)
    polish_steps: int = 0  # Gauss-Newton steps onto the constraints: of a kept iterate, or of
    # the warm start (status Warm_Start_Projected)

    def summary(self) -> str:
        where = f" ({self.worst_constraint} at knot {self.worst_knot})" if self.worst_constraint else ""
        return (f"{'succeeded' if self.success else 'FAILED'}: {self.status}, "
                f"{self.iterations} iterations, build {self.build_time_s:.3f} s"
                + (f" ({self.build_source})" if self.build_source else "")
                + f", solve {self.solve_time_s:.3f} s" + (
                    "" if not self.warm_start else " (warm start)" if not self.warm_shift_s
                    else f" (warm start shifted {self.warm_shift_s:.3f} s)")
                + (" (L-BFGS)" if self.hessian == "limited-memory" else "")
                + f", max violation {self.max_violation:.2e}{where}")


@dataclass
class Plan:
    """Knot trajectories; arrays are (N+1, d) with N the number of intervals."""

    task: str
    t: np.ndarray           # (N+1,)
    com: np.ndarray         # (N+1, 3)
    quat_wxyz: np.ndarray   # (N+1, 4)
    omega_body: np.ndarray  # (N+1, 3)
    foot: np.ndarray        # (N+1, 3)
    force: np.ndarray       # (N+1, 3)
    contact: np.ndarray     # (N+1,) bool
    solver: SolverStats
    velocity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (N+1, 3), not in JSON
    schedule: Any = None  # ScheduleReport of the search that produced it (JSON: its dictionary)
    # (structure key, solution vector x) of the NLP it came from: a replan of the same
    # structure may start from it (Planner.plan's warm_start); not in JSON
    solution: Optional[tuple[str, np.ndarray]] = field(default=None, repr=False)

    @property
    def n_knots(self) -> int:
        return int(self.t.shape[0])

    @property
    def dt(self) -> np.ndarray:
        """Interval durations, (N,)."""
        return np.diff(self.t)

    def to_json_dict(self) -> dict[str, Any]:
        solver = {k: getattr(self.solver, k) for k in SOLVER_KEYS}
        return {
            "task": self.task, "t": self.t.tolist(), "com": self.com.tolist(),
            "quat_wxyz": self.quat_wxyz.tolist(), "omega_body": self.omega_body.tolist(),
            "foot": self.foot.tolist(), "force": self.force.tolist(),
            "contact": [bool(c) for c in self.contact], "solver": solver,
            "schedule": (self.schedule.to_json_dict() if hasattr(self.schedule, "to_json_dict")
                         else self.schedule),
        }

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_json_dict(), indent=1))


def plan_from_json_dict(data: Any) -> Plan:
    """Inverse of :meth:`Plan.to_json_dict`; raises HopperPlannerError on a malformed file."""
    required = set(JSON_KEYS) - set(OPTIONAL_KEYS)
    if not isinstance(data, dict) or not required <= set(data) <= set(JSON_KEYS):
        raise HopperPlannerError(f"a plan file needs the keys {', '.join(JSON_KEYS)} "
                                 f"({', '.join(OPTIONAL_KEYS)} optional) and no others")
    try:
        t = np.asarray(data["t"], float)
        arrays = {k: np.asarray(data[k], float) for k in ("com", "quat_wxyz", "omega_body",
                                                          "foot", "force")}
        contact = np.asarray(data["contact"], bool)
        solver = SolverStats(**{k: data["solver"][k] for k in SOLVER_KEYS})
    except (KeyError, TypeError, ValueError) as error:
        raise HopperPlannerError(f"malformed plan file: {error}") from None
    n = t.shape[0]
    widths = {"com": 3, "quat_wxyz": 4, "omega_body": 3, "foot": 3, "force": 3}
    for key, width in widths.items():
        if arrays[key].shape != (n, width):
            raise HopperPlannerError(f"plan file: {key} must have shape [{n}][{width}]")
    if contact.shape != (n,) or n < 2 or np.any(np.diff(t) <= 0):
        raise HopperPlannerError("plan file: contact must have one flag per knot and t must increase")
    schedule = data.get("schedule")
    if schedule is not None and not isinstance(schedule, dict):
        raise HopperPlannerError("plan file: schedule must be a mapping")
    return Plan(str(data["task"]), t, contact=contact, solver=solver, schedule=schedule, **arrays)


def load_plan(path: Path) -> Plan:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise HopperPlannerError(f"cannot read plan {path}: {error}") from None
    return plan_from_json_dict(data)
