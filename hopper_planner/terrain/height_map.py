"""Height maps as grids: what a sensor delivers, a task file names, or a task exports — and the
one path from a grid to the terrain a plan uses (the planner node's and the task file's).

Layout: ``heights[iy, ix]`` is the height at x = origin[0] + ix * resolution,
y = origin[1] + iy * resolution; NaN marks an unknown cell.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from hopper_planner.errors import TaskError, TerrainError
from hopper_planner.terrain.base import GapDetection, Terrain
from hopper_planner.terrain.grid import GridOptions, GridTerrain, check_heights


_FLOAT32_SLACK = 1e-6  # relative: a few float32 roundings of a coordinate


@dataclass
class HeightGrid:
    """heights (rows, cols) [iy, ix] at x = origin[0] + ix * resolution, y = origin[1] + iy * resolution."""

    heights: np.ndarray
    resolution: float
    origin: tuple[float, float]

    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.heights.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)


def crop_grid(grid: HeightGrid, points_xy: np.ndarray, margin: float, quantum: float) -> HeightGrid:
    """The part of `grid` covering the points' (M, 2) bounding box plus margin, snapped outward
    to `quantum` so that nearby requests crop the same window."""
    lo = np.floor((points_xy.min(axis=0) - margin) / quantum) * quantum
    hi = np.ceil((points_xy.max(axis=0) + margin) / quantum) * quantum
    rows, cols = grid.heights.shape
    res = grid.resolution
    c0 = int(np.clip(np.floor((lo[0] - grid.origin[0]) / res), 0, cols - 1))
    c1 = int(np.clip(np.ceil((hi[0] - grid.origin[0]) / res), 0, cols - 1))
    r0 = int(np.clip(np.floor((lo[1] - grid.origin[1]) / res), 0, rows - 1))
    r1 = int(np.clip(np.ceil((hi[1] - grid.origin[1]) / res), 0, rows - 1))
    return HeightGrid(heights=grid.heights[r0:r1 + 1, c0:c1 + 1], resolution=res,
                      origin=(grid.origin[0] + c0 * res, grid.origin[1] + r0 * res))


def same_grid(a: HeightGrid, b: HeightGrid) -> bool:
    """Whether two maps are the same terrain: shape, resolution, origin and every height
    (unknown cells unknown in both)."""
    return (a.heights.shape == b.heights.shape and a.resolution == b.resolution
            and tuple(a.origin) == tuple(b.origin)
            and bool(np.array_equal(a.heights, b.heights, equal_nan=True)))


def terrain_change(old: HeightGrid, new: HeightGrid, points_xy: np.ndarray, margin: float,
                   quantum: float) -> float:
    """The largest height change (m) between two maps over the window a request with these
    points (M, 2) crops: inf when the windows differ in shape, resolution or origin, or a
    cell is known in one map and unknown in the other."""
    a = crop_grid(old, points_xy, margin, quantum)
    b = crop_grid(new, points_xy, margin, quantum)
    if (a.heights.shape != b.heights.shape or a.resolution != b.resolution
            or not np.allclose(a.origin, b.origin, rtol=0.0, atol=1e-9)):
        return float("inf")
    unknown_a, unknown_b = np.isnan(a.heights), np.isnan(b.heights)
    if np.any(unknown_a != unknown_b):
        return float("inf")
    known = ~unknown_a
    return float(np.max(np.abs(a.heights[known] - b.heights[known]), initial=0.0))


def require_on_map(grid: HeightGrid, points: dict[str, np.ndarray], margin: float) -> None:
    """Raise TaskError naming the point that lies off the map (or within margin of its edge)."""
    x0, x1, y0, y1 = grid.extent()
    # a PointCloud2 carries float32 coordinates: a point exactly on the documented margin must
    # not be refused for the rounding of the map's edges (float32 spacing at 100 m: 8e-6 m)
    slack = _FLOAT32_SLACK * max(1.0, abs(x0), abs(x1), abs(y0), abs(y1))
    for key, (x, y) in points.items():
        if not (x0 + margin - slack <= x <= x1 - margin + slack
                and y0 + margin - slack <= y <= y1 - margin + slack):
            raise TaskError(key, f"({x:.3f}, {y:.3f}) is off the height map, which covers "
                            f"x in [{x0:.3f}, {x1:.3f}], y in [{y0:.3f}, {y1:.3f}] (positions "
                            f"must stay {margin} m inside)")


def planning_terrain(grid: HeightGrid, start_xy: np.ndarray, goal_xy: np.ndarray,
                     options: GridOptions, map_margin: float, crop_margin: float,
                     crop_quantum: float, gap_detection: Optional[GapDetection] = None) -> Terrain:
    """The terrain for a plan from start to goal (each (2,)) on `grid`: both must be on the
    map; the map is cropped around them and smoothed (terrain/grid.py)."""
    require_on_map(grid, {"initial.com": start_xy, "goal.com": goal_xy}, map_margin)
    window = crop_grid(grid, np.stack([start_xy, goal_xy]), crop_margin, crop_quantum)
    return GridTerrain(window.heights, window.resolution, window.origin, options, gap_detection)


def sample_terrain(terrain: Terrain, resolution: float, x_range: tuple[float, float],
                   y_range: tuple[float, float]) -> HeightGrid:
    """A terrain's sharp heights on a regular grid covering the ranges (ends included)."""
    if not (np.isfinite(resolution) and resolution > 0.0):
        raise TerrainError(f"resolution must be positive, got {resolution}")
    xs = x_range[0] + resolution * np.arange(int(np.floor((x_range[1] - x_range[0]) / resolution + 1e-9)) + 1)
    ys = y_range[0] + resolution * np.arange(int(np.floor((y_range[1] - y_range[0]) / resolution + 1e-9)) + 1)
    gx, gy = np.meshgrid(xs, ys)
    heights = np.asarray(terrain.height(np.stack([gx, gy], axis=-1)), float)
    return HeightGrid(heights=heights, resolution=float(resolution),
                      origin=(float(xs[0]), float(ys[0])))


