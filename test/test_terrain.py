"""Terrain faces: smooth surface, conservative clearance envelope, gridded maps, bad maps."""
import numpy as np
import pytest

import dataclasses

from hypothesis import given, settings
from hypothesis import strategies as st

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


# a stepping stone: a 1 m tall block 0.3 m square standing in a 1 m deep pit
STONE = [Gap("gap", "y", -0.8, 0.8, 1.0, x=(-0.6, 0.6)),
         Block("block", "y", -0.15, 0.15, 1.0, x=(-0.15, 0.15))]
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
    STONE,
    # the envelope's grouped terms: touching blocks (one group), disjoint ones, two stones in
    # a pit (one taller than the pit is deep), a stone across the pit's edge (not inside it)
    [Block("block", "y", -0.3, 0.0, 0.5), Block("block", "y", 0.0, 0.3, 0.2)],
    [Block("block", "x", -0.9, -0.5, 0.3), Ridge("ridge", "x", 0.3, 0.3, 0.4),
     Block("block", "y", 0.8, 1.0, 0.6, x=(-0.2, 0.2))],
    [Gap("gap", "y", -0.9, 0.9, 1.0, x=(-0.6, 0.6)),
     Block("block", "y", -0.6, -0.3, 1.0, x=(-0.15, 0.15)),
     Block("block", "y", 0.3, 0.6, 1.2, x=(-0.15, 0.15))],
    [Gap("gap", "y", -0.5, 0.5, 1.0), Block("block", "y", 0.3, 0.7, 1.0)],
    # a stone on a descent: the slope drops by less than its height before its end
    [Slope("slope", "y", -1.0, 1.0, -1.0), Block("block", "y", -0.6, -0.3, 0.8, x=(-0.2, 0.2))],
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


def test_stepping_stones_in_a_pit_leave_the_envelope_at_the_ground():
    """Three 1 m stones 0.3 m square, 0.3 m apart, in a 1 m pit, their tops level with the
    ground: the sharp terrain never rises above 0, and for the body's dilations (its 0.35 m
    sphere plus its travel) the envelope over the pit and the stones stays within
    height_tolerance of that — the stones stand only where the pit has dropped, and never
    two under one point. Summed feature by feature it was 1 m over the pit (the nearest
    stone's +1 without the pit's -1) and 1.5-3 m over the stones: no stance could clear it."""
    stones = [Block("block", "y", y, y + 0.3, 1.0, x=(-0.15, 0.15)) for y in (0.95, 1.55, 2.15)]
    terrain = FeatureTerrain(0.0, [Gap("gap", "y", 0.5, 2.9, 1.0, x=(-0.6, 0.6))] + stones,
                             SMOOTHING)
    points = np.column_stack([np.zeros(50), np.linspace(0.3, 3.1, 50)])
    for d in (0.35, 0.45, 0.6):
        envelope = terrain.numeric("envelope", points, d)
        assert np.all(envelope <= SMOOTHING.height_tolerance), (d, envelope.max())
        assert np.all(envelope >= _dilated_sharp(terrain, points, d) - 1e-6)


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


def test_disk_bounds_are_the_largest_cell_meeting_each_disk():
    """Step 1 of the grid envelope (terrain/grid_envelope.py), against brute force: at every
    node, for several radii at once (they share their row filters), the largest value of the
    cells meeting the disk — cell i spans nodes i..i+1, edge cells repeated beyond the map.
    The envelope tests above keep a margin; a disk one cell too narrow passes them, not this."""
    from hopper_planner.terrain.grid_envelope import disk_bounds

    rng = np.random.default_rng(4)
    cells = rng.normal(size=(9, 12))
    radii = [0.0, 0.8, 1.0, 2.3, 3.5]
    pad = 5
    padded = np.pad(cells, pad, mode="edge")
    for radius, got in zip(radii, disk_bounds(cells, radii)):
        expect = np.full((cells.shape[0] + 1, cells.shape[1] + 1), -np.inf)
        rows, cols = np.indices(padded.shape) - pad
        for q in np.ndindex(*expect.shape):
            gaps = [np.maximum(np.maximum(a, -a - 1), 0)  # cells between node and cell, per axis
                    for a in (rows - q[0], cols - q[1])]
            expect[q] = padded[gaps[0] ** 2 + gaps[1] ** 2 <= radius ** 2].max()
        assert np.array_equal(got, expect), radius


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
    assert terrain.lattice().down == 5  # 8100 cells block-reduced to at most 400 coefficients
    assert np.allclose(terrain.envelope(np.array([[0.4, 0.4]]), 0.05), 0.0)


