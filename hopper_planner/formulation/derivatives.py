"""The NLP as IPOPT sees it: (x, p) -> f, g with exact first and second derivatives.

Two stages, so that a compiled problem can be kept on disk (:mod:`hopper_planner.problem_cache`):

- :func:`derivative_pieces` differentiates the SX expressions once — CasADi's symbolic
  Jacobian and Hessian, the slow part of a build — into plain SX Functions, which serialise;
- :class:`NlpFunctions` assembles the solver's functions from those pieces and, on terrain
  whose faces are deferred (:mod:`.terrain_faces`), the numpy face evaluation: a Python
  callback, made again in every process, reading whichever map of the window is in use.

Without deferred faces the pieces are f, g, ∂g/∂x, ∇f and the upper triangle of the Lagrangian
Hessian. The Hessian piece is made on first use (:class:`Pieces`): a solve with L-BFGS
(``solver.hessian: auto``) never takes second derivatives, nor deserialises the Hessian of a
disk-cache entry, unless it falls back to the exact Hessian or the entry is written.

With deferred faces, the second-order surrogates of terrain_faces.py stand in for the faces:
value, gradient and Hessian at P = P̄ equal the faces' own, so IPOPT still sees the exact
derivatives of the real problem.
"""
from __future__ import annotations

import threading
from typing import Any, Callable, Optional, Sequence, Union

import casadi as ca

from hopper_planner.formulation.terrain_faces import (FaceBatch, FaceBatches, FaceEvaluation,
                                                      TerrainFaces, surrogates)
from hopper_planner.terrain.base import Terrain