def load_height_map(spec: Any, base_dir: Optional[Path], key: str,
                    options: GridOptions) -> HeightGrid:
    """The grid a task file's ``terrain.height_map`` names: {file: heights.npy, resolution,
    origin: [x0, y0]}; a relative file is found from the task file's folder. Raises TaskError."""
    if not isinstance(spec, dict):
        raise TaskError(key, f"must be a mapping {{file, resolution, origin}}, got {spec!r}")
    unknown = set(spec) - {"file", "resolution", "origin"}
    missing = {"file", "resolution", "origin"} - set(spec)
    if unknown or missing:
        raise TaskError(key, f"keys must be file, resolution, origin (unknown: "
                        f"{sorted(unknown) or 'none'}, missing: {sorted(missing) or 'none'})")
    try:
        resolution = float(spec["resolution"])
        origin = tuple(float(v) for v in spec["origin"])
    except (TypeError, ValueError):
        raise TaskError(key, "resolution must be a number and origin [x0, y0]") from None
    if len(origin) != 2:
        raise TaskError(f"{key}.origin", f"must be [x0, y0], got {spec['origin']!r}")
    path = Path(str(spec["file"]))
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    try:
        heights = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise TaskError(f"{key}.file", f"no such file {str(path)!r}") from None
    except (OSError, ValueError) as error:
        raise TaskError(f"{key}.file", f"{path} is not a NumPy .npy array: {error}") from None
    if heights.dtype.kind not in "fiu":
        raise TaskError(f"{key}.file", f"{path} holds {heights.dtype}, not numbers")
    heights = heights.astype(float)
    try:
        check_heights(heights, resolution, origin, options)
    except TerrainError as error:
        raise TaskError(key, str(error)) from None
    return HeightGrid(heights=heights, resolution=resolution, origin=origin)  # type: ignore[arg-type]
