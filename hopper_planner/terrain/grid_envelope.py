"""Where a gridded map's spline coefficients sit, and the envelope and floor coefficients that
are safe by construction.

The lattice. Spline coefficients sit on a regular lattice of spacing r: the map's own nodes;
or, for a map coarser than ``spline_spacing``, u nodes per map cell (r = res / u), so that the
smoothing of the spline — which costs two lattice spacings at a wall — is counted in fine
cells; or, for a map too large for ``max_cells``, the centres of f x f blocks (r = f res).

What the envelope must do: for every dilation d up to ``max_dilation`` and every point p, be at
least the map's height anywhere within d of p. Inside a map cell the height is taken as at most
the highest of its four corners — true of the bilinear interpolation, and of a real step or
slope between two samples (a sensed map's cells are the evidence we have). Then:

1. the bound U_d(q) at a lattice node q: the largest cell maximum over the map cells that meet
   the disk of radius d + r/√2 around q (with block reduction, the map's own nodes and
   res/√2). Any p within half a lattice cell of q (per axis) has its d-disk inside that disk, so
   U_d(q) ≥ every height within d of every such p;
2. a cubic spline value at p mixes the coefficients of the nodes within two spacings of p (per
   axis), hence within 2.5 spacings of p's nearest node q: a coefficient that is the maximum of
   U_d over the nodes within two spacings of its own (within 2 f + 1 map nodes when reduced)
   is ≥ U_d(q) for each such p, and so is the spline (its weights are positive and sum to one);
3. along the dilation, level l of the quadratic spline serves d below knot l + 3 and is built
   with that d (U grows with d).

The floor is the same construction on the negated map. The margin this costs at a wall, beyond
d itself: about one map cell (the cell maximum) plus 2.7 lattice spacings — with the default
spacing 2.5 cm, 18 cm at 10 cm maps and 12 cm at 5 cm ones, against 0.35-0.48 m for square max
filters on the map's own cells.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class SplineLattice:
    """Nodes origin + (i, j) * spacing, shape (rows, cols); ``up`` lattice cells per map cell
    (upsampled) or ``down`` map cells per lattice cell (block-reduced), one of them 1."""

    spacing: float
    origin: tuple[float, float]
    shape: tuple[int, int]
    up: int = 1
    down: int = 1


def spline_lattice(shape: tuple[int, int], resolution: float, origin: tuple[float, float],
                   options) -> SplineLattice:
    """The lattice for a map of `shape` cells: as fine as ``options.spline_spacing`` allows
    within ``options.max_cells`` coefficients, the map's nodes, or blocks of them."""
    rows, cols = shape
    up = max(1, int(np.ceil(resolution / options.spline_spacing - 1e-9)))
    while up > 1 and ((rows - 1) * up + 1) * ((cols - 1) * up + 1) > options.max_cells:
        up -= 1
    if up > 1:
        return SplineLattice(resolution / up, origin, ((rows - 1) * up + 1, (cols - 1) * up + 1),
                             up=up)
    down = max(1, int(np.ceil(np.sqrt(rows * cols / options.max_cells))))
    shift = (down - 1) / 2.0 * resolution  # a block's value sits at its centre: no half-cell shift
    return SplineLattice(resolution * down, (origin[0] + shift, origin[1] + shift),
                         (-(-rows // down), -(-cols // down)), down=down)


def block_reduce(heights: np.ndarray, factor: int, how: str) -> np.ndarray:
    """Blocks of factor x factor cells to one: their max, min or mean (edges repeated)."""
    rows = -(-heights.shape[0] // factor) * factor
    cols = -(-heights.shape[1] // factor) * factor
    padded = np.pad(heights, ((0, rows - heights.shape[0]), (0, cols - heights.shape[1])),
                    mode="edge")
    blocks = padded.reshape(rows // factor, factor, cols // factor, factor)
    return {"max": blocks.max, "min": blocks.min, "mean": blocks.mean}[how](axis=(1, 3))


def surface_coefficients(heights: np.ndarray, resolution: float,
                         lattice: SplineLattice) -> np.ndarray:
    """The surface spline's coefficients: the map at the lattice nodes (bilinear between map
    nodes when upsampled, block means when reduced) — exact on flat ground and planes."""
    if lattice.up > 1:
        rows, cols = lattice.shape
        fy, fx = np.mgrid[0:rows, 0:cols] / float(lattice.up)
        return ndimage.map_coordinates(heights, [fy, fx], order=1, mode="nearest")
    return block_reduce(heights, lattice.down, "mean")


def cell_extremes(heights: np.ndarray, upper: bool = True) -> np.ndarray:
    """(rows - 1, cols - 1): each map cell's highest (or lowest) corner."""
    pick = np.maximum if upper else np.minimum
    return pick(pick(heights[:-1, :-1], heights[:-1, 1:]), pick(heights[1:, :-1], heights[1:, 1:]))


def disk_bounds(cell_max: np.ndarray, radii: list[float]) -> list[np.ndarray]:
    """For each radius (in cells) of `radii`, at every node (rows, cols) of the cells
    `cell_max` (rows - 1, cols - 1): the largest value of the cells that meet the disk of that
    radius around the node. Cells beyond the map repeat its edge cells. The disk is a stack of
    rows, each a 1-D maximum filter of the map; a filter of one half-width serves every row
    and every radius that needs it (made once: a grid's envelope levels share most of them,
    half the time of one set of filters per radius)."""
    rows, cols = cell_max.shape[0] + 1, cell_max.shape[1] + 1
    pad = int(np.floor(max(radii))) + 1
    padded = np.pad(cell_max, pad, mode="edge")  # edge cells repeated, as the filters' "nearest"
    filtered: dict[int, np.ndarray] = {}
    bounds = []
    for radius in radii:
        out = np.full((rows, cols), -np.inf)
        # cell i spans nodes i..i+1: seen from node q, offset a = i - q lies max(a, -a-1, 0)
        # cells away
        for b in range(-pad, pad):
            dy = max(b, -b - 1, 0)
            if dy > radius:
                continue
            half = int(np.floor(np.sqrt(radius ** 2 - dy ** 2)))
            if half not in filtered:
                # an even window 2 half + 2 at origin 0 covers cell columns [c - half - 1, c + half]
                filtered[half] = ndimage.maximum_filter1d(padded, size=2 * half + 2, axis=1,
                                                          mode="nearest")
            np.maximum(out, filtered[half][pad + b:pad + b + rows, pad:pad + cols], out=out)
        bounds.append(out)
    return bounds


def envelope_levels(heights: np.ndarray, resolution: float, lattice: SplineLattice,
                    dilations: list[float], upper: bool = True) -> np.ndarray:
    """Coefficients (rows, cols, levels) on `lattice` of the envelope (upper) or the floor,
    level l built for dilation dilations[l] (module docstring, steps 1-3)."""
    sign = 1.0 if upper else -1.0
    cells = cell_extremes(sign * heights)  # the floor: maxima of the negated map
    if lattice.up > 1:
        cells = np.kron(cells, np.ones((lattice.up, lattice.up)))  # each lattice cell: its map cell's
        step, window = lattice.spacing, 5
    else:
        step, window = resolution, 2 * (2 * lattice.down + 1) + 1
    levels = []
    for bound in disk_bounds(cells, [(d + step / np.sqrt(2.0)) / step for d in dilations]):
        coeffs = ndimage.maximum_filter(bound, size=window, mode="nearest")
        if lattice.down > 1:  # the node nearest each block centre
            rows, cols = lattice.shape
            iy = np.minimum(np.arange(rows) * lattice.down + (lattice.down - 1) // 2,
                            heights.shape[0] - 1)
            ix = np.minimum(np.arange(cols) * lattice.down + (lattice.down - 1) // 2,
                            heights.shape[1] - 1)
            coeffs = coeffs[np.ix_(iy, ix)]
        levels.append(coeffs)
    return sign * np.stack(levels, axis=-1)