# input and output names nlpsol expects of its derivative functions
_JAC_G = (["x", "p"], ["g", "jac_g_x"])
_GRAD_F = (["x", "p"], ["f", "grad_f_x"])
_HESS = (["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def lagrangian_hessian(x: ca.SX, lam_f: ca.SX, f: ca.SX, lam_g: ca.SX, g: ca.SX,
                       groups: Sequence[Sequence[int]]) -> ca.SX:
    """∇²ₓ(λ_f f + λ_gᵀ g), summed over the constraint families' rows (`groups`: row indices
    of each family, covering g): the same matrix as one Hessian of the whole Lagrangian, but
    each family's graph is differentiated alone. Measured: obstacle 1.16 -> 0.80 s, somersault
    1.80 -> 1.50 s, 8-12 % fewer instructions (the whole graph's colouring mixes families)."""
    hessian = ca.hessian(lam_f * f, x)[0]
    for rows in groups:
        rows = list(rows)
        hessian = hessian + ca.hessian(ca.dot(lam_g[rows], g[rows]), x)[0]
    return hessian


def constraint_jacobian(g: ca.SX, x: ca.SX, groups: Sequence[Sequence[int]]) -> ca.SX:
    """∂g/∂x with each constraint family's rows (`groups`) differentiated alone and put back in
    g's row order: the same matrix as one Jacobian of g, for fewer seeds per family (the whole
    graph's colouring mixes families, as in :func:`lagrangian_hessian`)."""
    order = [i for rows in groups for i in rows]
    stacked = ca.vertcat(*[ca.jacobian(g[list(rows)], x) for rows in groups])
    position = [0] * len(order)
    for where, row in enumerate(order):
        position[row] = where
    return stacked[position, :]


Maker = Union[ca.Function, str, Callable[[], ca.Function]]


class Pieces:
    """Derivative pieces by name, each a ca.Function made on first use: given as a Function,
    as serialised text (a disk-cache entry) or as a function that makes it (the Hessian of a
    fresh build, differentiated only when a solver or the disk cache needs it)."""

    def __init__(self, makers: dict[str, Maker]):
        self._makers = dict(makers)
        self._made: dict[str, ca.Function] = {}
        self._lock = threading.Lock()  # a store thread may ask while a solve makes it

    def __getitem__(self, name: str) -> ca.Function:
        with self._lock:
            if name not in self._made:
                maker = self._makers[name]
                self._made[name] = (maker if isinstance(maker, ca.Function) else
                                    ca.Function.deserialize(maker) if isinstance(maker, str)
                                    else maker())
            return self._made[name]

    def __contains__(self, name: str) -> bool:
        return name in self._makers

    def names(self) -> list[str]:
        return list(self._makers)

    def is_made(self, name: str) -> bool:
        """Whether the piece exists as a Function (not only as text or a maker)."""
        return name in self._made or isinstance(self._makers[name], ca.Function)

    def serialised(self, name: str) -> str:
        """The piece as text: an entry's own text when it was never deserialised."""
        maker = self._makers[name]
        if isinstance(maker, str) and name not in self._made:
            return maker
        return self[name].serialize()


def derivative_pieces(x: ca.SX, p: ca.SX, f: Any, g: ca.SX, outputs: list,
                      faces: TerrainFaces,
                      groups: Optional[Sequence[Sequence[int]]] = None) -> Pieces:
    """SX Functions from which :class:`NlpFunctions` assembles the NLP; `outputs` are the knot
    quantities a plan is read from (SX, possibly holding face placeholders); `groups`: the row
    indices of each constraint family (None: all rows as one)."""
    f = f if isinstance(f, ca.SX) else ca.SX(f)
    outputs = [o if isinstance(o, ca.SX) else ca.SX(o) for o in outputs]
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.shape[0])
    groups = [range(g.shape[0])] if groups is None else groups
    if not faces.deferred:
        return Pieces({
            "fg": ca.Function("nlp_fg", [x, p], [f, g]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g, constraint_jacobian(g, x, groups)],
                                  *_JAC_G),
            "grad_f": ca.Function("nlp_grad_f", [x, p], [f, ca.gradient(f, x)], *_GRAD_F),
            "hess_lag": lambda: ca.Function(
                "nlp_hess_l", [x, p, lam_f, lam_g],
                [ca.triu(lagrangian_hessian(x, lam_f, f, lam_g, g, groups))], *_HESS),
            "outputs": ca.Function("outputs", [x, p], outputs),
        })
    placeholders, pbar, (t, dt, ddt), (first, second), points = surrogates(faces.deferred)
    sub = lambda e, by: ca.substitute(e, placeholders, by)  # noqa: E731
    out: dict[str, Maker] = {
        "plain_g": ca.Function("nlp_plain_g", [x, p, t], [sub(g, t)]),
        "jac": ca.Function("nlp_jac_surrogate", [x, p, pbar, t, dt],
                           [sub(g, t), constraint_jacobian(sub(g, first), x, groups)]),
        "hess": lambda: ca.Function(
            "nlp_hess_surrogate", [x, p, lam_f, lam_g, pbar, t, dt, ddt],
            [ca.triu(lagrangian_hessian(x, lam_f, sub(f, second), lam_g, sub(g, second),
                                        groups))]),
        "points": ca.Function("sample_points", [x, p], [points]),
        "outputs": ca.Function("outputs_inner", [x, p, t], [sub(o, t) for o in outputs]),
    }
    # the paper's zero cost (and costs of forces or limb velocities) holds no terrain
    if ca.depends_on(f, placeholders):
        out["plain_f"] = ca.Function("nlp_plain_f", [x, p, t], [sub(f, t)])
        out["grad"] = ca.Function("nlp_grad_surrogate", [x, p, pbar, t, dt],
                                  [sub(f, t), ca.gradient(sub(f, first), x)])
    else:
        out["cost"] = ca.Function("nlp_cost", [x, p], [f, ca.gradient(f, x)])
    return Pieces(out)


def serialise(pieces: Pieces) -> dict[str, str]:
    """Every piece as text (the Hessian made first if it was not yet)."""
    return {name: pieces.serialised(name) for name in pieces.names()}


def deserialise(data: dict[str, str]) -> Pieces:
    """The pieces of a disk-cache entry, each deserialised on first use."""
    return Pieces(data)


