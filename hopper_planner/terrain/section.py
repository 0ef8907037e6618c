"""The terrain along the straight way from start to goal: where the foot may land, and how much
higher each landable stretch lies than the one before it.

A point is *landable* when the contact constraints could hold there: the ground within the
landing dilation lies within ``landing_flatness`` of the surface's tangent plane (the
formulation's landing condition; with the foot radius alone, its smallest dilation, a
necessary condition), the slope is one the friction cone can stand on, and it lies outside
every gap band, ``gap_edge_margin`` from its edges.
Used by the prechecks (the largest climb one flight must make) and by the initial guess
(footholds snapped to landable ground).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

if TYPE_CHECKING:
    from hopper_planner.task import Task


@dataclass
class Section:
    """Samples along the way; arrays of shape (M,)."""

    start: np.ndarray      # (2,) start xy
    direction: np.ndarray  # (2,) unit vector towards the goal (zero if they coincide)
    s: np.ndarray          # distance from the start along the way (m)
    height: np.ndarray     # sharp terrain height
    landable: np.ndarray   # bool

    def xy(self, s: np.ndarray) -> np.ndarray:
        """Points (..., 2) at distances s along the way."""
        return self.start + np.asarray(s)[..., None] * self.direction

    def landable_at(self, s: float) -> bool:
        """Whether the sample nearest to distance s is landable."""
        return bool(self.landable[int(np.argmin(np.abs(self.s - s)))])

    def nearest_landable(self, s: float) -> float:
        """The landable sample nearest to distance s (s itself if none is landable)."""
        if not self.landable.any():
            return float(s)
        candidates = self.s[self.landable]
        return float(candidates[np.argmin(np.abs(candidates - s))])

    def climbs(self) -> list[tuple[float, float, float]]:
        """(rise, s_from, s_to) between consecutive landable stretches, largest rise first.
        A wall between two stretches is one climb; stairs are one climb per stair."""
        runs = _runs(self.landable)
        out = []
        for (a0, a1), (b0, b1) in zip(runs, runs[1:]):
            top_a = float(np.max(self.height[a0:a1]))
            low_b = float(np.min(self.height[b0:b1]))
            out.append((low_b - top_a, float(self.s[a1 - 1]), float(self.s[b0])))
        return sorted(out, reverse=True)

    def drops(self) -> list[tuple[float, float, float]]:
        """(drop, s_from, s_to) between consecutive landable stretches, largest first: the
        least a flight from one to the next must fall (lowest of the first minus highest of
        the second)."""
        runs = _runs(self.landable)
        out = []
        for (a0, a1), (b0, b1) in zip(runs, runs[1:]):
            drop = float(np.min(self.height[a0:a1])) - float(np.max(self.height[b0:b1]))
            out.append((drop, float(self.s[a1 - 1]), float(self.s[b0])))
        return sorted(out, reverse=True)


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index ranges of consecutive True values."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)))


MAX_SAMPLES = 20_000  # a bound on the work, whatever the distance


def section(task: "Task", resolution: float, dilation: Optional[float] = None) -> Section:
    """Sample the way from the task's start to its goal every `resolution` metres (coarser
    when that would take more than MAX_SAMPLES samples); landable with the landing condition
    at `dilation` (default: the foot radius alone, the smallest the formulation uses)."""
    start = np.asarray(task.initial.com[:2], float)
    goal = np.asarray(task.goal.com[:2], float)
    length = float(np.linalg.norm(goal - start))
    direction = (goal - start) / length if length > 0.0 else np.zeros(2)
    count = min(MAX_SAMPLES, max(2, int(np.ceil(length / resolution)) + 1))
    s = np.linspace(0.0, length, count)
    xy = start + s[:, None] * direction
    return Section(start=start, direction=direction, s=s, height=task.terrain.height(xy),
                   landable=landable_points(task, xy, resolution, dilation))


def landable_points(task: "Task", xy: np.ndarray, resolution: float,
                    dilation: Optional[float] = None) -> np.ndarray:
    """Whether the foot may land at each point (M, 2): the module's landing condition, slopes
    by differences `resolution` apart, gaps those on the task's way from start to goal. (M,)"""
    terrain = task.terrain
    clearance = task.formulation.clearance
    d = clearance.foot_radius if dilation is None else dilation
    surface = terrain.numeric("surface", xy)
    slope = _slope(terrain, xy, resolution)
    allowed = clearance.landing_flatness + terrain.landing_allowance(slope)
    flat = ((terrain.numeric("envelope", xy, d) - surface - slope * d <= allowed)
            & (surface - slope * d - terrain.numeric("floor", xy, d) <= allowed)
            & (slope <= task.robot.friction_coefficient * clearance.foothold_slope_share))
    outside_gaps = np.ones(len(xy), bool)
    start = np.asarray(task.initial.com[:2], float)
    goal = np.asarray(task.goal.com[:2], float)
    for band in terrain.gaps_along(start, goal):
        c = band.coordinate(xy)
        margin = clearance.gap_edge_margin
        inside = (c > band.start - margin) & (c < band.end + margin)
        for axis, (low, high) in band.limits:  # a band of finite extent covers only its range
            inside &= (xy[:, axis] >= low) & (xy[:, axis] <= high)
        outside_gaps &= ~inside
    return flat & outside_gaps


def _slope(terrain, xy: np.ndarray, step: float) -> np.ndarray:
    """|∇ surface| at points (M, 2) by central differences of the smooth surface."""
    ex, ey = np.array([step, 0.0]), np.array([0.0, step])
    gx = (terrain.numeric("surface", xy + ex) - terrain.numeric("surface", xy - ex)) / (2 * step)
    gy = (terrain.numeric("surface", xy + ey) - terrain.numeric("surface", xy - ey)) / (2 * step)
    return np.hypot(gx, gy)
