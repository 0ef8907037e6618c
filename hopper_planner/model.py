"""The single-rigid-body model with one massless limb (Section II-A, Table I).

Numbers come from ``config/defaults.yaml`` (Table I); a task's ``robot`` section overrides them.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hopper_planner.errors import TaskError
from hopper_planner.schema import Vector, spec


@dataclass(frozen=True)
class RobotModel:
    """A cuboid body with a point foot that must stay inside a box in the body frame."""

    body_size: Vector = field(metadata=spec(length=3, gt=0.0, doc="cuboid l_x, l_y, l_z (m)"))
    mass: float = field(metadata=spec(gt=0.0, doc="kg"))
    inertia: Vector = field(metadata=spec(length=3, gt=0.0, doc="principal moments (kg m^2)"))
    friction_coefficient: float = field(metadata=spec(gt=0.0, doc="static friction mu"))
    nominal_height: float = field(metadata=spec(gt=0.0, doc="h_b, CoM above the foot (m)"))
    kinematic_box_size: Vector = field(metadata=spec(length=3, gt=0.0, doc="leg box (m)"))
    force_gain_max: float = field(metadata=spec(gt=0.0, doc="upper bound of each gamma"))
    gravity: float = field(metadata=spec(gt=0.0, doc="m/s^2, acting along -z"))

    def check(self, key: str) -> None:
        i1, i2, i3 = self.inertia
        if i1 + i2 < i3 or i2 + i3 < i1 or i1 + i3 < i2:
            raise TaskError(f"{key}.inertia", "principal moments violate the triangle "
                            f"inequality of a rigid body: {self.inertia}")
        top_of_box = -self.nominal_height + self.kinematic_box_size[2] / 2.0
        if top_of_box >= -self.body_size[2] / 2.0:
            raise TaskError(f"{key}.kinematic_box_size", "the leg box reaches into the body: "
                            "nominal_height must exceed body_size[2]/2 + kinematic_box_size[2]/2")

    @property
    def inertia_diagonal(self) -> np.ndarray:
        """Principal moments of inertia, shape (3,)."""
        return np.asarray(self.inertia, dtype=float)

    @property
    def weight(self) -> float:
        """m g (N)."""
        return self.mass * self.gravity

    @property
    def body_half_extents(self) -> np.ndarray:
        """Half sizes of the body cuboid, shape (3,)."""
        return np.asarray(self.body_size, dtype=float) / 2.0

    @property
    def body_radius(self) -> float:
        """Radius of the sphere about the CoM that encloses the body cuboid (m)."""
        return float(np.linalg.norm(self.body_half_extents))

    @property
    def box_center(self) -> np.ndarray:
        """Centre of the kinematic box in the body frame: nominal_height below the CoM, (3,)."""
        return np.array([0.0, 0.0, -self.nominal_height])

    @property
    def box_lower(self) -> np.ndarray:
        """lb of eq. (6), body frame, shape (3,)."""
        return self.box_center - np.asarray(self.kinematic_box_size) / 2.0

    @property
    def box_upper(self) -> np.ndarray:
        """ub of eq. (6), body frame, shape (3,)."""
        return self.box_center + np.asarray(self.kinematic_box_size) / 2.0

    def body_corners(self) -> np.ndarray:
        """The 8 corners of the body cuboid in the body frame, shape (8, 3)."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return signs * self.body_half_extents

    def body_surface_points(self, n: int) -> np.ndarray:
        """Points on the body cuboid's surface (body frame), an n x n grid per face without
        repeats along shared edges, shape (P, 3)."""
        u = np.linspace(-1.0, 1.0, n)
        a, b = np.meshgrid(u, u)
        points = []
        for axis in range(3):
            others = [i for i in range(3) if i != axis]
            for sign in (-1.0, 1.0):
                p = np.zeros((a.size, 3))
                p[:, axis] = sign
                p[:, others[0]], p[:, others[1]] = a.ravel(), b.ravel()
                points.append(p * self.body_half_extents)
        return np.unique(np.concatenate(points), axis=0)
