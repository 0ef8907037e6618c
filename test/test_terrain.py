"""Terrain faces: smooth surface, conservative clearance envelope, gridded maps, bad maps."""
import numpy as np
import pytest

import dataclasses

from hopper_planner.errors import TerrainError
from hopper_planner.task import load_task
from hopper_planner.terrain import Block, FeatureTerrain, Gap, GridTerrain, Ridge, Slope
from hopper_planner.terrain import smooth
from hopper_planner.terrain.features import SmoothingOptions

SMOOTHING = SmoothingOptions(height_tolerance=0.005, wall_slope=5.0, floor_wall_slope=20.0,
                            floor_max_wall_run=0.05)
GRID = dataclasses.replace(load_task("obstacle").formulation.height_map, max_input_cells=4_000_000)


@pytest.mark.parametrize("width", [1e-4, 1e-2, 0.04])
def test_smooth_hinges_bracket_the_hinge_and_meet_it_far_away(width):
    x = np.linspace(-2.0, 2.0, 200001)
    hinge = np.maximum(0.0, x)
    assert np.all(smooth.hinge_lower(x, width) <= hinge + 1e-15)
    assert np.all(smooth.hinge_upper(x, width) >= hinge - 1e-15)
    far = np.abs(x) > 40 * width
    assert np.max(np.abs(smooth.hinge_upper(x, width) - hinge)[far]) < 1e-12
    assert np.max(np.abs(smooth.hinge_lower(x, width) - hinge)[far]) < 1e-8


def _dilated_sharp(terrain, points, dilation, n=81, reduce=np.max):
    """Brute-force max (or min) of the sharp terrain over a disk of radius `dilation`."""
    r = np.linspace(-dilation, dilation, n)
    dx, dy = np.meshgrid(r, r)
    inside = dx ** 2 + dy ** 2 <= dilation ** 2 + 1e-12
    offsets = np.stack([dx[inside], dy[inside]], -1)
    return reduce(terrain.height(points[:, None, :] + offsets[None, :, :]), axis=1)


FEATURES = [
    [Ridge("ridge", "y", 0.0, 0.2, 0.55)],
    [Gap("gap", "y", -0.5, 0.5, 3.0)],
    [Block("block", "x", 0.2, 0.6, 0.3)],
    [Ridge("ridge", "y", -0.8, 0.4, 0.2), Gap("gap", "y", 0.1, 0.6, 1.0),
     Block("block", "x", -0.3, 0.3, 0.15)],
    # finite extent: a box, a ridge segment, a square pit, a ramp of finite width, a descent
    [Block("block", "y", -0.4, 0.1, 0.5, x=(-0.3, 0.2))],
    [Ridge("ridge", "x", 0.1, 0.3, 0.4, y=(-1.0, 0.5))],
    [Gap("gap", "y", -0.3, 0.3, 1.5, x=(-0.4, 0.4))],
    [Slope("slope", "y", -0.5, 0.5, 0.7, x=(-0.2, 0.6)), Slope("slope", "x", 0.4, 0.9, -0.3)],
    [Gap("gap", "y", -0.2, 0.05, 2.0, x=(-0.1, 0.1))],  # narrower than its walls' run
    # a stepping stone: a 1 m tall block 0.3 m square standing in a 1 m deep pit
    [Gap("gap", "y", -0.8, 0.8, 1.0, x=(-0.6, 0.6)),
     Block("block", "y", -0.15, 0.15, 1.0, x=(-0.15, 0.15))],
]


@pytest.mark.parametrize("features", FEATURES)
@pytest.mark.parametrize("dilation", [0.04, 0.1, 0.45])
def test_feature_envelope_never_below_dilated_sharp_terrain(features, dilation):
    terrain = FeatureTerrain(0.0, features, SMOOTHING)
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(-1.2, 1.2, 3000), rng.uniform(-1.5, 1.5, 3000)])
    envelope = terrain.numeric("envelope", points, dilation)
    # (a smoothed clamp's tail may dip a few nanometres: the bound holds to 1 µm)
    assert np.all(envelope >= _dilated_sharp(terrain, points, dilation) - 1e-6)


