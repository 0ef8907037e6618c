"""The terrain's smooth faces inside the NLP — eq. (2) surface, eq. (4) normal, eq. (5)
envelope — evaluated in one batch per NLP function call.

Analytic terrain writes its faces straight into the SX graph. A gridded map's faces are
B-splines (terrain/grid.py); written point by point, every sample becomes a call node whose
derivatives CasADi evaluates once per Hessian colour: on the obstacle task at 5 cm, 380 samples
took 19 ms per Hessian against 2.4 ms for the whole problem on analytic terrain. Here instead
each sample's face value is a placeholder symbol t_j, and the NLP's derivative functions are
built from a second-order Taylor surrogate of each face about the current sample point P̄:

    t̃(P) = t(P̄) + ∇t(P̄)ᵀ (P − P̄) + ½ (P − P̄)ᵀ ∇²t(P̄) (P − P̄),

whose value, gradient and Hessian at P = P̄ equal the face's own, so IPOPT sees exact first and
second derivatives of the real problem. The surrogate is plain SX (no call nodes); t, ∇t, ∇²t
at all samples come from one vectorised numpy evaluation of the splines per function call
(terrain/bspline.py), cached for the iterate it was made at.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from hopper_planner.terrain.base import Terrain, normal_frame_from_gradient

# face kind -> (input width, output size)
FACE_SHAPES = {"surface": (2, 1), "surface_gradient": (2, 2), "envelope": (3, 1), "floor": (3, 1)}


@dataclass
class _Deferred:
    """One batch of samples of one face: points SX (w, M), their placeholders SX (o, M)."""

    kind: str
    points: ca.SX
    values: ca.SX

    def spec(self) -> "FaceBatch":
        return FaceBatch(self.kind, self.points.shape[0], self.points.shape[1],
                         self.values.shape[0])


@dataclass(frozen=True)
class FaceBatch:
    """The layout of one deferred batch, as plain data (kept by the disk cache): face `kind`,
    point width `width`, `count` samples M, output size `size` per sample."""

    kind: str
    width: int
    count: int
    size: int


class TerrainFaces:
    """The faces the constraint families use; deferred (placeholders) on terrains that
    evaluate their faces in batches, written inline otherwise."""

    def __init__(self, terrain: Terrain):
        self.terrain = terrain
        self.batched = terrain.batched_faces()
        self.deferred: list[_Deferred] = []

    def _face(self, kind: str, points: Any) -> Any:
        w, o = FACE_SHAPES[kind]
        sym = ca.SX.sym(f"{kind}_{len(self.deferred)}", o, points.shape[1])
        self.deferred.append(_Deferred(kind, ca.SX(points), sym))
        return sym

    def surface(self, xy: Any) -> Any:
        """(2, M) -> (1, M)."""
        return self._face("surface", xy) if self.batched else self.terrain.surface(xy)

    def surface_gradient(self, xy: Any) -> Any:
        """(2, M) -> (2, M)."""
        return self._face("surface_gradient", xy) if self.batched else \
            self.terrain.surface_gradient(xy)

    def envelope(self, xy: Any, dilation: Any) -> Any:
        """(2, M), dilation (1, M) -> (1, M)."""
        if not self.batched:
            return self.terrain.envelope(xy, dilation)
        return self._face("envelope", ca.vertcat(xy, dilation))

    def floor(self, xy: Any, dilation: Any) -> Any:
        if not self.batched:
            return self.terrain.floor(xy, dilation)
        return self._face("floor", ca.vertcat(xy, dilation))

    def normal_frame(self, xy: Any) -> tuple[Any, Any, Any]:
        """Unit normal and tangents (3, M each) of the surface at xy (2, M)."""
        return normal_frame_from_gradient(self.surface_gradient(xy))


class FaceEvaluation(ca.Callback):
    """P̄ (all sample points, stacked) -> face values, and with order >= 1 their Jacobians,
    with order 2 their Hessians; numpy, one batch per face kind."""

    def __init__(self, name: str, batches: "FaceBatches", order: int):
        ca.Callback.__init__(self)
        self.batches, self.order = batches, order
        self.construct(name, {})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return self.order + 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.batches.n_points, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.batches.sizes[i], 1)

    def has_eval_buffer(self) -> bool:
        return True

    def eval_buffer(self, arg, res) -> int:
        """Copy-free: read P̄ from and write the results into CasADi's own buffers (converting
        a few thousand doubles to DM cost 0.3 ms per output, more than evaluating them)."""
        pbar = np.frombuffer(arg[0], dtype=np.float64)
        for out, value in zip(res, self.batches.evaluate(pbar, self.order)):
            np.frombuffer(out, dtype=np.float64)[:] = value
        return 0

    def eval(self, arg):
        return [ca.DM(v) for v in self.batches.evaluate(np.asarray(arg[0]).ravel(), self.order)]


class FaceBatches:
    """The deferred samples grouped by face kind (one spline evaluation per kind), with a
    cache of the last evaluation (IPOPT asks for f, g and their derivatives at one iterate)."""

    def __init__(self, terrain: Terrain, batches: list[FaceBatch]):
        self.terrain = terrain
        # per kind: indices into P̄ and into the value / Jacobian / Hessian outputs
        self.kinds: dict[str, list[list[np.ndarray]]] = {}
        offsets = [0, 0, 0, 0]
        for call in batches:
            w, m, o = call.width, call.count, call.size
            sizes = (w * m, o * m, o * w * m, o * w * w * m)
            slots = self.kinds.setdefault(call.kind, [[], [], [], []])
            for i in range(4):
                slots[i].append(np.arange(offsets[i], offsets[i] + sizes[i]))
                offsets[i] += sizes[i]
        self.index = {kind: [np.concatenate(part) for part in slots]
                      for kind, slots in self.kinds.items()}
        self.n_points = offsets[0]
        self.sizes = tuple(offsets[1:])
        self._cache: dict = {}

    def reset(self) -> None:
        """Forget the last evaluation (the terrain changed)."""
        self._cache = {}

    def evaluate(self, pbar: np.ndarray, order: int) -> list[np.ndarray]:
        """Values, Jacobians, Hessians (each stacked column-major per sample) at pbar."""
        key, cache = pbar.tobytes(), self._cache
        if cache.get("key") == key and cache["order"] >= order:
            return cache["out"][:order + 1]
        top = 2  # IPOPT asks for derivatives where it evaluated g (the accepted trial point)
        out = [np.zeros(n) for n in self.sizes[:top + 1]]
        for kind, (points_at, values_at, jac_at, hess_at) in self.index.items():
            w = FACE_SHAPES[kind][0]
            value, jac, hess = self.terrain.face_derivatives(kind, pbar[points_at].reshape(-1, w),
                                                             top)
            out[0][values_at] = value.ravel()                                # (o, M) col-major
            if top >= 1:
                out[1][jac_at] = np.transpose(jac, (0, 2, 1)).ravel()         # (o, w) per sample
                out[2][hess_at] = np.transpose(hess, (0, 1, 3, 2)).ravel()
        self._cache = {"key": key, "order": top, "out": out}
        return out[:order + 1]


def surrogates(calls: list[_Deferred]) -> tuple[ca.SX, ca.SX, list[ca.SX], list[ca.SX], ca.SX]:
    """(placeholders, P̄ symbols, [t, ∇t, ∇²t symbols], [first-order, second-order surrogate],
    points) — all stacked in the order of `calls`."""
    values, pbars, ts, gs, hs, first, second, points = [], [], [], [], [], [], [], []
    for i, call in enumerate(calls):
        w, m = call.points.shape
        o = call.values.shape[0]
        pbar = ca.SX.sym(f"pbar{i}", w, m)
        t = ca.SX.sym(f"t{i}", o, m)
        g = ca.SX.sym(f"dt{i}", o * w, m)
        h = ca.SX.sym(f"ddt{i}", o * w * w, m)
        lin, quad = [], []
        for j in range(m):
            dp = call.points[:, j] - pbar[:, j]
            jac = ca.reshape(g[:, j], o, w)
            step = t[:, j] + ca.mtimes(jac, dp)
            curv = ca.vertcat(*[ca.bilin(ca.reshape(h[k * w * w:(k + 1) * w * w, j], w, w), dp, dp)
                                for k in range(o)])
            lin.append(step)
            quad.append(step + 0.5 * curv)
        values.append(ca.vec(call.values))
        pbars.append(ca.vec(pbar))
        ts.append(ca.vec(t))
        gs.append(ca.vec(g))
        hs.append(ca.vec(h))
        first.append(ca.vec(ca.horzcat(*lin)))
        second.append(ca.vec(ca.horzcat(*quad)))
        points.append(ca.vec(call.points))
    cat = ca.vertcat
    return (cat(*values), cat(*pbars), [cat(*ts), cat(*gs), cat(*hs)],
            [cat(*first), cat(*second)], cat(*points))
