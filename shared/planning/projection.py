"""Algorithm 5's 2D projection: the voxel columns within the robot's height band, over the boundary grown by
a margin, become one occupancy grid, with the sticky obstacle memory and the swept floor laid over it."""

from __future__ import annotations

import numpy as np

from shared.boundary import Boundary
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import VoxelMap
from shared.planning.grid import OccupancyGrid2D
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import SweptArea


def planning_extent(
    boundary: Boundary, extra_xy: list[tuple[float, float]], margin_m: float
) -> tuple[list[float], list[float]]:
    """Return the (lo, hi) plan corners of the boundary's local box and every extra point, grown by
    ``margin_m`` (the grid must hold the start and the goal even outside the area)."""
    area = boundary.aabb_local()
    m = margin_m
    lo = [area.lo[0] - m, area.lo[1] - m]
    hi = [area.hi[0] + m, area.hi[1] + m]
    for x, y in extra_xy:
        lo = [min(lo[0], x - m), min(lo[1], y - m)]
        hi = [max(hi[0], x + m), max(hi[1], y + m)]
    return lo, hi


def project_band(
    vmap: VoxelMap,
    boundary: Boundary,
    extra_xy: list[tuple[float, float]],
    band_m: tuple[float, float],
    margin_m: float,
    memory: ObstacleMemory | None = None,
    swept: SweptArea | None = None,
) -> OccupancyGrid2D:
    """Project the map's columns within ``band_m`` (lo, hi) to 2D, with the remembered obstacles marked
    occupied, the swept floor free, and the unknown cells outside the boundary kept out of."""
    lo, hi = planning_extent(boundary, extra_xy, margin_m)
    cells, origin = vmap.project_2d(band_m[0], band_m[1], tuple(lo), tuple(hi))
    if memory is not None:
        cells[memory.block(origin, cells.shape)] = OCCUPIED
    if swept is not None:
        cells[swept.block(origin, cells.shape)] = FREE  # the robot's body has been there
    # Unknown is free only inside the boundary: outside it, an unseen stretch of the outer wall would
    # otherwise open a shortcut around the building.
    outside = ~boundary.column_mask(np.asarray(origin, dtype=float), vmap.resolution_m, cells.shape)
    return OccupancyGrid2D(
        cells, np.asarray(origin, dtype=float), vmap.resolution_m, keep_out=outside & (cells == UNKNOWN)
    )