def test_feature_surface_is_the_terrain_away_from_kinks():
    terrain = FeatureTerrain(0.25, FEATURES[3], SMOOTHING)
    y = np.linspace(-1.5, 1.5, 3001)
    points = np.column_stack([np.full_like(y, 0.9), y])
    run = 1.0 / SMOOTHING.wall_slope  # the gap's walls slope inside it over depth / wall_slope
    kinks = np.array([-1.0, -0.8, -0.6, 0.1, 0.1 + run, 0.6 - run, 0.6])
    walls = ((y > 0.1) & (y < 0.1 + run)) | ((y > 0.6 - run) & (y < 0.6))
    far = (np.min(np.abs(y[:, None] - kinks[None, :]), axis=1) > 0.1) & ~walls
    assert np.max(np.abs(terrain.numeric("surface", points) - terrain.height(points))[far]) < 1e-9


def test_ridge_profile_is_the_paper_triangle():
    terrain = FeatureTerrain(0.0, FEATURES[0], SMOOTHING)
    pts = np.array([[0.0, 0.0], [0.0, 0.05], [0.0, 0.1], [0.0, 0.3]])
    assert np.allclose(terrain.height(pts), [0.55, 0.275, 0.0, 0.0])


def _rough_grid(seed=1, shape=(60, 80), res=0.05):
    rng = np.random.default_rng(seed)
    heights = np.cumsum(np.cumsum(rng.normal(scale=0.01, size=shape), 0), 1) * 0.2
    heights[20:30, 30:50] += 0.4  # a box-shaped obstacle with vertical walls
    return GridTerrain(heights, res, (-2.0, -1.5), GRID)


@pytest.mark.parametrize("dilation", [0.04, 0.15])
def test_grid_envelope_never_below_dilated_bilinear_terrain(dilation):
    terrain = _rough_grid()
    x0, x1, y0, y1 = terrain.valid_extent()
    rng = np.random.default_rng(2)
    points = np.column_stack([rng.uniform(x0, x1, 2000), rng.uniform(y0, y1, 2000)])
    envelope = terrain.envelope(points, dilation)
    assert np.all(envelope >= _dilated_sharp(terrain, points, dilation, n=41) - 1e-9)


def test_grid_surface_is_exact_on_flat_ground_and_smooth_elsewhere():
    heights = np.zeros((40, 40))
    heights[:, 25:] = 0.3  # a step
    terrain = GridTerrain(heights, 0.05, (0.0, 0.0), GRID)
    flat = np.column_stack([np.linspace(0.3, 0.9, 50), np.full(50, 1.0)])
    assert np.max(np.abs(terrain.surface(flat))) < 1e-12
    top = np.column_stack([np.linspace(1.5, 1.7, 20), np.full(20, 1.0)])
    assert np.allclose(terrain.surface(top), 0.3, atol=1e-12)
    ramp = terrain.surface(np.column_stack([np.linspace(1.1, 1.4, 200), np.full(200, 1.0)]))
    assert np.all(np.diff(ramp) >= -1e-12)  # no ringing: the smoothing spline is monotone here


def test_grid_unknown_cells_filled_from_neighbours():
    heights = np.full((20, 20), 0.1)
    heights[5:8, 5:8] = np.nan
    terrain = GridTerrain(heights, 0.1, (0.0, 0.0), GRID)
    assert np.allclose(terrain.height(np.array([[0.6, 0.6]])), 0.1)
    assert terrain.unknown_fraction == pytest.approx(9 / 400)