def test_coarse_maps_get_a_finer_spline_lattice_within_the_cell_limit():
    coarse = GridTerrain(np.zeros((30, 40)), 0.1, (0.0, 0.0), GRID)
    assert coarse.lattice().up == 4 and coarse.coarse_resolution == pytest.approx(0.025)
    assert coarse.lattice().shape == (29 * 4 + 1, 39 * 4 + 1)
    limited = GridTerrain(np.zeros((30, 40)), 0.1, (0.0, 0.0),
                          dataclasses.replace(GRID, max_cells=10_000))
    assert limited.lattice().up == 2     # 4 x 4 per cell would be 18,213 coefficients
    fine = GridTerrain(np.zeros((30, 40)), 0.02, (0.0, 0.0), GRID)
    assert fine.lattice().up == 1 and fine.lattice().down == 1


def test_envelope_is_far_tighter_than_square_max_filters_at_a_ridge():
    """The envelope's reach beyond the dilation at a ridge: about a map cell and 2.7 lattice
    spacings (terrain/grid_envelope.py), not the 5-8 cells of square max filters."""
    ys, xs = np.mgrid[-1.5:1.5001:0.1, -1.0:1.0001:0.1]
    heights = np.maximum(0.0, 0.55 * (1.0 - np.abs(ys) / 0.1))      # the obstacle task's ridge
    terrain = GridTerrain(heights, 0.1, (-1.0, -1.5), GRID)
    y = np.linspace(-1.0, 1.0, 2001)
    points = np.column_stack([np.zeros_like(y), y])
    d = 0.05
    above = y[terrain.envelope(points, d) > 0.01]
    # the sharp (bilinear) ridge reaches 1 cm within |y| < 0.1 - 0.002; dilated by d: + d
    assert above.max() < 0.1 + d + terrain.envelope_reach() + 0.02
    assert above.max() < 0.35                        # square max filters: 0.84 m here


def test_noise_level_is_estimated_from_the_map():
    rng = np.random.default_rng(4)
    ys, xs = np.mgrid[0:3:0.05, 0:2:0.05]
    slope = 0.3 * xs + 0.1 * ys
    slope[:, 20:] += 0.25                            # a step: few cells, no noise
    clean = GridTerrain(slope, 0.05, (0.0, 0.0), GRID)
    assert clean.noise_level() < 1e-9 and not clean.is_noisy()
    for sigma in (0.005, 0.01, 0.02):
        noisy = GridTerrain(slope + rng.normal(0.0, sigma, slope.shape), 0.05, (0.0, 0.0), GRID)
        assert noisy.noise_level() == pytest.approx(sigma, rel=0.15)
        assert noisy.is_noisy()


def test_a_noisy_maps_surface_keeps_its_steps_where_they_are():
    rng = np.random.default_rng(6)
    ys, xs = np.mgrid[0:4:0.1, 0:3:0.1]
    truth = np.where(ys >= 2.0, 0.3, 0.0)
    noisy = GridTerrain(truth + rng.normal(0.0, 0.01, truth.shape), 0.1, (0.0, 0.0), GRID)
    assert noisy.is_noisy()
    x = np.linspace(0.5, 2.5, 50)
    for y, height in ((1.7, 0.0), (2.3, 0.3)):        # three cells from the edge
        surface = noisy.surface(np.column_stack([x, np.full_like(x, y)]))
        assert np.max(np.abs(surface - height)) < 0.01


