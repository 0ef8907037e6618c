"""Analytic terrain: flat ground plus ridges, gaps, blocks and slopes, each a cross-section along
one axis, optionally limited in x and in y.

Heights add: h(x, y) = ground_height + Σ features. A feature with ``axis: y`` varies along y
(its cross-section is a function of s = y) and extends along x — everywhere, or only over
``x: [a, b]`` (and ``y: [c, d]`` clips it along its own axis too), so a block limited in both
axes is a box, a slope limited in x a ramp of finite width (TOWR's "chimney").
- ridge: a triangle of height ``height`` and base ``span`` about ``center`` (Case 1);
- gap: the ground drops by ``depth`` for start < s < end, vertical walls (Case 2);
- block: the ground rises by ``height`` for start <= s <= end, vertical walls (a step);
- slope: the ground rises linearly by ``height`` (negative: falls) from start to end and stays
  there beyond end (a ramp onto a plateau; two slopes make a hill).

Smooth faces (:mod:`.shapes`): each feature is magnitude x cross-section x limit factors.
Vertical walls become walls of slope ``wall_slope`` — outside a rising feature, inside a
sinking one. The envelope dilated by d is an upper bound of the sharp terrain's maximum over
a disk of radius d, feature by feature (the maximum of a sum is at most the sum of maxima):
a rising feature's shape is widened by d and smoothed from above; a sinking feature's is
narrowed by d, smoothed from below and kept >= 0 (a gap may only get shallower). Rising
features whose sharp footprints neither overlap nor touch are never both under one point, so
groups of overlapping ones combine by a smooth maximum instead of the sum, and groups standing
inside a gap combine with its drop (``FeatureTerrain._envelope_terms``): summed, three 1 m
stepping stones 0.3 m apart in a 1 m pit gave an envelope of 1-3 m over the pit and the stones
for the body's 0.35-0.5 m dilation, which no stance could clear; now it stays within
``height_tolerance`` of the ground there. The floor is
the mirror image — a lower bound of the sharp terrain's minimum over the disk (rising features
shrunk, sinking ones grown) — used to keep footholds off crests and edges. d may be a CasADi
expression (the clearance dilation grows with the motion between knots).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal, Optional, Union

import casadi as ca
import numpy as np

from hopper_planner.errors import TaskError
from hopper_planner.schema import Vector, spec
from hopper_planner import backend as B
from hopper_planner.terrain import shapes, smooth
from hopper_planner.terrain.base import GapDetection, Terrain

Axis = Literal["x", "y"]
_AXIS_INDEX = {"x": 0, "y": 1}


Interval = tuple[float, float]


def _footprint(f: "Feature") -> tuple[Interval, Interval]:
    """The (x, y) ranges outside which the sharp feature is zero: its cross-section's support
    along its axis (a slope that rises stays up beyond its end), clipped by its limits."""
    if isinstance(f, Ridge):
        along = (f.center - f.span / 2.0, f.center + f.span / 2.0)
    elif isinstance(f, Slope):
        along = (f.start, np.inf)
    else:
        along = (f.start, f.end)
    ranges = [(-np.inf, np.inf), (-np.inf, np.inf)]
    ranges[_AXIS_INDEX[f.axis]] = along
    for axis, (low, high) in f.limits():
        ranges[axis] = (max(ranges[axis][0], low), min(ranges[axis][1], high))
    return ranges[0], ranges[1]


def _meet(a: tuple[Interval, Interval], b: tuple[Interval, Interval]) -> bool:
    """Whether two footprints overlap or touch (closed ranges)."""
    return all(max(ra[0], rb[0]) <= min(ra[1], rb[1]) for ra, rb in zip(a, b))


def _inside(a: tuple[Interval, Interval], b: tuple[Interval, Interval]) -> bool:
    """Whether footprint a lies strictly inside footprint b (a sinking feature's sharp drop is
    open: at its edges the ground has not dropped yet)."""
    return all(rb[0] < ra[0] and ra[1] < rb[1] for ra, rb in zip(a, b))


def rising_groups(features: list["Feature"]) -> list[list["Feature"]]:
    """The rising features in groups whose footprints overlap or touch, transitively: features
    of different groups are never both non-zero at one point."""
    rising = [f for f in features if f.rises]
    prints = [_footprint(f) for f in rising]
    group = list(range(len(rising)))  # union-find over the pairs that meet

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(len(rising)):
        for j in range(i):
            if _meet(prints[i], prints[j]):
                group[root(i)] = root(j)
    out: dict[int, list] = {}
    for i, f in enumerate(rising):
        out.setdefault(root(i), []).append(f)
    return list(out.values())


def _smooth_max(a: Any, b: Any, width: float) -> Any:
    """b + hinge_upper(a - b): at least max(a, b), at most width ln 2 above (terrain/smooth)."""
    return b + smooth.hinge_upper(a - b, width)


def _check_range(value: Optional[Vector], key: str) -> None:
    if value is not None and not value[1] > value[0]:
        raise TaskError(key, f"must be [low, high] with high > low, got {list(value)}")


@dataclass(frozen=True)
class _Limited:
    """Optional extent limits shared by every feature."""

    def check_limits(self, key: str) -> None:
        _check_range(self.x, f"{key}.x")
        _check_range(self.y, f"{key}.y")

    def limits(self) -> list[tuple[int, tuple[float, float]]]:
        return [(i, r) for i, r in ((0, self.x), (1, self.y)) if r is not None]


@dataclass(frozen=True)
class Ridge(_Limited):
    type: Literal["ridge"]
    axis: Axis
    center: float
    span: float = field(metadata=spec(gt=0.0))
    height: float = field(metadata=spec(gt=0.0))
    x: Optional[Vector] = field(default=None, metadata=spec(length=2))
    y: Optional[Vector] = field(default=None, metadata=spec(length=2))

    def check(self, key: str) -> None:
        self.check_limits(key)

    magnitude = property(lambda self: self.height)
    rises = True

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return np.maximum(0.0, 1.0 - np.abs(s - self.center) / (self.span / 2.0))

    def central(self, s: Any, tol: float, wall_slope: float) -> Any:
        half = self.span / 2.0
        return shapes.trapezoid(s, self.center, self.center, half, half, self.height, tol,
                                "central")

    def grown(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        """The triangle widened by d: a trapezoid with a top 2d wide."""
        half = self.span / 2.0
        return shapes.trapezoid(s, self.center - d, self.center + d, half, half,
                                self.height, tol, "upper")

    def shrunk(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        """The triangle eroded by d: same slopes, apex lowered by d / half, kept >= 0; zero once
        d reaches the half span (the disk then always covers ground beside the ridge)."""
        half, c = self.span / 2.0, self.center
        e = B.minimum(d, half)  # beyond half the hinges would cross and make a V
        shape = shapes.hinges(s, [c - half + e, c, c + half - e],
                              [1.0 / half, -2.0 / half, 1.0 / half], self.height, tol, "lower")
        return shapes.clamp_low(shape, self.height, tol, "lower")


@dataclass(frozen=True)
class Gap(_Limited):
    type: Literal["gap"]
    axis: Axis
    start: float
    end: float
    depth: float = field(metadata=spec(gt=0.0))
    x: Optional[Vector] = field(default=None, metadata=spec(length=2))
    y: Optional[Vector] = field(default=None, metadata=spec(length=2))

    def check(self, key: str) -> None:
        if not self.end > self.start:
            raise TaskError(f"{key}.end", f"must be greater than start ({self.start})")
        self.check_limits(key)

    magnitude = property(lambda self: self.depth)
    rises = False

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return ((s > self.start) & (s < self.end)).astype(float)

    def central(self, s: Any, tol: float, wall_slope: float) -> Any:
        return shapes.central_interval(s, self.start, self.end, self.depth / wall_slope, True,
                                       self.depth, tol)

    def grown(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        return shapes.grown_interval(s, self.start, self.end, d, self.depth / wall_slope,
                                     self.depth, tol)

    def shrunk(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        return shapes.shrunk_interval(s, self.start, self.end, d, self.depth / wall_slope,
                                      self.depth, tol)


@dataclass(frozen=True)
class Block(_Limited):
    type: Literal["block"]
    axis: Axis
    start: float
    end: float
    height: float = field(metadata=spec(gt=0.0))
    x: Optional[Vector] = field(default=None, metadata=spec(length=2))
    y: Optional[Vector] = field(default=None, metadata=spec(length=2))

    def check(self, key: str) -> None:
        if not self.end > self.start:
            raise TaskError(f"{key}.end", f"must be greater than start ({self.start})")
        self.check_limits(key)

    magnitude = property(lambda self: self.height)
    rises = True

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return shapes.sharp_trapezoid(s, self.start, self.end)

    def central(self, s: Any, tol: float, wall_slope: float) -> Any:
        return shapes.central_interval(s, self.start, self.end, self.height / wall_slope, False,
                                       self.height, tol)

    def grown(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        return shapes.grown_interval(s, self.start, self.end, d, self.height / wall_slope,
                                     self.height, tol)

    def shrunk(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        return shapes.shrunk_interval(s, self.start, self.end, d, self.height / wall_slope,
                                      self.height, tol)


@dataclass(frozen=True)
class Slope(_Limited):
    type: Literal["slope"]
    axis: Axis
    start: float
    end: float
    height: float  # the rise from start to end; negative for a descent
    x: Optional[Vector] = field(default=None, metadata=spec(length=2))
    y: Optional[Vector] = field(default=None, metadata=spec(length=2))

    def check(self, key: str) -> None:
        if not self.end > self.start:
            raise TaskError(f"{key}.end", f"must be greater than start ({self.start})")
        if self.height == 0.0:
            raise TaskError(f"{key}.height", "must not be zero (a flat slope is no feature)")
        self.check_limits(key)

    magnitude = property(lambda self: abs(self.height))
    rises = property(lambda self: self.height > 0.0)

    def sharp(self, s: np.ndarray) -> np.ndarray:
        return np.clip((s - self.start) / (self.end - self.start), 0.0, 1.0)

    def central(self, s: Any, tol: float, wall_slope: float) -> Any:
        return shapes.ramp(s, self.start, self.end - self.start, self.magnitude, tol, "central")

    def grown(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        """The maximum over ±d of the 0-to-1 ramp: the ramp shifted back by d."""
        return shapes.ramp(s, self.start - d, self.end - self.start, self.magnitude, tol,
                           "upper")

    def shrunk(self, s: Any, d: Any, tol: float, wall_slope: float) -> Any:
        """The minimum over ±d: the ramp shifted forward by d."""
        return shapes.ramp(s, self.start + d, self.end - self.start, self.magnitude, tol,
                           "lower")


Feature = Union[Ridge, Gap, Block, Slope]
FEATURE_TYPES: dict[str, type] = {"ridge": Ridge, "gap": Gap, "block": Block, "slope": Slope}


@dataclass(frozen=True)
class TerrainSpec:
    """The ``terrain`` section of a task file."""

    ground_height: float = 0.0
    features: list[dict] = field(default_factory=list)
    height_map: Optional[dict] = None  # a gridded map instead (terrain/height_map.py)


@dataclass(frozen=True)
class SmoothingOptions:
    """How sharp features are smoothed (``formulation.terrain_smoothing``)."""

    height_tolerance: float = field(metadata=spec(gt=0.0))
    wall_slope: float = field(metadata=spec(gt=0.0))
    floor_wall_slope: float = field(metadata=spec(gt=0.0))
    floor_max_wall_run: float = field(metadata=spec(gt=0.0))


def _coordinate(xy: Any, axis: int) -> Any:
    """The `axis` coordinate of points: numpy (..., 2) -> (...), CasADi (2, M) -> (1, M)."""
    return xy[..., axis] if isinstance(xy, np.ndarray) else xy[axis, :]


class FeatureTerrain(Terrain):
    """Flat ground at ``ground_height`` plus analytic features."""

    def __init__(self, ground_height: float, features: list[Feature],
                 smoothing: SmoothingOptions, gap_detection: Optional[GapDetection] = None):
        self.gap_detection = gap_detection
        self.ground_height = float(ground_height)
        self.features = list(features)
        self.smoothing = smoothing

    def _feature(self, f: Feature, xy: Any, d: Any, kind: str) -> Any:
        """The feature's normalised value (its cross-section times its extent factors):
        ``surface`` central; otherwise grown by d (an upper bound of its maximum over a disk)
        or shrunk by d (a lower bound of its minimum) — ``envelope`` grows rising features
        and shrinks sinking ones, ``floor`` the other way round."""
        tol = self.smoothing.height_tolerance
        # walls are gentle (steep ones made IPOPT struggle), except in the floor (a foothold
        # test, a few points): there a sinking feature's walls are steep — a gentle wall outside
        # a deep gap would forbid footholds far from its edge (3 m / 5 = 0.6 m) — and a rising
        # feature's run at most floor_max_wall_run, so a tall narrow block keeps a landable top
        wall = self.smoothing.wall_slope
        if kind == "floor":
            wall = (max(wall, f.magnitude / self.smoothing.floor_max_wall_run) if f.rises
                    else self.smoothing.floor_wall_slope)
        s = _coordinate(xy, _AXIS_INDEX[f.axis])
        run = f.magnitude / wall
        if kind == "surface":
            value = f.central(s, tol, wall)
            for axis, (low, high) in f.limits():
                value = value * shapes.central_interval(_coordinate(xy, axis), low, high, run,
                                                        not f.rises, f.magnitude, tol)
            return value
        grow = (kind == "envelope") == f.rises
        value = f.grown(s, d, tol, wall) if grow else f.shrunk(s, d, tol, wall)
        for axis, (low, high) in f.limits():
            c = _coordinate(xy, axis)
            value = value * (shapes.grown_interval(c, low, high, d, run, f.magnitude, tol) if grow
                             else shapes.shrunk_interval(c, low, high, d, run, f.magnitude, tol))
        return value

    def _sum(self, xy: Any, d: Any, kind: str) -> Any:
        """The ground plus every feature's face; the envelope by :meth:`_envelope_terms`."""
        if isinstance(xy, np.ndarray):
            total: Any = np.full(xy.shape[:-1], self.ground_height)
        else:  # one row of M values for a (2, M) matrix of points
            total = ca.DM.ones(1, xy.shape[1]) * self.ground_height
        if kind == "envelope":
            return total + self._envelope_terms(xy, d)
        for f in self.features:
            value = self._feature(f, xy, d, kind) * f.magnitude
            total = total + (value if f.rises else -value)
        return total

    def _envelope_terms(self, xy: Any, d: Any) -> Any:
        """An upper bound of the features' sharp sum over the disk, term by term (the maximum
        of a sum is at most the sum of maxima), with two tighter terms:
        - rising groups (:func:`rising_groups`) never stand under one point together: their
          sums combine by a smooth maximum;
        - groups standing strictly inside a gap g (stepping stones in a pit) are only ever
          there together with g's whole drop: with them, g's term is
          max(-depth S_g, F - depth), S_g its narrowed factor, F their maximum.
        Each smooth maximum is at most width ln 2 above the maximum; width is chosen so that
        all of them together are at most height_tolerance / 2 above the bound."""
        groups = rising_groups(self.features)
        sinking = [f for f in self.features if not f.rises]
        nested: dict[int, list[list[Feature]]] = {id(g): [] for g in sinking}
        free = []
        for group in groups:
            prints = [_footprint(f) for f in group]
            # only a gap drops by its whole depth everywhere on its footprint (a descending
            # slope drops by less before its end: a stone there stands higher than F - depth)
            host = next((g for g in sinking if isinstance(g, Gap)
                         and all(_inside(p, _footprint(g)) for p in prints)), None)
            (nested[id(host)] if host is not None else free).append(group)
        maxima = max(len(free) - 1, 0) + sum(len(v) for v in nested.values())
        width = self.smoothing.height_tolerance / (2.0 * math.log(2.0) * max(maxima, 1))

        def largest(gs: list[list[Feature]]) -> Any:
            sums = [sum(self._feature(f, xy, d, "envelope") * f.magnitude for f in g) for g in gs]
            top = sums[0]
            for value in sums[1:]:
                top = _smooth_max(top, value, width)
            return top

        total: Any = 0.0
        if free:
            total = total + largest(free)
        for g in sinking:
            drop = -self._feature(g, xy, d, "envelope") * g.magnitude
            if nested[id(g)]:
                drop = _smooth_max(drop, largest(nested[id(g)]) - g.magnitude, width)
            total = total + drop
        return total

    def height(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        total = np.full(xy.shape[:-1], self.ground_height)
        for f in self.features:
            value = f.sharp(xy[..., _AXIS_INDEX[f.axis]])
            for axis, (low, high) in f.limits():
                value = value * shapes.sharp_trapezoid(xy[..., axis], low, high)
            total = total + (value * f.magnitude if f.rises else -value * f.magnitude)
        return total

    def surface(self, xy: Any) -> Any:
        return self._sum(xy, 0.0, "surface")

    def envelope(self, xy: Any, dilation: Any) -> Any:
        return self._sum(xy, dilation, "envelope")

    def floor(self, xy: Any, dilation: Any) -> Any:
        return self._sum(xy, dilation, "floor")

    def is_flat(self) -> bool:
        return not self.features

    def batched_faces(self) -> bool:
        # features evaluated per sample in one mapped call (formulation/terrain_faces.py):
        # written inline they made the NLP's Hessian 1.0 M instructions on three stairs (0.36 M
        # on flat ground) and its build 3.5 s
        return bool(self.features)

    def structure_key(self) -> tuple:
        # batched faces enter the compiled NLP as data: any features share one (the gaps a
        # task's flights cross are in the planner's key); flat ground is written inline
        return ("features",) if self.features else ("flat", self.ground_height)


def feature_from_dict(data: Any, key: str) -> Feature:
    """Parse one entry of ``terrain.features`` (dispatching on its ``type``)."""
    from hopper_planner.schema import parse

    if not isinstance(data, dict):
        raise TaskError(key, f"expected a mapping, got {data!r}")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in FEATURE_TYPES:
        raise TaskError(f"{key}.type", f"must be one of {', '.join(FEATURE_TYPES)}; got {kind!r}")
    return parse(FEATURE_TYPES[kind], data, key)


def feature_terrain(spec_: TerrainSpec, smoothing: SmoothingOptions,
                    gap_detection: Optional[GapDetection], key: str) -> FeatureTerrain:
    """Build the analytic terrain of a task's ``terrain`` section."""
    features = [feature_from_dict(f, f"{key}.features[{i}]") for i, f in enumerate(spec_.features)]
    return FeatureTerrain(spec_.ground_height, features, smoothing, gap_detection)