@pytest.mark.parametrize("heights, message", [
    (np.zeros((0, 0)), "at least 4 x 4"),
    (np.zeros((3, 50)), "at least 4 x 4"),
    (np.full((10, 10), np.nan), "no known cell"),
    (np.where(np.arange(100).reshape(10, 10) % 3 == 0, 0.0, np.nan), "unknown"),
])
def test_bad_grids_are_rejected_with_a_reason(heights, message):
    with pytest.raises(TerrainError, match=message):
        GridTerrain(heights, 0.1, (0.0, 0.0), GRID)


def test_oversized_grid_rejected_and_large_grid_reduced():
    small = dataclasses.replace(GRID, max_cells=400, max_input_cells=10_000)
    with pytest.raises(TerrainError, match="limit"):
        GridTerrain(np.zeros((101, 100)), 0.01, (0.0, 0.0), small)
    terrain = GridTerrain(np.zeros((90, 90)), 0.01, (0.0, 0.0), small)
    assert terrain._factor() == 5  # 8100 cells block-reduced to at most 400 coefficients
    assert np.allclose(terrain.envelope(np.array([[0.4, 0.4]]), 0.05), 0.0)


def test_normal_frame_of_a_slope():
    import casadi as ca

    heights = np.tile(np.arange(30) * 0.05 * 0.5, (30, 1))  # z = 0.5 x
    terrain = GridTerrain(heights, 0.05, (0.0, 0.0), GRID)
    n, t1, t2 = terrain.normal_frame(ca.DM([0.7, 0.7]))
    n, t1, t2 = (np.asarray(v).ravel() for v in (n, t1, t2))
    assert np.allclose(n, np.array([-0.5, 0.0, 1.0]) / np.sqrt(1.25), atol=1e-9)
    assert np.allclose([n @ t1, n @ t2, t1 @ t2], 0.0, atol=1e-12)
    assert np.allclose([np.linalg.norm(t1), np.linalg.norm(t2)], 1.0)


GAPS = load_task("obstacle").formulation.gap_detection


def _sampled(features, res=0.02):
    terrain = FeatureTerrain(0.0, features, SMOOTHING)
    xs, ys = np.arange(-0.6, 0.6 + 1e-9, res), np.arange(-2.2, 1.7 + 1e-9, res)
    gx, gy = np.meshgrid(xs, ys)
    return GridTerrain(terrain.height(np.stack([gx, gy], -1)), res, (xs[0], ys[0]), GRID, GAPS)


def test_stepping_stones_split_a_pit_into_gaps_and_a_wide_valley_is_none():
    stones = [Gap("gap", "y", 0.5, 2.9, 1.0, x=(-0.6, 0.6))] + [
        Block("block", "y", a, a + 0.3, 1.0, x=(-0.15, 0.15)) for a in (0.95, 1.55, 2.15)]
    terrain = FeatureTerrain(0.0, stones, SMOOTHING, GAPS)
    bands = terrain.gaps_along(np.array([0.0, 0.0]), np.array([0.0, 3.6]))
    expected = [(0.5, 0.95), (1.25, 1.55), (1.85, 2.15), (2.45, 2.9)]
    assert len(bands) == 4
    for band, (a, b) in zip(bands, expected):  # edges within one sampling step, outside the gap
        assert a - 0.011 <= band.start <= a + 1e-9 and b - 1e-9 <= band.end <= b + 0.011
    beside = terrain.gaps_along(np.array([1.0, 0.0]), np.array([1.0, 3.6]))  # past the pit
    assert beside == []
    valley = FeatureTerrain(0.0, [Gap("gap", "y", 0.5, 2.5, 1.0)], SMOOTHING, GAPS)
    assert valley.gaps_along(np.array([0.0, 0.0]), np.array([0.0, 3.0])) == []