def test_noisy_maps_get_a_denoised_surface_and_a_noise_allowance():
    rng = np.random.default_rng(5)
    flat = np.zeros((60, 60))
    noisy = GridTerrain(flat + rng.normal(0.0, 0.01, flat.shape), 0.05, (0.0, 0.0), GRID)
    points = rng.uniform(0.5, 2.4, (500, 2))
    assert np.std(noisy.surface(points)) < 0.0025   # the foot lands on the ground, not the noise
    assert noisy.landing_allowance(0.0) == pytest.approx(
        GRID.noise_allowance * noisy.noise_level())
    clean = GridTerrain(flat, 0.05, (0.0, 0.0), GRID)
    assert clean.landing_allowance(0.0) == 0.0
    assert clean.landing_allowance(0.5) == pytest.approx(0.5 * clean.envelope_reach())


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
    terrain = FeatureTerrain(0.0, STONE, SMOOTHING)
    d = 0.03
    top = np.array([[x, y] for x in np.linspace(-0.04, 0.04, 5) for y in np.linspace(-0.04, 0.04, 5)])
    assert np.all(terrain.numeric("floor", top, d) >= -2 * SMOOTHING.height_tolerance)
    assert np.all(terrain.numeric("envelope", top, d) <= 2 * SMOOTHING.height_tolerance)
    gentle = FeatureTerrain(0.0, STONE, dataclasses.replace(SMOOTHING, floor_max_wall_run=1.0))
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


@st.composite
def random_maps(draw):
    """Random sensed maps: a resolution, steps and blocks of random heights, noise."""
    res = draw(st.sampled_from([0.02, 0.05, 0.1]))
    rows, cols = draw(st.integers(8, 24)), draw(st.integers(8, 24))
    seed = draw(st.integers(0, 2 ** 16))
    rng = np.random.default_rng(seed)
    heights = np.zeros((rows, cols))
    for _ in range(draw(st.integers(1, 4))):
        r0, c0 = rng.integers(0, rows - 2), rng.integers(0, cols - 2)
        heights[r0:r0 + rng.integers(1, 6), c0:c0 + rng.integers(1, 6)] += rng.uniform(-0.5, 0.8)
    heights += rng.normal(0.0, draw(st.sampled_from([0.0, 0.005, 0.02])), heights.shape)
    return GridTerrain(heights, res, (float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))), GRID)


class _CellExtreme:
    """A map read as its cells' highest (or lowest) corners — the envelope's stated premise
    (terrain/grid_envelope.py), stronger than the bilinear interpolation."""

    def __init__(self, terrain, reduce):
        self.t, self.reduce = terrain, reduce

    def height(self, xy):
        t = self.t
        rows, cols = t.shape
        fx = np.clip((xy[..., 0] - t.origin[0]) / t.resolution, 0.0, cols - 1.0)
        fy = np.clip((xy[..., 1] - t.origin[1]) / t.resolution, 0.0, rows - 1.0)
        ix = np.minimum(np.floor(fx).astype(int), cols - 2)
        iy = np.minimum(np.floor(fy).astype(int), rows - 2)
        h = t.filled
        corners = [h[iy, ix], h[iy, ix + 1], h[iy + 1, ix], h[iy + 1, ix + 1]]
        return self.reduce(np.stack(corners), axis=0)


