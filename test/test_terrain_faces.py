"""Batched terrain faces: the numpy B-splines agree with CasADi's, flat regions cost no spline
evaluation, and the NLP built on Taylor surrogates has the exact derivatives of the inline one."""
import dataclasses

import casadi as ca
import numpy as np
import pytest

from hopper_planner.formulation import Formulation
from hopper_planner.initial_guess import build_initial_guess
from hopper_planner.task import load_task, with_schedule
from hopper_planner.terrain import GridTerrain
from hopper_planner.terrain.features import FeatureTerrain, feature_from_dict
from hopper_planner.terrain import bspline

GRID = dataclasses.replace(load_task("obstacle").formulation.height_map, max_input_cells=4_000_000)


def _rough_map(seed: int = 3, shape=(40, 50)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    heights = np.zeros(shape)
    heights[10:25, 20:32] = rng.uniform(0.1, 0.4, (15, 12))
    return heights


def _casadi_derivatives(fun: ca.Function, points: np.ndarray):
    sym = ca.MX.sym("p", points.shape[1])
    value = fun(sym)
    both = ca.Function("d", [sym], [ca.jacobian(value, sym), ca.hessian(value, sym)[0]])
    jac, hess = zip(*[(np.asarray(j).ravel(), np.asarray(h)) for j, h in (both(p) for p in points)])
    return np.array(jac), np.array(hess)


@pytest.mark.parametrize("kind", ["surface", "envelope", "floor"])
def test_numpy_splines_match_casadi_bspline_with_derivatives(kind):
    terrain = GridTerrain(_rough_map(), 0.05, (-1.0, -0.5), GRID)
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = terrain.valid_extent()
    points = np.column_stack([rng.uniform(x0, x1, 60), rng.uniform(y0, y1, 60)])
    if kind != "surface":
        points = np.column_stack([points, rng.uniform(0.0, GRID.max_dilation, 60)])
    value, jac, hess = terrain.face_derivatives(kind, points, 2)
    reference = np.asarray(terrain._spline(kind).map(60)(points.T)).ravel()
    ref_jac, ref_hess = _casadi_derivatives(terrain._spline(kind), points)
    scale = np.abs(ref_hess).max()
    assert np.max(np.abs(value[:, 0] - reference)) < 1e-12
    assert np.max(np.abs(jac[:, 0, :] - ref_jac)) < 1e-10
    assert np.max(np.abs(hess[:, 0] - ref_hess)) < 1e-10 * max(1.0, scale)


def test_surface_gradient_face_is_the_surface_derivative():
    terrain = GridTerrain(_rough_map(), 0.05, (-1.0, -0.5), GRID)
    points = np.array([[0.1234, 0.3171], [0.2617, 0.1122], [0.4139, 0.5281]])  # off the knots
    value, jac, hess = terrain.face_derivatives("surface_gradient", points, 2)
    s_value, s_jac, s_hess = terrain.face_derivatives("surface", points, 2)
    assert np.allclose(value, s_jac[:, 0, :], atol=1e-12)
    assert np.allclose(jac, s_hess[:, 0], atol=1e-10)
    # third derivatives by central differences of the Hessian
    h = 1e-5
    for a in range(2):
        step = np.zeros(2)
        step[a] = h
        up = terrain.face_derivatives("surface", points + step, 2)[2][:, 0]
        down = terrain.face_derivatives("surface", points - step, 2)[2][:, 0]
        assert np.allclose(hess[:, :, :, a], (up - down) / (2 * h), atol=1e-4)


def test_flat_regions_cost_no_spline_evaluation(monkeypatch):
    heights = np.zeros((60, 60))
    heights[40:45, 40:45] = 0.3                       # one block far from the points
    terrain = GridTerrain(heights, 0.05, (0.0, 0.0), GRID)
    evaluated = []
    real = bspline.TensorSpline._evaluate
    monkeypatch.setattr(bspline.TensorSpline, "_evaluate",
                        lambda self, points, orders: evaluated.append(len(points))
                        or real(self, points, orders))
    flat = np.array([[0.5, 0.5, 0.05], [0.8, 1.0, 0.1], [1.2, 0.4, 0.2]])
    value, jac, hess = terrain.face_derivatives("envelope", flat, 2)
    assert evaluated == []                            # no spline was evaluated
    assert np.all(value == 0.0) and np.all(jac == 0.0) and np.all(hess == 0.0)
    near = np.array([[1.98, 2.1]])                    # at the block's wall
    value, _, _ = terrain.face_derivatives("surface", np.vstack([flat[:, :2], near]), 2)
    assert evaluated == [1]                           # that one point alone
    assert 0.0 < value[3, 0] < 0.3 and np.all(value[:3, 0] == 0.0)


class _InlineGrid(GridTerrain):
    """The same map, its faces written into the SX graph (the reference derivatives)."""

    def batched_faces(self) -> bool:
        return False


def _whole_graph_derivatives(form, task, seed: int):
    """At the task's guess perturbed by 0.01 (seeded): x0, p0, random multipliers λ, and the
    Jacobian of the whole g and the upper triangle of ∇²(λᵀg), each differentiated at once (the
    reference for the solver's pieces)."""
    x, p, g = form.variables.vector(), form.parameter_vector(), form.constraints.vector()
    rng = np.random.default_rng(seed)
    x0 = build_initial_guess(form, task) + 0.01 * rng.standard_normal(form.variables.size)
    p0 = form.parameter_values(task)
    lam = rng.standard_normal(g.shape[0])
    jac = ca.Function("j", [x, p], [ca.jacobian(g, x)])(x0, p0)
    hess = ca.Function("h", [x, p], [ca.triu(ca.hessian(ca.dot(ca.DM(lam), g), x)[0])])(x0, p0)
    return x0, p0, lam, jac, hess


def _assert_same_nlp(batched, inline):
    """The batched NLP's g, Jacobian and Lagrangian Hessian equal the inline one's at a
    perturbed guess."""
    fb, fi = Formulation(batched), Formulation(inline)
    assert fb.functions.deferred and not fi.functions.deferred
    x0, p0, lam, reference_jac, reference_hess = _whole_graph_derivatives(fi, inline, seed=1)
    x, p, g = fi.variables.vector(), fi.parameter_vector(), fi.constraints.vector()
    g_b, jac_b = fb.functions.options["jac_g"](x0, p0)
    hess_b = fb.functions.options["hess_lag"](x0, p0, 1.0, lam)
    g_ref = ca.Function("g", [x, p], [g])(x0, p0)
    assert np.max(np.abs(np.asarray(g_b - g_ref))) < 1e-10
    assert np.max(np.abs(np.asarray(ca.densify(jac_b - reference_jac)))) < 1e-8
    assert np.max(np.abs(np.asarray(ca.densify(hess_b - reference_hess)))) < 1e-7
    assert np.abs(np.asarray(ca.densify(reference_hess))).max() > 1.0   # the terms are there


def test_batched_nlp_has_the_inline_nlps_constraints_jacobian_and_hessian():
    task = with_schedule(load_task("obstacle"), 2, 6)
    ys, xs = np.mgrid[-2.0:2.0001:0.05, -0.8:0.8001:0.05]
    heights = np.asarray(task.terrain.height(np.stack([xs, ys], -1)))
    origin = (-0.8, -2.0)
    _assert_same_nlp(task.replace(terrain=GridTerrain(heights, 0.05, origin, GRID)),
                     task.replace(terrain=_InlineGrid(heights, 0.05, origin, GRID)))


class _InlineFeatures(FeatureTerrain):
    """The same features, written into the SX graph."""

    def batched_faces(self) -> bool:
        return False


FEATURES = [
    {"type": "block", "axis": "y", "start": 0.3, "end": 0.9, "height": 0.2, "x": [-0.2, 0.3]},
    {"type": "slope", "axis": "y", "start": 0.9, "end": 1.5, "height": 0.3},
    {"type": "ridge", "axis": "x", "center": 0.1, "span": 0.1, "height": 0.15},
]


def test_batched_analytic_features_have_the_inline_derivatives():
    """Analytic features evaluated in one mapped call per face kind (terrain/base.py) give the
    NLP the derivatives of the features written inline — values, Jacobian, Hessian."""
    task = with_schedule(load_task("obstacle"), 2, 6)
    terrain = task.terrain
    features = [feature_from_dict(f, "f") for f in FEATURES]
    make = lambda cls: cls(0.0, features, terrain.smoothing, terrain.gap_detection)  # noqa: E731
    _assert_same_nlp(task.replace(terrain=make(FeatureTerrain)),
                     task.replace(terrain=make(_InlineFeatures)))


@pytest.mark.parametrize("kind", ["surface", "surface_gradient", "envelope", "floor"])
def test_analytic_face_derivatives_match_finite_differences(kind):
    terrain = load_task("obstacle").terrain
    terrain = FeatureTerrain(0.0, [feature_from_dict(f, "f") for f in FEATURES],
                             terrain.smoothing, terrain.gap_detection)
    rng = np.random.default_rng(4)
    w = 2 if kind.startswith("surface") else 3
    points = np.column_stack([rng.uniform(-0.4, 0.4, 30), rng.uniform(0.2, 1.6, 30)]
                             + ([rng.uniform(0.02, 0.3, 30)] if w == 3 else []))
    value, jac, hess = terrain.face_derivatives(kind, points, 2)
    if kind == "surface":
        assert np.allclose(value[:, 0], terrain.numeric("surface", points), atol=1e-12)
    h = 1e-6
    for a in range(w):
        step = np.zeros(w)
        step[a] = h
        up, j_up, _ = terrain.face_derivatives(kind, points + step, 2)
        down, j_down, _ = terrain.face_derivatives(kind, points - step, 2)
        assert np.allclose(jac[:, :, a], (up - down) / (2 * h), atol=1e-5)
        assert np.allclose(hess[:, :, :, a], (j_up - j_down) / (2 * h), atol=1e-3)


def test_uniform_cubic_closed_form_equals_cox_de_boor():
    knots = -0.3 + 0.05 * np.arange(14)
    x = np.random.default_rng(2).uniform(-0.2, 0.3, 200)
    span_a, fast = bspline._uniform_cubic(knots, x, 3)
    span_b, general = bspline.basis_derivatives(knots, 3, x, 3)
    assert np.array_equal(span_a, span_b)
    assert np.allclose(fast, general, rtol=1e-10, atol=1e-9)


def test_family_wise_derivatives_equal_the_whole_graphs():
    """derivatives.py differentiates each constraint family's rows alone (Jacobian and
    Lagrangian Hessian) and puts them back in g's row order: at a perturbed guess they equal
    one Jacobian / Hessian of the whole g (inline faces: the pieces are the solver's own), with
    rows of many families and a non-trivial order (the families interleave by knot)."""
    task = with_schedule(load_task("obstacle"), 2, 6)
    terrain = task.terrain
    inline = task.replace(terrain=_InlineFeatures(0.0, [feature_from_dict(f, "f") for f in
                                                        FEATURES], terrain.smoothing,
                                                  terrain.gap_detection))
    form = Formulation(inline)
    assert not form.functions.deferred
    groups = form.constraints.groups()
    assert len(groups) > 5 and any(rows != list(range(rows[0], rows[-1] + 1)) for rows in groups)
    x0, p0, lam, jac, hess = _whole_graph_derivatives(form, inline, seed=5)
    _, jac_pieces = form.functions.options["jac_g"](x0, p0)
    hess_pieces = form.functions.options["hess_lag"](x0, p0, 0.0, lam)
    assert np.abs(np.asarray(ca.densify(jac))).max() > 1.0
    assert np.max(np.abs(np.asarray(ca.densify(jac_pieces - jac)))) < 1e-10
    assert np.max(np.abs(np.asarray(ca.densify(hess_pieces - hess)))) < 1e-7
