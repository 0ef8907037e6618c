"""Gridded height maps, the form a ROS height map arrives in.

Layout: ``heights[iy, ix]`` is the height at x = origin[0] + ix * resolution,
y = origin[1] + iy * resolution (square cells; rows along y). NaN marks unknown cells.

- sharp terrain: bilinear interpolation of the cells (unknown cells filled from the nearest
  known one), constant beyond the edges;
- surface: the cubic B-spline whose coefficients are the map at the spline lattice's nodes
  (terrain/grid_envelope.py: finer than a coarse map, block means of a large one) — a smoothing
  spline without ringing, exact on flat ground and planes. On a noisy map (its noise estimated
  from the map itself, :meth:`GridTerrain.noise_level`) the heights first pass a median
  filter of 2 ``surface_smoothing`` + 1 cells: the foot lands on the ground, not on the noise,
  and steps stay where they are;
- envelope(d) / floor(d): tensor B-splines over (x, y, d) — cubic in x and y, quadratic in the
  dilation d — never below (above) the map's highest (lowest) height within d, for any d up
  to ``max_dilation``, by construction (terrain/grid_envelope.py). d may be a CasADi
  expression: the clearance dilation grows with the motion between knots;
- landing: a foothold's ground may leave the tangent plane by the envelope's reach beyond d
  times the slope (a slope is a foothold) plus ``noise_allowance`` noise deviations
  (:meth:`GridTerrain.landing_allowance`).
In the NLP the faces are evaluated in batches (formulation/terrain_faces.py, numpy splines of
terrain/bspline.py); the CasADi ``bspline`` functions here serve symbolic callers. A map of one
height is flat: its faces are that constant, with no spline at all.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any, Optional

import casadi as ca
import numpy as np
from scipy import ndimage

from hopper_planner.errors import TerrainError
from hopper_planner.schema import spec
from hopper_planner.terrain.base import GapDetection, Terrain
from hopper_planner.terrain.bspline import TensorSpline
from hopper_planner.terrain.grid_envelope import (SplineLattice, envelope_levels, spline_lattice,
                                                  surface_coefficients)

MESSAGE_OVERHEAD = 65536  # bytes of a PointCloud2 beyond its points (header, fields), generous


@dataclass(frozen=True)
class GridOptions:
    """Limits and envelope resolution of gridded maps (``formulation.height_map``)."""

    max_cells: int = field(metadata=spec(gt=0))
    max_unknown_fraction: float = field(metadata=spec(ge=0.0, le=1.0))
    max_input_cells: int = field(metadata=spec(gt=0))
    max_point_step: int = field(metadata=spec(gt=0))

    @property
    def max_input_bytes(self) -> int:
        """The largest height-map message accepted: max_input_cells points of max_point_step
        bytes, plus room for the header and field descriptions."""
        return self.max_input_cells * self.max_point_step + MESSAGE_OVERHEAD
    max_dilation: float = field(metadata=spec(gt=0.0))
    dilation_levels: int = field(metadata=spec(ge=2))
    dilation_step: float = field(metadata=spec(gt=0.0))
    spline_spacing: float = field(metadata=spec(gt=0.0))
    noise_threshold: float = field(metadata=spec(ge=0.0))
    noise_allowance: float = field(metadata=spec(ge=0.0))
    surface_smoothing: int = field(metadata=spec(ge=0))


def _fill_unknown(heights: np.ndarray) -> np.ndarray:
    """Replace NaN cells by their nearest known neighbour."""
    unknown = ~np.isfinite(heights)
    if not unknown.any():
        return heights
    index = ndimage.distance_transform_edt(unknown, return_distances=False, return_indices=True)
    return heights[tuple(index)]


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
                 options: GridOptions, gap_detection: Optional[GapDetection] = None):
        heights = np.asarray(heights, dtype=float)
        self.gap_detection = gap_detection
        unknown_fraction = check_heights(heights, resolution, origin, options)
        self.raw = heights
        self.filled = _fill_unknown(heights)
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.options = options
        self.unknown_fraction = float(unknown_fraction)
        self._flat = bool(np.ptp(self.filled) == 0.0)  # asked at every face evaluation
        self._functions: dict[str, Any] = {}  # CasADi functions and TensorSplines, built once
        # one maker at a time: planner_node prepares a new map's splines in a thread while a
        # goal's plan may ask for them (the second waits instead of making them again)
        self._making = threading.RLock()

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        del state["_making"]  # a lock does not pickle (a disk-cache job carries the terrain)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._making = threading.RLock()

    def prepare(self) -> None:
        """Make the surface, envelope and floor splines a plan evaluates."""
        if not self.is_flat():
            for kind in ("surface", "envelope", "floor"):
                self.tensor_spline(kind)

    @property
    def shape(self) -> tuple[int, int]:
        return self.filled.shape  # type: ignore[return-value]

    # -- geometry -------------------------------------------------------------------------------
    def extent(self) -> tuple[float, float, float, float]:
        rows, cols = self.shape
        x0, y0 = self.origin
        return (x0, x0 + (cols - 1) * self.resolution, y0, y0 + (rows - 1) * self.resolution)

    def lattice(self) -> SplineLattice:
        """Where the spline coefficients sit (built once): finer than the map when it is
        coarser than ``spline_spacing`` and small enough, block-reduced when it is large."""
        if "lattice" not in self._functions:
            self._functions["lattice"] = spline_lattice(self.shape, self.resolution, self.origin,
                                                        self.options)
        return self._functions["lattice"]

    @property
    def coarse_resolution(self) -> float:
        """Spacing of the spline coefficients (m)."""
        return self.lattice().spacing

    def _knots(self, n: int, first: float) -> list[float]:
        """Uniform cubic knots for n coefficients whose basis functions centre on the nodes
        first + i r: the spline is defined on [first + r, first + (n - 2) r]."""
        r = self.coarse_resolution
        return list(first + (np.arange(n + 4) - 2.0) * r)

    def valid_extent(self) -> tuple[float, float, float, float]:
        """Where the splines are defined (inside their knot range) and the map is real."""
        grid = self.lattice()
        rows, cols = grid.shape
        x0, y0 = grid.origin
        r = grid.spacing
        ex = self.extent()
        return (max(ex[0], x0 + r), min(ex[1], x0 + (cols - 2) * r),
                max(ex[2], y0 + r), min(ex[3], y0 + (rows - 2) * r))

    def noise_level(self) -> float:
        """The map's noise (m), estimated from the map: the robust spread (1.4826 x median
        absolute deviation) of second differences along both axes, over √6 — the second
        difference of independent noise of deviation σ has deviation σ√6, while planes give
        zero and walls are too few to move a median. Zero on clean maps."""
        if "noise" not in self._functions:
            h = self.raw
            second = np.concatenate([(h[:, :-2] - 2 * h[:, 1:-1] + h[:, 2:]).ravel(),
                                     (h[:-2, :] - 2 * h[1:-1, :] + h[2:, :]).ravel()])
            second = second[np.isfinite(second)]
            spread = 1.4826 * np.median(np.abs(second - np.median(second))) if second.size else 0.0
            self._functions["noise"] = float(spread / np.sqrt(6.0))
        return self._functions["noise"]

    def is_noisy(self) -> bool:
        return self.noise_level() > self.options.noise_threshold

    def envelope_reach(self) -> float:
        """How far beyond the dilation the envelope (and floor) may look (m): the node square
        r/√2, a cell's diagonal (the cell maximum), two lattice diagonals (the coefficient
        window) — terrain/grid_envelope.py."""
        r = self.coarse_resolution
        cell = self.resolution * self.lattice().down
        return r / np.sqrt(2.0) + np.sqrt(2.0) * max(self.resolution, cell) + 2.0 * np.sqrt(2.0) * r

    def height_uncertainty(self) -> float:
        """``noise_allowance`` noise deviations: a denoised foothold is that close to the
        ground (coarse maps of curved ground show their interpolation error as noise too)."""
        return self.options.noise_allowance * self.noise_level()

    def structure_key(self) -> tuple:
        """A map of the same window (shape, resolution, origin, options) shares the compiled
        NLP: its splines are data, evaluated outside the graph (formulation/terrain_faces.py),
        and its uncertainty is a parameter. A flat map writes its height into the graph."""
        flat = float(self.filled.flat[0]) if self.is_flat() else None
        return ("grid", self.shape, self.resolution, self.origin, repr(self.options), flat)

    def max_dilation(self) -> Optional[float]:
        return self.options.max_dilation

    def is_flat(self) -> bool:
        return self._flat

    # -- the faces ------------------------------------------------------------------------------
    def height(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        rows, cols = self.shape
        fx = np.clip((xy[..., 0] - self.origin[0]) / self.resolution, 0.0, cols - 1.0)
        fy = np.clip((xy[..., 1] - self.origin[1]) / self.resolution, 0.0, rows - 1.0)
        return ndimage.map_coordinates(self.filled, [fy.ravel(), fx.ravel()], order=1,
                                       mode="nearest").reshape(fx.shape)

    def dilation_knots(self) -> list[float]:
        """Knots of the quadratic spline along the dilation: uniform (``dilation_step``, or
        one coarse cell if finer) near zero, then growing geometrically to max_dilation;
        clamped at both ends. A value at d mixes levels made for up to two steps more, so
        the step is what the foot's small dilations pay."""
        levels = self.options.dilation_levels
        top = self.options.max_dilation
        step = min(self.coarse_resolution, self.options.dilation_step)
        inner = list(step * np.arange(1, levels + 1))
        while inner[-1] < top:
            inner.append(min(top, inner[-1] * 1.25))
        inner = [k for k in inner if k < top]
        return [0.0, 0.0, 0.0] + inner + [top, top, top]

    def envelope_coefficients(self, kind: str = "envelope") -> np.ndarray:
        """(rows, cols, levels) coefficients of the envelope or the floor, by construction
        (terrain/grid_envelope.py); level l serves dilations below knot l + 3."""
        knots = self.dilation_knots()
        dilations = [knots[level + 3] for level in range(len(knots) - 3)]
        return envelope_levels(self.filled, self.resolution, self.lattice(), dilations,
                               upper=kind == "envelope")

    def tensor_spline(self, kind: str) -> TensorSpline:
        """The surface (x, y) or the envelope / floor (x, y, d) spline, built once."""
        key = "tensor_" + kind
        with self._making:
            return self._functions[key] if key in self._functions else self._make_spline(kind)

    def _make_spline(self, kind: str) -> TensorSpline:
        """Fit one of :meth:`tensor_spline`'s splines (its caller holds the lock)."""
        key = "tensor_" + kind
        grid = self.lattice()
        x0, y0 = grid.origin
        if kind == "surface":
            heights = self.filled
            if self.is_noisy():  # the surface the foot lands on: the map without its noise
                # a median keeps steps where they are (a Gaussian of 1.5 cells moved a 10 cm
                # map's step edge by 5 cm at a foothold 19 cm away)
                size = 2 * self.options.surface_smoothing + 1
                heights = ndimage.median_filter(heights, size=size, mode="nearest")
            coeffs = surface_coefficients(heights, self.resolution, grid)
            rows, cols = coeffs.shape
            spline = TensorSpline((np.array(self._knots(cols, x0)), np.array(self._knots(rows, y0))),
                                  (3, 3), coeffs.T.copy())
        else:
            coeffs = self.envelope_coefficients(kind)
            rows, cols, _ = coeffs.shape
            spline = TensorSpline((np.array(self._knots(cols, x0)), np.array(self._knots(rows, y0)),
                                   np.array(self.dilation_knots())), (3, 3, 2),
                                  np.transpose(coeffs, (1, 0, 2)).copy())
        self._functions[key] = spline
        return spline

    def _spline(self, kind: str) -> ca.Function:
        """The same spline as a CasADi function (2 -> 1 or 3 -> 1), for symbolic callers."""
        if kind in self._functions:
            return self._functions[kind]
        spline = self.tensor_spline(kind)
        flat = spline.coefficients.ravel(order="F")  # first axis fastest, as bspline wants
        point = ca.MX.sym("p", spline.width)
        value = ca.bspline(point, ca.DM(flat), [list(t) for t in spline.knots],
                           list(spline.degrees), 1, {})
        # never_inline: SX graphs call the B-spline as one node (with its own derivatives)
        fun = ca.Function(f"grid_{kind}", [point], [value], {"never_inline": True})
        self._functions[kind] = fun
        return fun

    def surface(self, xy: Any) -> Any:
        if self.is_flat():
            return _constant(xy, float(self.filled.flat[0]))
        if isinstance(xy, np.ndarray):
            return self.tensor_spline("surface")(xy.reshape(-1, 2)).reshape(xy.shape[:-1])
        return _call(self._spline("surface"), xy)

    def envelope(self, xy: Any, dilation: Any) -> Any:
        return self._dilated("envelope", xy, dilation)

    def floor(self, xy: Any, dilation: Any) -> Any:
        return self._dilated("floor", xy, dilation)

    def _dilated(self, kind: str, xy: Any, dilation: Any) -> Any:
        if self.is_flat():
            return _constant(xy, float(self.filled.flat[0]))
        if isinstance(xy, np.ndarray):
            flat = xy.reshape(-1, 2)
            d = np.broadcast_to(np.asarray(dilation, float).reshape(-1), (flat.shape[0],))
            return self.tensor_spline(kind)(np.column_stack([flat, d])).reshape(xy.shape[:-1])
        d = dilation if isinstance(dilation, (ca.SX, ca.MX)) else ca.DM.ones(1, xy.shape[1]) * dilation
        return _call(self._spline(kind), ca.vertcat(xy, d))

    def numeric(self, kind: str, xy: np.ndarray, dilation: float = 0.0) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        return self.surface(xy) if kind == "surface" else self._dilated(kind, xy, dilation)

    # -- batched evaluation for the NLP (formulation/terrain_faces.py) -------------------------
    def batched_faces(self) -> bool:
        return not self.is_flat()

    def face_derivatives(self, kind: str, points: np.ndarray,
                         order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        spline = self.tensor_spline("surface" if kind == "surface_gradient" else kind)
        w = spline.width
        unit = np.eye(w, dtype=int)
        # the face's outputs as derivatives of the spline: the gradient's are first derivatives
        bases = [tuple(unit[a]) for a in range(w)] if kind == "surface_gradient" else [(0,) * w]
        wanted = {b: None for b in bases}
        if order >= 1:
            wanted.update({tuple(np.add(b, unit[a])): None for b in bases for a in range(w)})
        if order >= 2:
            wanted.update({tuple(np.add(b, unit[a] + unit[c])): None
                           for b in bases for a in range(w) for c in range(w)})
        orders = list(wanted)
        columns = spline.derivatives(points, orders)
        col = {o: columns[:, i] for i, o in enumerate(orders)}
        m, o = points.shape[0], len(bases)
        value = np.stack([col[b] for b in bases], axis=1)
        jac = np.zeros((m, o, w))
        hess = np.zeros((m, o, w, w))
        for k, b in enumerate(bases):
            for a in range(w):
                if order >= 1:
                    jac[:, k, a] = col[tuple(np.add(b, unit[a]))]
                for c in range(w):
                    if order >= 2:
                        hess[:, k, a, c] = col[tuple(np.add(b, unit[a] + unit[c]))]
        return value, jac, hess

    def gap_step(self) -> float:
        return self.resolution / 2.0


def _constant(xy: Any, value: float) -> Any:
    if isinstance(xy, np.ndarray):
        return np.full(xy.shape[:-1], value)
    return ca.DM.ones(1, xy.shape[1]) * value


def _call(fun: ca.Function, points: Any) -> Any:
    """One mapped spline call for CasADi points (width, M)."""
    return fun.map(points.shape[1])(points)
