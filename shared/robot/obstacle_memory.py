"""Sticky 2D obstacle memory for navigation.

OctoMap's probabilistic updates let grazing rays erode the surface voxels of round or thin obstacles, so a
sphere seen once as a wall can later look free in the 3D map. For driving, a column that has been hit in the
robot's height band in ``min_hits`` separate frames stays an obstacle. Other robots never enter it: their
returns are split off before integration. A robot not yet placed (initial poses unknown) cannot be split off;
the columns along its trail are forgotten once it is placed. The 3D map keeps its OctoMap semantics untouched.
"""

from __future__ import annotations

import numpy as np

from shared.planning.count_grid import CountGrid


class ObstacleMemory:
    """Per-column hit counts within the height band."""

    def __init__(self, cell_m: float, z_lo_m: float, z_hi_m: float, min_hits: int = 2) -> None:
        self.grid = CountGrid(cell_m)
        self.z_lo_m, self.z_hi_m = z_lo_m, z_hi_m
        self.min_hits = min_hits

    def add_hits(self, hits: np.ndarray) -> None:
        """Count each column hit by this frame's returns within the height band once."""
        band = hits[(hits[:, 2] >= self.z_lo_m) & (hits[:, 2] <= self.z_hi_m)] if len(hits) else hits
        if len(band):
            self.grid.increment(np.unique(self.grid.cells_of(band), axis=0))

    def forget_within(self, xy: np.ndarray, radius_m: float) -> int:
        """Forget the columns within ``radius_m`` of the (N, 2) points (where a body is known to have stood,
        so no obstacle can); return how many remembered columns were cleared."""
        return self.grid.clear_within(xy, radius_m)

    def obstacle_at(self, xy: np.ndarray) -> np.ndarray:
        """Return a bool mask: which (N, 2) points lie in remembered obstacle columns."""
        return self.grid.counts_at(xy) >= self.min_hits

    def block(self, origin_xy: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """Return the remembered-obstacle mask of a grid of ``shape`` with cell [0,0] at ``origin_xy``."""
        return self.grid.block(origin_xy, shape) >= self.min_hits
