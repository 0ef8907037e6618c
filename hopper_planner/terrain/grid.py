"""Gridded height maps, the form a ROS height map arrives in.

Layout: ``heights[iy, ix]`` is the height at x = origin[0] + ix * resolution,
y = origin[1] + iy * resolution (square cells; rows along y). NaN marks unknown cells.

- sharp terrain: bilinear interpolation of the cells (unknown cells filled from the nearest
  known one), constant beyond the edges;
- surface: the cubic B-spline whose coefficients are the cell heights (a smoothing spline
  without ringing: each value is a convex combination of nearby heights, exact on flat ground);
- envelope(d): the same kind of spline with coefficients max-filtered over a disk of radius
  d + 2√2 resolution + 2 cells, which cannot dip below the sharp terrain dilated by d.
Large maps are cropped to a region of interest and block-reduced (mean for the surface, max for
the envelope) to at most ``max_cells`` spline coefficients, bounding memory and build time.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

import casadi as ca
import numpy as np
from scipy import ndimage

from hopper_planner.errors import TerrainError
from hopper_planner.schema import spec
from hopper_planner.terrain.base import GapBand, Terrain

_SPLINE_REACH = 2  # cells: a cubic B-spline value mixes coefficients up to 2 cells away


@dataclass(frozen=True)
class GridOptions:
    """Limits for gridded maps and their gap detection (``formulation.height_map``)."""

    max_cells: int = field(metadata=spec(gt=0))
    max_unknown_fraction: float = field(metadata=spec(ge=0.0, le=1.0))
    max_input_cells: int = field(metadata=spec(gt=0))
    gap_depth: float = field(metadata=spec(gt=0.0))
    gap_width_max: float = field(metadata=spec(gt=0.0))


def _fill_unknown(heights: np.ndarray) -> np.ndarray:
    """Replace NaN cells by their nearest known neighbour."""
    unknown = ~np.isfinite(heights)
    if not unknown.any():
        return heights
    index = ndimage.distance_transform_edt(unknown, return_distances=False, return_indices=True)
    return heights[tuple(index)]


def _disk(radius_cells: float) -> np.ndarray:
    r = int(np.ceil(radius_cells))
    yy, xx = np.mgrid[-r:r + 1, -r:r + 1]
    return (xx ** 2 + yy ** 2) <= radius_cells ** 2 + 1e-9


def _block_reduce(heights: np.ndarray, factor: int, how: str) -> np.ndarray:
    rows = -(-heights.shape[0] // factor) * factor
    cols = -(-heights.shape[1] // factor) * factor
    padded = np.pad(heights, ((0, rows - heights.shape[0]), (0, cols - heights.shape[1])),
                    mode="edge")
    blocks = padded.reshape(rows // factor, factor, cols // factor, factor)
    return blocks.max(axis=(1, 3)) if how == "max" else blocks.mean(axis=(1, 3))


def check_heights(heights: np.ndarray, resolution: float, origin: tuple[float, float],
                  options: GridOptions) -> float:
    """Raise TerrainError if a grid cannot be a terrain; returns its unknown fraction."""
    if heights.ndim != 2 or heights.shape[0] < 4 or heights.shape[1] < 4:
        raise TerrainError(f"height map must be a 2-D grid of at least 4 x 4 cells, "
                           f"got shape {heights.shape}")
    if heights.size > options.max_input_cells:
        raise TerrainError(f"height map has {heights.size} cells, more than the limit of "
                           f"{options.max_input_cells} (formulation.height_map.max_input_cells)")
    if not (np.isfinite(resolution) and resolution > 0.0):
        raise TerrainError(f"height map resolution must be positive, got {resolution}")
    if not np.all(np.isfinite(origin)):
        raise TerrainError("height map origin must be finite")
    known = np.isfinite(heights)
    if not known.any():
        raise TerrainError("height map has no known cell (all NaN)")
    unknown_fraction = 1.0 - known.mean()
    if unknown_fraction > options.max_unknown_fraction:
        raise TerrainError(f"height map is {100 * unknown_fraction:.0f}% unknown, more than "
                           f"{100 * options.max_unknown_fraction:.0f}% allowed")
    return float(unknown_fraction)


class GridTerrain(Terrain):
    """A terrain from a regular grid of heights."""

    def __init__(self, heights: np.ndarray, resolution: float, origin: tuple[float, float],
                 options: GridOptions):
        heights = np.asarray(heights, dtype=float)
        unknown_fraction = check_heights(heights, resolution, origin, options)
        self.raw = heights
        self.filled = _fill_unknown(heights)
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.options = options
        self.unknown_fraction = float(unknown_fraction)
        self._splines: dict[Any, ca.Function] = {}

    @property
    def shape(self) -> tuple[int, int]:
        return self.filled.shape  # type: ignore[return-value]

    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)

    def valid_extent(self) -> tuple[float, float, float, float]:
        """Where the splines are valid: the extent shrunk by the spline's reach."""
        x0, x1, y0, y1 = self.extent()
        m = (_SPLINE_REACH + 1) * self.resolution * self._factor()
        return (x0 + m, x1 - m, y0 + m, y1 - m)

    def _factor(self) -> int:
        return max(1, int(np.ceil(np.sqrt(self.filled.size / self.options.max_cells))))

    def is_flat(self) -> bool:
        return bool(np.ptp(self.filled) == 0.0)

    def gaps_along(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> list[GapBand]:
        """Gaps on the straight line from start to goal: runs of the terrain lying more than
        ``gap_depth`` below the high ground on *both* sides within ``gap_width_max``."""
        start, goal = np.asarray(start_xy, float), np.asarray(goal_xy, float)
        length = float(np.linalg.norm(goal - start))
        step = self.resolution / 2.0
        if length < step:
            return []
        u = (goal - start) / length
        window = int(np.ceil(self.options.gap_width_max / step))
        s = np.arange(-window * step, length + (window + 1) * step, step)
        h = self.height(start[None, :] + s[:, None] * u[None, :])
        padded = np.pad(h, window, mode="edge")
        views = np.lib.stride_tricks.sliding_window_view(padded, window + 1)
        behind = views[:h.size].max(axis=1)            # max over [i - window, i]
        ahead = views[window:window + h.size].max(axis=1)  # max over [i, i + window]
        deep = h < np.minimum(behind, ahead) - self.options.gap_depth
        bands, i = [], 0
        offset = float(u @ start)
        while i < deep.size:
            if not deep[i]:
                i += 1
                continue
            j = i
            while j + 1 < deep.size and deep[j + 1]:
                j += 1
            # the edges lie between the last high and the first deep sample; the samples
            # beyond start and goal only tell the ground there, a gap must be between them
            if 0.0 < (s[i] + s[j]) / 2.0 < length:
                bands.append(GapBand((float(u[0]), float(u[1])), offset + s[i] - step,
                                     offset + s[j] + step))
            i = j + 1
        return bands

    def height(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        rows, cols = self.shape
        fx = np.clip((xy[..., 0] - self.origin[0]) / self.resolution, 0.0, cols - 1.0)
        fy = np.clip((xy[..., 1] - self.origin[1]) / self.resolution, 0.0, rows - 1.0)
        return ndimage.map_coordinates(self.filled, [fy.ravel(), fx.ravel()], order=1,
                                       mode="nearest").reshape(fx.shape)

    def _spline(self, dilation: Optional[float]) -> ca.Function:
        """Cached B-spline of the surface (dilation None) or of an envelope."""
        if dilation in self._splines:
            return self._splines[dilation]
        factor = self._factor()
        if dilation is None:
            coeffs = _block_reduce(self.filled, factor, "mean")
        else:
            coarse = _block_reduce(self.filled, factor, "max")
            res = self.resolution * factor
            radius = dilation / res + 2.0 * np.sqrt(2.0) + _SPLINE_REACH
            coeffs = ndimage.maximum_filter(coarse, footprint=_disk(radius), mode="nearest")
        res = self.resolution * factor
        rows, cols = coeffs.shape
        xs = self.origin[0] + np.arange(cols) * res
        ys = self.origin[1] + np.arange(rows) * res
        # Values of the coefficient spline at the nodes, so that the interpolating spline is
        # that same smoothing spline (CasADi's interpolant is callable from SX graphs).
        w = np.array([1.0, 4.0, 1.0]) / 6.0
        values = ndimage.convolve1d(ndimage.convolve1d(coeffs, w, axis=0, mode="nearest"),
                                    w, axis=1, mode="nearest")
        fun = ca.interpolant(f"grid_{'surface' if dilation is None else 'envelope'}", "bspline",
                             [xs, ys], values.T.ravel(order="F"))
        self._splines[dilation] = fun
        return fun

    def surface(self, xy: Any) -> Any:
        return self._call(self._spline(None), xy)

    def envelope(self, xy: Any, dilation: float) -> Any:
        return self._call(self._spline(float(dilation)), xy)

    @staticmethod
    def _call(fun: ca.Function, xy: Any) -> Any:
        """One mapped spline call for all points: numpy (..., 2) or CasADi (2, M)."""
        if isinstance(xy, np.ndarray):
            flat = xy.reshape(-1, 2)
            return np.asarray(fun.map(flat.shape[0])(flat.T)).reshape(xy.shape[:-1])
        return fun.map(xy.shape[1])(xy)