def test_gaps_are_found_on_a_gridded_map_along_the_way():
    grid = _sampled(FEATURES[1])  # the paper's gap: -0.5 < y < 0.5, 3 m deep
    (band,) = grid.gaps_along(np.array([0.0, -1.4]), np.array([0.0, 0.9]))
    assert band.direction == pytest.approx((0.0, 1.0))
    assert band.start == pytest.approx(-0.5, abs=0.03) and band.end == pytest.approx(0.5, abs=0.03)
    (back,) = grid.gaps_along(np.array([0.0, 0.9]), np.array([0.0, -1.4]))
    assert back.direction == pytest.approx((0.0, -1.0))
    assert back.start == pytest.approx(-0.5, abs=0.03) and back.end == pytest.approx(0.5, abs=0.03)
    assert grid.gaps_along(np.array([0.0, -2.0]), np.array([0.0, -1.0])) == []
    assert _sampled(FEATURES[0]).gaps_along(np.array([0.0, -1.4]), np.array([0.0, 0.9])) == []


def test_finite_features_have_the_documented_heights():
    box = FeatureTerrain(0.1, [Block("block", "y", 1.0, 2.0, 0.5, x=(-0.5, 0.5))], SMOOTHING)
    pts = np.array([[0.0, 1.5], [0.6, 1.5], [0.0, 0.9], [-0.5, 1.0], [0.0, 2.1]])
    assert np.allclose(box.height(pts), [0.6, 0.1, 0.1, 0.6, 0.1])
    ramp = FeatureTerrain(0.0, [Slope("slope", "y", 0.0, 1.0, 0.7)], SMOOTHING)
    assert np.allclose(ramp.height(np.array([[3.0, -0.5], [3.0, 0.5], [3.0, 2.0]])), [0, 0.35, 0.7])
    pit = FeatureTerrain(0.0, [Gap("gap", "x", 0.0, 1.0, 2.0, y=(0.0, 1.0))], SMOOTHING)
    assert np.allclose(pit.height(np.array([[0.5, 0.5], [0.5, 1.5], [1.5, 0.5]])), [-2, 0, 0])


def test_a_slope_surface_has_the_slope_normal():
    import casadi as ca

    terrain = FeatureTerrain(0.0, [Slope("slope", "y", 0.0, 1.0, 0.7, x=(-1.0, 1.0))], SMOOTHING)
    n, t1, t2 = terrain.normal_frame(ca.DM([[0.0], [0.5]]))
    n = np.asarray(n).ravel()
    assert np.allclose(n, np.array([0.0, -0.7, 1.0]) / np.sqrt(1.49), atol=1e-6)
    assert abs(float(terrain.numeric("surface", np.array([[0.0, 0.5]]))[0]) - 0.35) < 1e-6


@pytest.mark.parametrize("features", FEATURES)
@pytest.mark.parametrize("dilation", [0.02, 0.1, 0.3])
def test_feature_floor_never_above_the_dilated_sharp_minimum(features, dilation):
    """The floor (the landing condition's lower bound) is below the sharp terrain's minimum
    over the disk, for finite features too (1 µm for the smoothed clamps' tails)."""
    terrain = FeatureTerrain(0.0, features, SMOOTHING)
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(-1.2, 1.2, 1500), rng.uniform(-1.5, 1.5, 1500)])
    floor = terrain.numeric("floor", points, dilation)
    assert np.all(floor <= _dilated_sharp(terrain, points, dilation, n=41, reduce=np.min) + 1e-6)


def test_a_tall_narrow_stone_keeps_a_landable_top():
    """A 1 m stone 0.3 m square (its top level with the ground around the pit, at 0): its floor
    reaches the top over the middle of the stone for a
    touchdown-sized disk (walls in the floor run at most floor_max_wall_run), where gentle
    1 m / 5 walls would leave no point of the top at full height."""
    terrain = FeatureTerrain(0.0, FEATURES[-1], SMOOTHING)
    d = 0.03
    top = np.array([[x, y] for x in np.linspace(-0.04, 0.04, 5) for y in np.linspace(-0.04, 0.04, 5)])
    assert np.all(terrain.numeric("floor", top, d) >= -2 * SMOOTHING.height_tolerance)
    assert np.all(terrain.numeric("envelope", top, d) <= 2 * SMOOTHING.height_tolerance)
    gentle = FeatureTerrain(0.0, FEATURES[-1], dataclasses.replace(SMOOTHING, floor_max_wall_run=1.0))
    assert np.all(gentle.numeric("floor", top, d) < -0.5)