class NlpFunctions:
    """f, g and their derivatives as nlpsol takes them (MX functions of x and p), assembled
    from :func:`derivative_pieces` and, for deferred faces, `batches` evaluated on `terrain`."""

    def __init__(self, pieces: Pieces, batches: list[FaceBatch], terrain: Terrain):
        self.pieces = pieces
        self.batches = list(batches)
        self.deferred = bool(batches)
        n_x, n_p = pieces["outputs"].size1_in(0), pieces["outputs"].size1_in(1)
        X, P = self.X, self.P = ca.MX.sym("x", n_x), ca.MX.sym("p", n_p)
        if not self.deferred:
            self.F, self.G = pieces["fg"](X, P)
            self._first = {name: pieces[name] for name in ("jac_g", "grad_f")}
            self._make_hessian = lambda: pieces["hess_lag"]
            self._hessian: Optional[ca.Function] = None
            self._outputs = pieces["outputs"]
            return
        n_g = pieces["plain_g"].size1_out(0)
        LF, LG = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", n_g)
        self._faces = FaceBatches(terrain, self.batches)
        self._evaluations = [FaceEvaluation(f"terrain_faces_{k}", self._faces, k)
                             for k in range(3)]
        P_ = pieces["points"](X, P)
        t0, = self._evaluations[0].call([P_])
        t1, dt1 = self._evaluations[1].call([P_])
        t2, dt2, ddt2 = self._evaluations[2].call([P_])
        self.G = pieces["plain_g"](X, P, t0)
        if "cost" in pieces:
            self.F, gradient = pieces["cost"](X, P)
            grad_f = [self.F, gradient]
        else:
            self.F = pieces["plain_f"](X, P, t0)
            grad_f = pieces["grad"](X, P, P_, t1, dt1)
        self._first = {
            "jac_g": ca.Function("nlp_jac_g", [X, P], pieces["jac"](X, P, P_, t1, dt1),
                                 *_JAC_G),
            "grad_f": ca.Function("nlp_grad_f", [X, P], grad_f, *_GRAD_F),
        }
        self._make_hessian = lambda: ca.Function(
            "nlp_hess_l", [X, P, LF, LG], [pieces["hess"](X, P, LF, LG, P_, t2, dt2, ddt2)],
            *_HESS)
        self._hessian = None
        self._outputs = ca.Function("outputs", [X, P], pieces["outputs"].call([X, P, t0]))

    def use_terrain(self, terrain: Terrain) -> None:
        """Evaluate the deferred faces on `terrain` from now on (one of the same structure key:
        the same window, other heights)."""
        if self.deferred and terrain is not self._faces.terrain:
            if terrain.structure_key() != self._faces.terrain.structure_key():
                raise ValueError("a terrain of another structure cannot reuse this NLP")
            self._faces.terrain = terrain
            self._faces.reset()

    def hessian(self) -> ca.Function:
        """(x, p, lam_f, lam_g) -> the upper triangle of the Lagrangian Hessian, made (or
        deserialised) on first use."""
        if self._hessian is None:
            self._hessian = self._make_hessian()
        return self._hessian

    def jacobian(self) -> ca.Function:
        """(x, p) -> (g, ∂g/∂x), the constraint Jacobian IPOPT uses."""
        return self._first["jac_g"]

    @property
    def options(self) -> dict[str, ca.Function]:
        """The derivative functions nlpsol takes: jac_g, grad_f and hess_lag."""
        return dict(self._first, hess_lag=self.hessian())

    def problem(self, hessian: bool = True) -> tuple[dict, dict]:
        """(nlp dict for nlpsol, extra nlpsol options); without the Hessian for an L-BFGS
        solver (`hessian` False)."""
        derivatives = self.options if hessian else dict(self._first)
        return ({"x": self.X, "p": self.P, "f": self.F, "g": self.G},
                dict(derivatives, no_nlp_grad=True, calc_lam_p=False))

    def outputs(self) -> ca.Function:
        """(x, p) -> the knot quantities of :func:`derivative_pieces`' `outputs`."""
        return self._outputs

    def constraints(self) -> ca.Function:
        """(x, p) -> g."""
        return ca.Function("constraints", [self.X, self.P], [self.G])
