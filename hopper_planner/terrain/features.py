"""Analytic terrain: flat ground plus ridges, gaps and blocks, each extruded along one axis.

Heights add: h(x, y) = ground_height + Σ feature profiles. A feature with ``axis: y`` varies
along y (its cross-section is a function of y) and is extruded infinitely along x.
- ridge: a triangular extrusion of height ``height`` and base width ``span`` about ``center``
  (Case 1 of the paper: height half the nominal height, span 0.2 m);
- gap: the ground drops by ``depth`` for start < s < end, with vertical walls (Case 2);
- block: the ground rises by ``height`` for start <= s <= end, with vertical walls (a step).
Vertical walls cannot be smooth; the smooth faces replace them by walls of slope ``wall_slope``
placed so that the envelope stays above the sharp terrain (inside a gap, outside a block).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Optional, Union

import casadi as ca
import numpy as np

from hopper_planner.errors import TaskError
from hopper_planner.schema import spec
from hopper_planner.terrain.base import GapBand, Terrain
from hopper_planner.terrain.profile import Mode, Profile

Axis = Literal["x", "y"]
_AXIS_INDEX = {"x": 0, "y": 1}


@dataclass(frozen=True)
class Ridge:
    type: Literal["ridge"]
    axis: Axis
    center: float
    span: float = field(metadata=spec(gt=0.0))
    height: float = field(metadata=spec(gt=0.0))

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return self.height * np.maximum(0.0, 1.0 - np.abs(s - self.center) / (self.span / 2.0))

    def profile(self, dilation: float, wall_slope: float) -> Optional[Profile]:
        half = self.span / 2.0
        c, d = self.center, dilation
        if d <= 0.0:
            return Profile(np.array([c - half, c, c + half]), np.array([0.0, self.height, 0.0]))
        return Profile(np.array([c - half - d, c - d, c + d, c + half + d]),
                       np.array([0.0, self.height, self.height, 0.0]))


@dataclass(frozen=True)
class Gap:
    type: Literal["gap"]
    axis: Axis
    start: float
    end: float
    depth: float = field(metadata=spec(gt=0.0))

    def check(self, key: str) -> None:
        if not self.end > self.start:
            raise TaskError(f"{key}.end", f"must be greater than start ({self.start})")

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return np.where((s > self.start) & (s < self.end), -self.depth, 0.0)

    def profile(self, dilation: float, wall_slope: float) -> Optional[Profile]:
        a, b = self.start + dilation, self.end - dilation  # dilation narrows a gap
        if b - a <= 0.0:
            return None
        run = self.depth / wall_slope
        if b - a > 2.0 * run:
            return Profile(np.array([a, a + run, b - run, b]),
                           np.array([0.0, -self.depth, -self.depth, 0.0]))
        mid = (a + b) / 2.0
        return Profile(np.array([a, mid, b]), np.array([0.0, -wall_slope * (b - a) / 2.0, 0.0]))


@dataclass(frozen=True)
class Block:
    type: Literal["block"]
    axis: Axis
    start: float
    end: float
    height: float = field(metadata=spec(gt=0.0))

    def check(self, key: str) -> None:
        if not self.end > self.start:
            raise TaskError(f"{key}.end", f"must be greater than start ({self.start})")

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return np.where((s >= self.start) & (s <= self.end), self.height, 0.0)

    def profile(self, dilation: float, wall_slope: float) -> Optional[Profile]:
        a, b = self.start - dilation, self.end + dilation  # dilation widens a block
        run = self.height / wall_slope
        return Profile(np.array([a - run, a, b, b + run]),
                       np.array([0.0, self.height, self.height, 0.0]))


Feature = Union[Ridge, Gap, Block]
FEATURE_TYPES: dict[str, type] = {"ridge": Ridge, "gap": Gap, "block": Block}


@dataclass(frozen=True)
class TerrainSpec:
    """The ``terrain`` section of a task file."""

    ground_height: float
    features: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class SmoothingOptions:
    """How sharp features are smoothed (``formulation.terrain_smoothing``)."""

    height_tolerance: float = field(metadata=spec(gt=0.0))
    wall_slope: float = field(metadata=spec(gt=0.0))


class FeatureTerrain(Terrain):
    """Flat ground at ``ground_height`` plus analytic features."""

    def __init__(self, ground_height: float, features: list[Feature],
                 smoothing: SmoothingOptions):
        self.ground_height = float(ground_height)
        self.features = list(features)
        self.smoothing = smoothing

    def _sum(self, xy: Any, dilation: float, mode: Mode) -> Any:
        if isinstance(xy, np.ndarray):
            total: Any = np.full(xy.shape[:-1], self.ground_height)
        else:  # one row of M values for a (2, M) matrix of points
            total = ca.DM.ones(1, xy.shape[1]) * self.ground_height
        for feature in self.features:
            profile = feature.profile(dilation, self.smoothing.wall_slope)
            if profile is None:
                continue
            i = _AXIS_INDEX[feature.axis]
            s = xy[..., i] if isinstance(xy, np.ndarray) else xy[i, :]  # numpy (..., 2) | SX (2, M)
            total = total + profile.smooth(s, self.smoothing.height_tolerance, mode)
        return total

    def height(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        total = np.full(xy.shape[:-1], self.ground_height)
        for feature in self.features:
            total = total + feature.sharp(xy[..., _AXIS_INDEX[feature.axis]])
        return total

    def surface(self, xy: Any) -> Any:
        return self._sum(xy, 0.0, "central")

    def envelope(self, xy: Any, dilation: float) -> Any:
        return self._sum(xy, dilation, "upper")

    def is_flat(self) -> bool:
        return not self.features

    def gaps(self) -> list[GapBand]:
        out = []
        for feature in self.features:
            if isinstance(feature, Gap):
                direction = (1.0, 0.0) if feature.axis == "x" else (0.0, 1.0)
                out.append(GapBand(direction, feature.start, feature.end))
        return out


def feature_from_dict(data: Any, key: str) -> Feature:
    """Parse one entry of ``terrain.features`` (dispatching on its ``type``)."""
    from hopper_planner.schema import parse

    if not isinstance(data, dict):
        raise TaskError(key, f"expected a mapping, got {data!r}")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in FEATURE_TYPES:
        raise TaskError(f"{key}.type", f"must be one of {', '.join(FEATURE_TYPES)}; got {kind!r}")
    return parse(FEATURE_TYPES[kind], data, key)


def feature_terrain(spec_: TerrainSpec, smoothing: SmoothingOptions, key: str) -> FeatureTerrain:
    """Build the analytic terrain of a task's ``terrain`` section."""
    features = [feature_from_dict(f, f"{key}.features[{i}]") for i, f in enumerate(spec_.features)]
    return FeatureTerrain(spec_.ground_height, features, smoothing)
