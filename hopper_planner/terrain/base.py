"""The terrain interface the formulation, the initial guess and the validation use."""
from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any, Optional

import casadi as ca
import numpy as np

from hopper_planner import backend as B
from hopper_planner.schema import spec


@dataclass(frozen=True)
class GapDetection:
    """Where a walk meets a gap (``formulation.gap_detection``): a run of the way lying more
    than ``depth`` below the ground on *both* sides within ``width_max``, sampled every
    ``step`` metres (grids: every half cell)."""

    depth: float = field(metadata=spec(gt=0.0))
    width_max: float = field(metadata=spec(gt=0.0))
    step: float = field(metadata=spec(gt=0.0))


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
    def envelope(self, xy: Any, dilation: Any) -> Any:
        """Smooth upper bound of max_{|d| <= dilation} height(xy + d); shapes as surface; the
        dilation a number or a CasADi row (1, M)."""

    @abc.abstractmethod
    def floor(self, xy: Any, dilation: Any) -> Any:
        """Smooth lower bound of min_{|d| <= dilation} height(xy + d); shapes as envelope."""

    def surface_gradient(self, xy: Any) -> Any:
        """∇ surface at points: CasADi (2, M) -> (2, M)."""
        cache = self.__dict__.setdefault("_gradient_function", [])
        if not cache:
            sym = ca.SX.sym("xy", 2)
            cache.append(ca.Function("surface_gradient", [sym],
                                     [ca.gradient(self.surface(sym), sym)]))
        return cache[0].map(xy.shape[1])(xy)

    def extent(self) -> Optional[tuple[float, float, float, float]]:
        """(x_min, x_max, y_min, y_max) where the terrain is known, or None if unbounded."""
        return None

    def valid_extent(self) -> Optional[tuple[float, float, float, float]]:
        """Where the smooth faces may be evaluated (the extent, less any spline margin)."""
        return self.extent()

    def max_dilation(self) -> Optional[float]:
        """The largest dilation the envelope is valid for (None: any)."""
        return None

    def height_uncertainty(self) -> float:
        """How well these heights know the ground (m): zero for exact terrain."""
        return 0.0

    def envelope_reach(self) -> float:
        """How far beyond the dilation the envelope and floor may look (m): zero for exact
        terrain."""
        return 0.0

    def landing_allowance(self, slope: Any) -> Any:
        """Extra landing flatness (m) this terrain's faces need at a foothold of surface slope
        `slope` (numpy or CasADi): zero for exact terrain; a sensed map adds its uncertainty and
        the reach of its envelope beyond the dilation, which a slope turns into height."""
        return self.height_uncertainty() + self.envelope_reach() * slope

    def structure_key(self) -> tuple:
        """What of this terrain is written into a compiled NLP: two terrains with equal keys
        share one (their differences enter as data). By default the terrain itself."""
        return ("terrain", id(self))

    def is_flat(self) -> bool:
        """True when the terrain is one plane height: its envelopes equal it for any dilation."""
        return False

    def prepare(self) -> None:
        """Make now what its first plan would make (a grid's splines), so that a plan that
        follows does not wait for it. Nothing to make by default."""

    gap_detection: Optional[GapDetection] = None  # set by the concrete terrains

    def gap_step(self) -> float:
        """Sampling step of the gap detection along the way (m)."""
        return self.gap_detection.step if self.gap_detection else 0.01

    def gaps_along(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> list[GapBand]:
        """Gaps on the straight way from start (2,) to goal (2,): runs of the sharp terrain
        lying more than ``gap_detection.depth`` below the high ground on *both* sides within
        ``gap_detection.width_max`` (stepping stones split a pit into several gaps; a valley
        wider than width_max is ground to land in). Bands run along the way."""
        if self.gap_detection is None:
            return []
        start, goal = np.asarray(start_xy, float), np.asarray(goal_xy, float)
        length = float(np.linalg.norm(goal - start))
        step = self.gap_step()
        if not np.isfinite(length) or length < step:
            return []
        u = (goal - start) / length
        window = int(np.ceil(self.gap_detection.width_max / step))
        count = min(int((length + (2 * window + 1) * step) / step) + 1, 200_000)
        s = -window * step + step * np.arange(count)
        h = self.height(start[None, :] + s[:, None] * u[None, :])
        padded = np.pad(h, window, mode="edge")
        views = np.lib.stride_tricks.sliding_window_view(padded, window + 1)
        behind = views[:h.size].max(axis=1)            # max over [i - window, i]
        ahead = views[window:window + h.size].max(axis=1)  # max over [i, i + window]
        deep = h < np.minimum(behind, ahead) - self.gap_detection.depth
        bands, i = [], 0
        offset = float(u @ start)
        while i < deep.size:
            if not deep[i]:
                i += 1
                continue
            j = i
            while j + 1 < deep.size and deep[j + 1]:
                j += 1
            # the whole low stretch at that depth: a valley wider than width_max is not a gap
            # (its middle is "deep" within width_max of both rims; its full width is not)
            low = min(behind[i], ahead[j]) - self.gap_detection.depth
            a, b = i, j
            while a > 0 and h[a - 1] < low:
                a -= 1
            while b + 1 < h.size and h[b + 1] < low:
                b += 1
            wide = s[b] - s[a] + 2 * step > self.gap_detection.width_max
            # the edges lie between the last high and the first deep sample; the samples
            # beyond start and goal only tell the ground there, a gap must be between them
            if not wide and 0.0 < (s[i] + s[j]) / 2.0 < length:
                bands.append(GapBand((float(u[0]), float(u[1])), offset + s[i] - step,
                                     offset + s[j] + step))
            i = j + 1
        return bands

    def normal_frame(self, xy: Any) -> tuple[Any, Any, Any]:
        """Unit normal n and tangents t1, t2 of the smooth surface at points xy (CasADi
        (2, M)); each (3, M). t1 lies in the x-z plane, t2 = n x t1."""
        return normal_frame_from_gradient(self.surface_gradient(xy))

    def batched_faces(self) -> bool:
        """True when the NLP should evaluate the faces in batches (:meth:`face_derivatives`)
        instead of writing them into its expression graph."""
        return False

    def face_derivatives(self, kind: str, points: np.ndarray,
                         order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """A face at points (M, w) with derivatives up to `order`: values (M, o), Jacobians
        (M, o, w), Hessians (M, o, w, w) (zeros beyond `order`). Kinds: surface (w 2, o 1),
        surface_gradient (2, 2), envelope and floor ((x, y, dilation): 3, 1).

        By default the symbolic faces are traced once into one CasADi function per kind
        (value, Jacobian, Hessian of one point) and mapped over the points."""
        fun = self._face_function(kind)
        m = points.shape[0]
        w, o = fun.size1_in(0), fun.size1_out(0)
        value, jac, hess = (np.asarray(r) for r in fun.map(m)(np.ascontiguousarray(points.T)))
        value = value.T.reshape(m, o)
        jac = jac.T.reshape(m, o, w) if order >= 1 else np.zeros((m, o, w))
        hess = hess.T.reshape(m, o, w, w) if order >= 2 else np.zeros((m, o, w, w))
        return value, jac, hess

    def _face_function(self, kind: str) -> ca.Function:
        """point (w, 1) -> value (o, 1), Jacobian (o w, 1), Hessian (o w w, 1), both row-major."""
        cache = self.__dict__.setdefault("_face_functions", {})
        if kind not in cache:
            w = 2 if kind in ("surface", "surface_gradient") else 3
            p = ca.SX.sym("p", w)
            value = {"surface": lambda: self.surface(p[:2]),
                     "surface_gradient": lambda: ca.gradient(self.surface(p[:2]), p),
                     "envelope": lambda: self.envelope(p[:2], p[2]),
                     "floor": lambda: self.floor(p[:2], p[2])}[kind]()
            value = ca.vec(ca.SX(value))
            jac = ca.jacobian(value, p)
            hess = [ca.hessian(value[k], p)[0] for k in range(value.shape[0])]
            cache[kind] = ca.Function(
                f"{kind}_derivatives", [p],
                [value, ca.vertcat(*[jac[k, a] for k in range(value.shape[0]) for a in range(w)]),
                 ca.vertcat(*[h[a, c] for h in hess for a in range(w) for c in range(w)])])
        return cache[kind]

    def numeric(self, kind: str, xy: np.ndarray, dilation: float = 0.0) -> np.ndarray:
        """Evaluate ``surface``, ``envelope`` or ``floor`` at numpy points (..., 2) -> (...)."""
        xy = np.asarray(xy, dtype=float)
        flat = xy.reshape(-1, 2)
        cache = self.__dict__.setdefault("_numeric_functions", {})
        key = (kind, float(dilation))
        if key not in cache:  # tracing the expression costs more than evaluating it
            sym = ca.SX.sym("xy", 2)
            expr = (self.surface(sym) if kind == "surface" else
                    self.floor(sym, dilation) if kind == "floor" else self.envelope(sym, dilation))
            cache[key] = ca.Function(kind, [sym], [expr])
        return np.asarray(cache[key].map(flat.shape[0])(flat.T)).reshape(xy.shape[:-1])


def normal_frame_from_gradient(g: Any) -> tuple[Any, Any, Any]:
    """Unit normal n and tangents t1, t2 (each (3, M)) of a surface with gradient g (2, M):
    n ∝ (-h_x, -h_y, 1), t1 ∝ (1, 0, h_x) in the x-z plane, t2 = n x t1."""
    m = g.shape[1]
    hx, hy = g[0, :], g[1, :]
    norm = ca.sqrt(1.0 + hx * hx + hy * hy)
    n = ca.vertcat(-hx, -hy, ca.DM.ones(1, m)) / ca.repmat(norm, 3, 1)
    t1 = ca.vertcat(ca.DM.ones(1, m), ca.DM.zeros(1, m), hx) / ca.repmat(ca.sqrt(1.0 + hx * hx), 3, 1)
    t2 = ca.horzcat(*[B.cross(n[:, j], t1[:, j]) for j in range(m)])
    return n, t1, t2
