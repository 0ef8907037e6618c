"""The terrain interface the formulation, the initial guess and the validation use."""
from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any, Optional

import casadi as ca
import numpy as np

from hopper_planner import backend as B


@dataclass(frozen=True)
class GapBand:
    """A band where the foot must not land: direction·xy ∈ (start, end); direction (2,) unit.
    ``limits``: ((axis, (low, high)), ...) — the band exists only where xy[axis] is in range."""

    direction: tuple[float, float]
    start: float
    end: float
    limits: tuple = ()

    def coordinate(self, xy: np.ndarray) -> np.ndarray:
        """direction · xy for points (..., 2) -> (...)."""
        return np.asarray(xy, dtype=float) @ np.asarray(self.direction)

    def crossed_by(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> bool:
        """True when the straight way from start to goal crosses the band's middle line
        inside its limits."""
        start, goal = np.asarray(start_xy, float), np.asarray(goal_xy, float)
        a, b = float(self.coordinate(start)), float(self.coordinate(goal))
        middle = (self.start + self.end) / 2.0
        if not min(a, b) < middle < max(a, b):
            return False
        point = start + (middle - a) / (b - a) * (goal - start)
        return all(low <= point[axis] <= high for axis, (low, high) in self.limits)


class Terrain(abc.ABC):
    """A height map h_map(x, y) with three faces.

    - :meth:`height`: the real, sharp terrain (numpy), what validation checks against;
    - :meth:`surface`: a smooth approximation the foot stands on (eq. 2) and whose normal
      orients the friction cone (eq. 4);
    - :meth:`envelope`: a smooth function never below the sharp terrain dilated horizontally by
      ``dilation`` metres, for clearance (eq. 5 and the between-knot checks).
    """

    @abc.abstractmethod
    def height(self, xy: np.ndarray) -> np.ndarray:
        """Sharp terrain height at points (..., 2) -> (...)."""

    @abc.abstractmethod
    def surface(self, xy: Any) -> Any:
        """Smooth height: CasADi (2, M) -> (1, M), one batched expression for M points, or
        numpy (..., 2) -> (...)."""

    @abc.abstractmethod
    def envelope(self, xy: Any, dilation: float) -> Any:
        """Smooth upper bound of max_{|d| <= dilation} height(xy + d); shapes as surface."""

    def extent(self) -> Optional[tuple[float, float, float, float]]:
        """(x_min, x_max, y_min, y_max) where the terrain is known, or None if unbounded."""
        return None

    def valid_extent(self) -> Optional[tuple[float, float, float, float]]:
        """Where the smooth faces may be evaluated (the extent, less any spline margin)."""
        return self.extent()

    def max_dilation(self) -> Optional[float]:
        """The largest dilation the envelope is valid for (None: any)."""
        return None

    def is_flat(self) -> bool:
        """True when the terrain is one plane height: its envelopes equal it for any dilation."""
        return False

    def gaps(self) -> list[GapBand]:
        """Bands the foot must not land in (gaps of an analytic terrain)."""
        return []

    def gaps_along(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> list[GapBand]:
        """Gaps the straight walk from start (2,) to goal (2,) crosses."""
        return [band for band in self.gaps() if band.crossed_by(start_xy, goal_xy)]

    def normal_frame(self, xy: Any) -> tuple[Any, Any, Any]:
        """Unit normal n and tangents t1, t2 of the smooth surface at points xy (CasADi
        (2, M)); each (3, M). t1 lies in the x-z plane, t2 = n x t1."""
        sym = ca.SX.sym("xy", 2)
        grad = ca.Function("surface_gradient", [sym], [ca.gradient(self.surface(sym), sym)])
        g = grad.map(xy.shape[1])(xy)
        hx, hy = g[0, :], g[1, :]
        norm = ca.sqrt(1.0 + hx * hx + hy * hy)
        n = ca.vertcat(-hx, -hy, ca.DM.ones(1, xy.shape[1])) / ca.repmat(norm, 3, 1)
        t1 = ca.vertcat(ca.DM.ones(1, xy.shape[1]), ca.DM.zeros(1, xy.shape[1]), hx) \
            / ca.repmat(ca.sqrt(1.0 + hx * hx), 3, 1)
        t2 = ca.horzcat(*[B.cross(n[:, j], t1[:, j]) for j in range(xy.shape[1])])
        return n, t1, t2

    def numeric(self, kind: str, xy: np.ndarray, dilation: float = 0.0) -> np.ndarray:
        """Evaluate ``surface`` or ``envelope`` at numpy points (..., 2) -> (...)."""
        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        cache = self.__dict__.setdefault("_numeric_functions", {})
        key = (kind, float(dilation))
        if key not in cache:  # tracing the expression costs more than evaluating it
            sym = ca.SX.sym("xy", 2)
            expr = self.surface(sym) if kind == "surface" else self.envelope(sym, dilation)
            cache[key] = ca.Function(kind, [sym], [expr])
        return np.asarray(cache[key].map(flat.shape[0])(flat.T)).reshape(xy.shape[:-1])