@pytest.mark.parametrize("features", FEATURES)
def test_symbolic_dilation_gives_the_numeric_envelope(features):
    """The clearance passes the dilation as an expression of the motion: the envelope of a
    CasADi dilation row equals the envelope at each number."""
    import casadi as ca

    terrain = FeatureTerrain(0.0, features, SMOOTHING)
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-1, 1, 50), rng.uniform(-1.2, 1.2, 50)])
    d = rng.uniform(0.0, 0.6, 50)
    xy, dil = ca.SX.sym("xy", 2, 50), ca.SX.sym("d", 1, 50)
    f = ca.Function("e", [xy, dil], [terrain.envelope(xy, dil)])
    symbolic = np.asarray(f(points.T, d[None, :])).ravel()
    numeric = np.array([terrain.numeric("envelope", p[None], di)[0] for p, di in zip(points, d)])
    assert np.allclose(symbolic, numeric, atol=1e-12)


def test_grid_envelope_with_a_dilation_row_is_never_below_the_dilated_terrain():
    import casadi as ca

    terrain = _rough_grid()
    x0, x1, y0, y1 = terrain.valid_extent()
    rng = np.random.default_rng(4)
    points = np.column_stack([rng.uniform(x0, x1, 300), rng.uniform(y0, y1, 300)])
    d = rng.uniform(0.0, 0.8, 300)
    xy, dil = ca.SX.sym("xy", 2, 300), ca.SX.sym("d", 1, 300)
    values = np.asarray(ca.Function("e", [xy, dil], [terrain.envelope(xy, dil)])(
        points.T, d[None, :])).ravel()
    truth = np.array([_dilated_sharp(terrain, p[None], di, n=31)[0] for p, di in zip(points, d)])
    assert np.all(values >= truth - 1e-9)


def test_section_along_an_offset_diagonal_way_finds_each_climb_largest_first():
    """The way from (1, -0.5) to (2.2, 1.1) (2 m long, not from the origin, not along an axis)
    over a 0.1 m then a 0.3 m block (along y): samples on the segment, two climbs with the
    blocks' rises where the way meets their walls, the larger first; a slope of 0.5 along y
    is measured as such by the section's central differences."""
    from hopper_planner.schema import merge
    from hopper_planner.task import task_from_dict
    from hopper_planner.resources import load_yaml, task_path
    from hopper_planner.terrain.section import _slope, section

    data = merge(load_yaml(task_path("obstacle")), {
        "initial": {"com": [1.0, -0.5, 1.1]}, "goal": {"com": [2.2, 1.1, 1.5]},
        "terrain": {"ground_height": 0.0, "features": [
            {"type": "block", "axis": "y", "start": 0.0, "end": 5.0, "height": 0.1},
            {"type": "block", "axis": "y", "start": 0.6, "end": 5.0, "height": 0.3}]}})
    task = task_from_dict(data, name="offset")
    way = section(task, 0.01)
    assert np.isclose(way.s[-1], 2.0)
    assert np.allclose(way.xy(np.array([0.0, 2.0])), [[1.0, -0.5], [2.2, 1.1]])
    climbs = way.climbs()
    assert [round(c[0], 3) for c in climbs] == [0.3, 0.1]
    wall_s = [(0.6 + 0.5) / 0.8, (0.0 + 0.5) / 0.8]  # where the way's y meets each wall
    for (rise, s_from, s_to), s_wall in zip(climbs, wall_s):
        assert s_from < s_wall < s_to and s_to - s_from < 0.3
    ramp = FeatureTerrain(0.0, [Slope("slope", "y", 0.0, 2.0, 1.0)], SMOOTHING)
    assert np.allclose(_slope(ramp, np.array([[0.3, 1.0], [-2.0, 0.7]]), 0.01), 0.5)
