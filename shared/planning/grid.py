"""A 2D occupancy grid (the down-projected octomap), obstacle inflation and clearance cost."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from shared.mapping import OCCUPIED, UNKNOWN


@dataclass
class OccupancyGrid2D:
    """Cells int8 (nx, ny) indexed [ix, iy]; ``origin_xy`` is the lower corner of cell [0, 0] in metres."""

    cells: np.ndarray
    origin_xy: tuple[float, float]
    resolution_m: float
    keep_out: np.ndarray | None = None  # bool (nx, ny): cells a robot centre must not enter (not inflated)

    @property
    def shape(self) -> tuple[int, int]:
        """Return (nx, ny)."""
        return self.cells.shape  # type: ignore[return-value]

    def world_to_cell(self, x: float, y: float) -> tuple[int, int]:
        """Return the (ix, iy) of the cell holding (x, y); it may lie outside the grid."""
        return (
            math.floor((x - self.origin_xy[0]) / self.resolution_m),
            math.floor((y - self.origin_xy[1]) / self.resolution_m),
        )

    def cell_to_world(self, ix: int, iy: int) -> tuple[float, float]:
        """Return the centre of cell (ix, iy) in metres."""
        return (
            self.origin_xy[0] + (ix + 0.5) * self.resolution_m,
            self.origin_xy[1] + (iy + 0.5) * self.resolution_m,
        )

    def in_bounds(self, ix: int, iy: int) -> bool:
        """Return True when (ix, iy) is a cell of the grid."""
        return 0 <= ix < self.cells.shape[0] and 0 <= iy < self.cells.shape[1]


# Centre distances equal to the radius count as within it (float rounding of the radius's metres).
INFLATE_TOLERANCE_M = 1e-9


def obstacle_mask(grid: OccupancyGrid2D, unknown_is_free: bool, unseen_side_m: float = 0.0) -> np.ndarray:
    """Return the bool (nx, ny) of OCCUPIED cells, plus UNKNOWN ones unless unknown_is_free; with
    ``unseen_side_m`` > 0, also the UNKNOWN cells within that distance of an OCCUPIED one (an obstacle's side
    that the sensor has not seen yet: it looks ahead and sees nothing up close)."""
    obstacles = grid.cells == OCCUPIED
    if not unknown_is_free:
        obstacles |= grid.cells == UNKNOWN
    elif unseen_side_m > 0.0 and obstacles.any():
        obstacles |= (grid.cells == UNKNOWN) & inflated_mask(obstacles, unseen_side_m, grid.resolution_m)
    return obstacles


def distance_to_mask_m(mask: np.ndarray, resolution_m: float) -> np.ndarray:
    """Return per cell the centre-to-centre distance in metres to the nearest True cell (inf if none)."""
    if not mask.any():
        return np.full(mask.shape, np.inf)
    return ndimage.distance_transform_edt(~mask) * resolution_m


def inflated_mask(mask: np.ndarray, radius_m: float, resolution_m: float) -> np.ndarray:
    """Return the bool mask of cells whose centre lies within ``radius_m`` of a True cell's centre: what
    ``distance_to_mask_m(mask) <= radius_m`` says, as a union of rectangle dilations (maximum filters,
    separable by axis) that make up the disc, about 3 x faster than the distance transform."""
    reach = int(radius_m // resolution_m) + 1
    widths = [_disc_half_width(dy, radius_m, resolution_m, reach) for dy in range(reach + 1)]
    out = np.zeros(mask.shape, dtype=bool)
    for k, w in enumerate(widths):
        # Rectangle k: |dx| <= widths[k], |dy| <= k; a narrower one below it adds nothing unless it is taller.
        if w < 0 or (k + 1 < len(widths) and widths[k + 1] == w):
            continue
        out |= ndimage.maximum_filter(mask, size=(2 * w + 1, 2 * k + 1), mode="constant", cval=False)
    return out


def _disc_half_width(dy: int, radius_m: float, resolution_m: float, reach: int) -> int:
    """Return the largest dx (cells) with (dx, dy) within ``radius_m`` centre to centre, or -1 if none."""
    inside = [dx for dx in range(reach + 1) if math.sqrt(dx * dx + dy * dy) * resolution_m <= radius_m]
    return max(inside) if inside else -1


def blocked_mask(
    grid: OccupancyGrid2D, robot_radius_m: float, unknown_is_free: bool, unseen_side_m: float = 0.0
) -> np.ndarray:
    """Return the bool (nx, ny) of cells whose centre is within robot_radius_m of an obstacle cell centre
    (``obstacle_mask``), or in the grid's keep-out mask."""
    obstacles = obstacle_mask(grid, unknown_is_free, unseen_side_m)
    if robot_radius_m > 0.0:
        obstacles = inflated_mask(obstacles, robot_radius_m + INFLATE_TOLERANCE_M, grid.resolution_m)
    return obstacles if grid.keep_out is None else obstacles | grid.keep_out


def clearance_cost(
    grid: OccupancyGrid2D, blocked: np.ndarray, decay_m: float, max_cost: float = 2.0
) -> np.ndarray:
    """Return float32 (nx, ny) extra step cost: max_cost on blocked cells, linearly down to 0 at decay_m."""
    if decay_m <= 0.0:
        return np.zeros(blocked.shape, dtype=np.float32)
    return cost_of_clearance(distance_to_mask_m(blocked, grid.resolution_m), decay_m, max_cost)


def cost_of_clearance(d_m: np.ndarray, decay_m: float, max_cost: float = 2.0) -> np.ndarray:
    """Return float32 extra step cost for clearances ``d_m`` (metres to the blocked zone): max_cost at 0,
    linearly down to 0 at decay_m (> 0)."""
    return (max_cost * np.clip(1.0 - d_m / decay_m, 0.0, 1.0)).astype(np.float32)


def nearest_free_cell(
    blocked: np.ndarray, cell: tuple[int, int], max_radius_cells: int
) -> tuple[int, int] | None:
    """Return the free cell nearest (Euclidean) to ``cell`` within max_radius_cells, None if there is none."""
    ix, iy = cell
    nx, ny = blocked.shape
    x0, x1 = max(ix - max_radius_cells, 0), min(ix + max_radius_cells + 1, nx)
    y0, y1 = max(iy - max_radius_cells, 0), min(iy + max_radius_cells + 1, ny)
    if x0 >= x1 or y0 >= y1:
        return None
    gx, gy = np.mgrid[x0:x1, y0:y1]
    d2 = (gx - ix) ** 2 + (gy - iy) ** 2
    d2 = np.where(blocked[x0:x1, y0:y1] | (d2 > max_radius_cells**2), np.iinfo(np.int64).max, d2)
    k = int(np.argmin(d2))
    if d2.flat[k] == np.iinfo(np.int64).max:
        return None
    return int(gx.flat[k]), int(gy.flat[k])
