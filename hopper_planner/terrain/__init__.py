"""Terrain: the height map h_map of eqs. (2) and (5) behind one interface, two sources.

- :class:`FeatureTerrain`: analytic features (flat ground, triangular ridge, gap, block/step),
  each a piecewise-linear profile along the x or y axis, smoothed analytically.
- :class:`GridTerrain`: a gridded height map (rows x cols, resolution, origin) as a ROS height
  map delivers it, smoothed with cubic B-splines.
"""
from hopper_planner.terrain.base import GapBand, Terrain
from hopper_planner.terrain.features import Block, FeatureTerrain, Gap, Ridge, Slope, TerrainSpec
from hopper_planner.terrain.grid import GridTerrain

__all__ = ["Terrain", "GapBand", "FeatureTerrain", "GridTerrain", "Ridge", "Gap", "Block",
           "Slope", "TerrainSpec"]
