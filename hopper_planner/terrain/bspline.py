"""Tensor-product B-splines evaluated in numpy, many points at once, with derivatives.

The NLP needs a gridded map's faces (terrain/grid.py) at a few hundred samples per function
call, with first and second derivatives (third for the surface's gradient). One vectorised
evaluation here replaces hundreds of CasADi call nodes (formulation/terrain_faces.py).

Per axis the knot vector t (n + p + 1 values) and degree p define n basis functions; the value
at x mixes the p + 1 coefficients of the knot span holding x. The basis functions and their
derivatives come from the Cox–de Boor recursion (de Boor, *A Practical Guide to Splines*, ch. X);
points outside the knot range are clamped onto it, so the spline extends as its boundary value
(with zero derivatives there), like the constant extension of the map's edge.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np


def _spans(knots: np.ndarray, degree: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Span index i (t[i] <= x < t[i+1], degree <= i < n) of each x (M,) and the clamped x."""
    n = knots.size - degree - 1
    lo, hi = knots[degree], knots[n]
    xc = np.clip(x, lo, hi)
    i = np.searchsorted(knots, xc, side="right") - 1
    return np.clip(i, degree, n - 1), xc


def basis_derivatives(knots: np.ndarray, degree: int, x: np.ndarray,
                      order: int) -> tuple[np.ndarray, np.ndarray]:
    """The p + 1 non-zero basis functions at x (M,) and their derivatives up to `order`.

    Returns (span (M,), ders (M, order + 1, p + 1)): ders[:, k, r] is the k-th derivative of
    basis function span - p + r. Derivatives beyond the degree are zero."""
    p = degree
    span, xc = _spans(np.asarray(knots, float), p, np.asarray(x, float))
    t = np.asarray(knots, float)
    m = xc.size
    # ndu[j][r]: basis values (upper triangle) and knot differences (lower), per point
    ndu = np.zeros((p + 1, p + 1, m))
    ndu[0, 0] = 1.0
    left = np.zeros((p + 1, m))
    right = np.zeros((p + 1, m))
    for j in range(1, p + 1):
        left[j] = xc - t[span + 1 - j]
        right[j] = t[span + j] - xc
        saved = np.zeros(m)
        for r in range(j):
            ndu[j, r] = right[r + 1] + left[j - r]
            temp = ndu[r, j - 1] / ndu[j, r]
            ndu[r, j] = saved + right[r + 1] * temp
            saved = left[j - r] * temp
        ndu[j, j] = saved
    ders = np.zeros((m, order + 1, p + 1))
    for j in range(p + 1):
        ders[:, 0, j] = ndu[j, p]
    for r in range(p + 1 if order > 0 else 0):
        a = np.zeros((2, p + 1, m))
        a[0, 0] = 1.0
        s1, s2 = 0, 1
        for k in range(1, min(order, p) + 1):
            d = np.zeros(m)
            rk, pk = r - k, p - k
            if r >= k:
                a[s2, 0] = a[s1, 0] / ndu[pk + 1, rk]
                d = a[s2, 0] * ndu[rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[s2, j] = (a[s1, j] - a[s1, j - 1]) / ndu[pk + 1, rk + j]
                d = d + a[s2, j] * ndu[rk + j, pk]
            if r <= pk:
                a[s2, k] = -a[s1, k - 1] / ndu[pk + 1, r]
                d = d + a[s2, k] * ndu[r, pk]
            ders[:, k, r] = d
            s1, s2 = s2, s1
    for k in range(1, min(order, p) + 1):
        ders[:, k, :] *= factorial(p) / factorial(p - k)
    return span, ders


def _uniform_cubic(knots: np.ndarray, x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    """basis_derivatives for uniformly spaced cubic knots, in closed form (the uniform cubic
    B-spline's four pieces in the local coordinate t of the span)."""
    h = knots[1] - knots[0]
    n = knots.size - 4
    u = (np.minimum(np.maximum(x, knots[3]), knots[n]) - knots[0]) / h
    span = np.minimum(np.floor(u).astype(int), n - 1)
    t = u - span
    t2, t3, s = t * t, t * t * t, 1.0 - t
    ders = np.empty((x.size, order + 1, 4))
    ders[:, 0] = np.column_stack([s * s * s, 3 * t3 - 6 * t2 + 4, -3 * t3 + 3 * t2 + 3 * t + 1, t3]) / 6.0
    if order >= 1:
        ders[:, 1] = np.column_stack([-s * s, 3 * t2 - 4 * t, -3 * t2 + 2 * t + 1, t2]) / (2.0 * h)
    if order >= 2:
        ders[:, 2] = np.column_stack([s, 3 * t - 2, -3 * t + 1, t]) / (h * h)
    if order >= 3:
        ders[:, 3] = np.array([-1.0, 3.0, -3.0, 1.0]) / (h ** 3)
    for k in range(4, order + 1):
        ders[:, k] = 0.0
    return span, ders


def _is_uniform(knots: np.ndarray) -> bool:
    steps = np.diff(knots)
    return bool(steps.size and np.all(np.abs(steps - steps[0]) <= 1e-9 * max(1.0, abs(steps[0]))))


@dataclass(frozen=True)
class TensorSpline:
    """s(x) = Σ c[i0, i1, ...] B_i0(x0) B_i1(x1) ... over w axes.

    knots: one knot vector per axis; degrees: one degree per axis; coefficients: array of
    shape (n0, n1, ...) with n_a = len(knots[a]) - degrees[a] - 1."""

    knots: tuple[np.ndarray, ...]
    degrees: tuple[int, ...]
    coefficients: np.ndarray

    def __post_init__(self) -> None:
        shape = tuple(len(t) - p - 1 for t, p in zip(self.knots, self.degrees))
        if self.coefficients.shape != shape:
            raise ValueError(f"coefficients of shape {self.coefficients.shape}, knots need {shape}")

    @property
    def width(self) -> int:
        return len(self.degrees)

    def _basis(self, axis: int, x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        t, p = self.knots[axis], self.degrees[axis]
        if p == 3 and _is_uniform(t):
            return _uniform_cubic(t, x, order)
        return basis_derivatives(t, p, x, order)

    def _span_starts(self, points: np.ndarray) -> tuple[np.ndarray, ...]:
        """Index of the first coefficient each point's span mixes, per axis."""
        out = []
        for a, (t, p) in enumerate(zip(self.knots, self.degrees)):
            n = t.size - p - 1
            i = np.searchsorted(t, np.minimum(np.maximum(points[:, a], t[p]), t[n]), side="right") - 1
            out.append(np.minimum(np.maximum(i, p), n - 1) - p)
        return tuple(out)

    def constant_spans(self) -> np.ndarray:
        """Per knot span (n0 - p0, n1 - p1, ...): True where every coefficient the span mixes
        is the same, so the spline there is that constant (flat ground costs no evaluation)."""
        cache = self.__dict__.get("_constant_spans")
        if cache is None:
            c = self.coefficients
            same = np.ones(tuple(n - p for n, p in zip(c.shape, self.degrees)), bool)
            first = c[tuple(slice(0, n - p) for n, p in zip(c.shape, self.degrees))]
            for offset in np.ndindex(*[p + 1 for p in self.degrees]):
                window = c[tuple(slice(o, o + n - p) for o, n, p in zip(offset, c.shape, self.degrees))]
                same &= window == first
            object.__setattr__(self, "_constant_spans", same)
            cache = same
        return cache

    def derivatives(self, points: np.ndarray, orders: list[tuple[int, ...]]) -> np.ndarray:
        """Partial derivatives at points (M, w): one column per multi-index in `orders`
        (e.g. (0, 0) the value, (1, 0) ∂/∂x0) -> (M, len(orders))."""
        points = np.asarray(points, float).reshape(-1, self.width)
        start = self._span_starts(points)
        constant = self.constant_spans()[start]
        out = np.zeros((points.shape[0], len(orders)))
        value_columns = [j for j, o in enumerate(orders) if not any(o)]
        out[np.ix_(constant, value_columns)] = self.coefficients[start][constant][:, None]
        live = ~constant
        if live.any():
            out[live] = self._evaluate(points[live], orders)
        return out

    def _evaluate(self, points: np.ndarray, orders: list[tuple[int, ...]]) -> np.ndarray:
        top = max(max(o) for o in orders)
        spans, bases = [], []
        for a in range(self.width):
            span, ders = self._basis(a, points[:, a], top)
            spans.append(span)
            bases.append(ders)
        # gather the (p0 + 1) x (p1 + 1) x ... coefficients around each point
        index = []
        for a, (span, p) in enumerate(zip(spans, self.degrees)):
            shape = [points.shape[0]] + [1] * self.width
            shape[a + 1] = p + 1
            index.append((span[:, None] - p + np.arange(p + 1)[None, :]).reshape(shape))
        local = self.coefficients[tuple(index)]  # (M, p0 + 1, p1 + 1, ...)
        m = points.shape[0]
        # contract the last axis first; partial results are shared by orders with the same tail
        levels: dict[tuple[int, ...], np.ndarray] = {(): local}
        for a in reversed(range(self.width)):
            nxt: dict[tuple[int, ...], np.ndarray] = {}
            for order in orders:
                tail = tuple(order[a:])
                if tail not in nxt:
                    prev = levels[tail[1:]]
                    k = prev.shape[-1]
                    flat = prev.reshape(m, -1, k) @ bases[a][:, tail[0], :, None]
                    nxt[tail] = flat.reshape(prev.shape[:-1])
            levels = nxt
        return np.column_stack([levels[tuple(o)] for o in orders])

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Values at points (M, w) -> (M,)."""
        return self.derivatives(points, [(0,) * self.width])[:, 0]