@settings(max_examples=40, deadline=None, derandomize=True, database=None)
@given(terrain=random_maps(), dilation=st.floats(0.0, 0.6), seed=st.integers(0, 1000))
def test_envelope_and_floor_bound_the_dilated_map_on_fine_samples(terrain, dilation, seed):
    """Hypothesis: on random maps, at random points and dilations (between the dilation
    spline's knots too), the envelope is never below the highest cell corner within the disk
    (so never below the bilinear map either) and the floor never above the lowest — sampled
    finely (41 x 41 offsets per disk)."""
    x0, x1, y0, y1 = terrain.valid_extent()
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(x0, x1, 60), rng.uniform(y0, y1, 60)])
    d = max(dilation, 1e-3)
    highest = _dilated_sharp(_CellExtreme(terrain, np.max), points, d, n=41)
    lowest = _dilated_sharp(_CellExtreme(terrain, np.min), points, d, n=41, reduce=np.min)
    assert np.all(terrain.envelope(points, d) >= highest - 1e-9)
    assert np.all(terrain.floor(points, d) <= lowest + 1e-9)


@settings(max_examples=30, deadline=None, derandomize=True, database=None)
@given(terrain=random_maps(), level=st.integers(0, 12), seed=st.integers(0, 1000))
def test_each_envelope_level_alone_bounds_its_dilation(terrain, level, seed):
    """The spatial construction without the dilation spline's slack: level l's 2-D spline is
    never below the highest cell corner within its dilation (knot l + 3) on fine samples, and
    the floor's never above the lowest."""
    from hopper_planner.terrain.bspline import TensorSpline

    knots = terrain.dilation_knots()
    level = min(level, len(knots) - 4)
    d = knots[level + 3]
    grid = terrain.lattice()
    kx = np.array(terrain._knots(grid.shape[1], grid.origin[0]))
    ky = np.array(terrain._knots(grid.shape[0], grid.origin[1]))
    x0, x1, y0, y1 = terrain.valid_extent()
    rng = np.random.default_rng(seed)
    points = np.column_stack([rng.uniform(x0, x1, 80), rng.uniform(y0, y1, 80)])
    for kind, reduce in (("envelope", np.max), ("floor", np.min)):
        coeffs = terrain.envelope_coefficients(kind)[:, :, level]
        spline = TensorSpline((kx, ky), (3, 3), coeffs.T.copy())
        target = _dilated_sharp(_CellExtreme(terrain, reduce), points, d, n=41, reduce=reduce)
        sign = 1.0 if kind == "envelope" else -1.0
        assert np.all(sign * (spline(points) - target) >= -1e-9), kind


def test_terrain_change_is_the_largest_height_change_inside_the_request_window_only():
    """The map policy's measure: a change outside the cropped window is no change; inside it
    is the largest |dh|; a cell that became unknown, or another window shape, is infinite."""
    from hopper_planner.terrain.height_map import HeightGrid, same_grid, terrain_change

    heights = np.zeros((101, 41))  # y from -2 to 2, x from -0.8 to 0.8, 4 cm cells
    old = HeightGrid(heights, 0.04, (-0.8, -2.0))
    points = np.array([[0.0, -1.0], [0.0, -0.5]])  # window: y in [-1.5, 0] with 0.5 m margins
    far = heights.copy()
    far[95:, :] = 0.5  # y > 1.8: outside the window
    assert terrain_change(old, HeightGrid(far, 0.04, (-0.8, -2.0)), points, 0.5, 0.5) == 0.0
    assert not same_grid(old, HeightGrid(far, 0.04, (-0.8, -2.0)))
    near = heights.copy()
    near[30, 20] = -0.07  # y = -0.8
    near[35, 10] = 0.03
    assert terrain_change(old, HeightGrid(near, 0.04, (-0.8, -2.0)), points, 0.5, 0.5) == \
        pytest.approx(0.07, abs=1e-12)
    unknown = heights.copy()
    unknown[30, 20] = np.nan
    assert terrain_change(old, HeightGrid(unknown, 0.04, (-0.8, -2.0)), points, 0.5, 0.5) == np.inf
    shifted = HeightGrid(heights, 0.04, (-0.78, -2.0))  # half a cell: other cell centres
    assert terrain_change(old, shifted, points, 0.5, 0.5) == np.inf
    assert same_grid(old, HeightGrid(heights.copy(), 0.04, (-0.8, -2.0)))
