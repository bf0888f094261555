"""Frontier search as explore_lite codes it (hrnr/m-explore, explore/src/frontier_search.cpp).

On a 2D costmap (FREE_SPACE 0, LETHAL_OBSTACLE 254, NO_INFORMATION 255):
- find the cell nearest the robot that is FREE_SPACE (BFS over 8-neighbours, ``nearestCell``);
- BFS from it over 4-neighbours, entering a neighbour when its value ≤ the current cell's (so only free
  cells from a free start: the "descending search");
- a frontier cell is a NO_INFORMATION cell with a FREE_SPACE 4-neighbour; a new one seeds a frontier that
  is grown over 8-neighbours (``buildNewFrontier``);
- a frontier is kept when size × resolution ≥ ``min_frontier_size`` (metres);
- cost = potential_scale · min_distance · resolution − gain_scale · size · resolution, cheapest first.

Quirks kept as coded: ``min_distance`` is the straight-line distance (metres) from the centre of the
robot's own cell to the nearest frontier cell, and, like the centroid sum, it skips the seeding cell,
while ``size`` counts it (the centroid is the sum over size − 1 cells divided by size). The cost multiplies
a distance in metres and a size in cells by the resolution alike, so the ranking is that of
3·distance_m − size_cells with the launch-file scales.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from shared.mapping import FREE, OCCUPIED

FREE_SPACE = 0
LETHAL_OBSTACLE = 254
NO_INFORMATION = 255


@dataclass(frozen=True)
class Frontier:
    """One frontier: size in cells, centroid/initial/middle in metres, min_distance_m, cost."""

    size: int
    centroid_xy: tuple[float, float]
    initial_xy: tuple[float, float]
    middle_xy: tuple[float, float]
    min_distance_m: float
    cost: float


def to_costmap(cells: np.ndarray) -> np.ndarray:
    """Return the uint8 costmap values of a FREE/OCCUPIED/UNKNOWN (nx, ny) grid."""
    out = np.full(cells.shape, NO_INFORMATION, dtype=np.uint8)
    out[cells == FREE] = FREE_SPACE
    out[cells == OCCUPIED] = LETHAL_OBSTACLE
    return out


@numba.njit(cache=True)
def _nhood4(idx: int, nx: int, ny: int, out: np.ndarray) -> int:
    """Fill ``out`` with the 4-neighbours of ``idx`` in costmap order; return how many."""
    n = 0
    if idx % nx > 0:
        out[n] = idx - 1
        n += 1
    if idx % nx < nx - 1:
        out[n] = idx + 1
        n += 1
    if idx >= nx:
        out[n] = idx - nx
        n += 1
    if idx < nx * (ny - 1):
        out[n] = idx + nx
        n += 1
    return n


@numba.njit(cache=True)
def _nhood8(idx: int, nx: int, ny: int, out: np.ndarray) -> int:
    """Fill ``out`` with the 8-neighbours of ``idx`` in costmap order; return how many."""
    n = _nhood4(idx, nx, ny, out)
    left, right = idx % nx > 0, idx % nx < nx - 1
    down, up = idx >= nx, idx < nx * (ny - 1)
    if left and down:
        out[n] = idx - 1 - nx
        n += 1
    if left and up:
        out[n] = idx - 1 + nx
        n += 1
    if right and down:
        out[n] = idx + 1 - nx
        n += 1
    if right and up:
        out[n] = idx + 1 + nx
        n += 1
    return n


@numba.njit(cache=True)
def _nearest_cell(cmap: np.ndarray, start: int, value: int, nx: int, ny: int) -> int:
    """Return the index of the cell holding ``value`` nearest ``start`` by 8-neighbour BFS, or -1."""
    visited = np.zeros(nx * ny, dtype=np.bool_)
    queue = np.empty(nx * ny, dtype=np.int64)
    nb = np.empty(8, dtype=np.int64)
    head, tail = 0, 1
    queue[0] = start
    visited[start] = True
    while head < tail:
        idx = queue[head]
        head += 1
        if cmap[idx] == value:
            return idx
        for k in range(_nhood8(idx, nx, ny, nb)):
            if not visited[nb[k]]:
                visited[nb[k]] = True
                queue[tail] = nb[k]
                tail += 1
    return -1


@numba.njit(cache=True)
def _is_new_frontier_cell(cmap: np.ndarray, idx: int, flag: np.ndarray, nx: int, ny: int) -> bool:
    """Return True for an unflagged NO_INFORMATION cell with a FREE_SPACE 4-neighbour."""
    if cmap[idx] != NO_INFORMATION or flag[idx]:
        return False
    nb = np.empty(4, dtype=np.int64)
    free_neighbours = 0
    for k in range(_nhood4(idx, nx, ny, nb)):
        free_neighbours += cmap[nb[k]] == FREE_SPACE
    return free_neighbours > 0


@numba.njit(cache=True)
def _build_frontier(cmap, initial, ref_x, ref_y, flag, nx, ny, ox, oy, res, queue):
    """Grow a frontier 8-connected from ``initial``; return (size, sum_x, sum_y, min_dist, middle idx)."""
    nb = np.empty(8, dtype=np.int64)
    size, sx, sy, min_d, middle = 1, 0.0, 0.0, np.inf, -1
    head, tail = 0, 1
    queue[0] = initial
    while head < tail:
        idx = queue[head]
        head += 1
        for k in range(_nhood8(idx, nx, ny, nb)):
            c = nb[k]
            if _is_new_frontier_cell(cmap, c, flag, nx, ny):
                flag[c] = True
                wx, wy = ox + (c % nx + 0.5) * res, oy + (c // nx + 0.5) * res
                size += 1
                sx += wx
                sy += wy
                d = math.sqrt((ref_x - wx) ** 2 + (ref_y - wy) ** 2)
                if d < min_d:
                    min_d, middle = d, c
                queue[tail] = c
                tail += 1
    return size, sx, sy, min_d, middle


@numba.njit(cache=True)
def _search_kernel(cmap, pos, nx, ny, ox, oy, res):
    """Return per frontier (initial idx, size, sum_x, sum_y, min_dist, middle idx) in discovery order."""
    n = nx * ny
    frontier_flag = np.zeros(n, dtype=np.bool_)
    visited = np.zeros(n, dtype=np.bool_)
    queue = np.empty(n, dtype=np.int64)
    grow_queue = np.empty(n, dtype=np.int64)
    ints = np.empty((n, 3), dtype=np.int64)
    floats = np.empty((n, 3), dtype=np.float64)
    nb = np.empty(4, dtype=np.int64)
    clear = _nearest_cell(cmap, pos, FREE_SPACE, nx, ny)
    queue[0] = clear if clear >= 0 else pos
    visited[queue[0]] = True
    ref_x, ref_y = ox + (pos % nx + 0.5) * res, oy + (pos // nx + 0.5) * res
    head, tail, count = 0, 1, 0
    while head < tail:
        idx = queue[head]
        head += 1
        for k in range(_nhood4(idx, nx, ny, nb)):
            c = nb[k]
            if cmap[c] <= cmap[idx] and not visited[c]:
                visited[c] = True
                queue[tail] = c
                tail += 1
            elif _is_new_frontier_cell(cmap, c, frontier_flag, nx, ny):
                frontier_flag[c] = True
                size, sx, sy, d, mid = _build_frontier(
                    cmap, c, ref_x, ref_y, frontier_flag, nx, ny, ox, oy, res, grow_queue
                )
                ints[count, 0], ints[count, 1], ints[count, 2] = c, size, mid
                floats[count, 0], floats[count, 1], floats[count, 2] = sx, sy, d
                count += 1
    return ints[:count], floats[:count]


def search_frontiers(
    cells: np.ndarray,
    origin_xy: tuple[float, float],
    resolution_m: float,
    robot_xy: tuple[float, float],
    potential_scale: float = 3.0,
    gain_scale: float = 1.0,
    min_frontier_size_m: float = 0.75,
) -> list[Frontier]:
    """Return explore_lite's frontiers of a FREE/OCCUPIED/UNKNOWN (nx, ny) grid, cheapest first."""
    nx, ny = cells.shape
    mx = math.floor((robot_xy[0] - origin_xy[0]) / resolution_m)
    my = math.floor((robot_xy[1] - origin_xy[1]) / resolution_m)
    if not (0 <= mx < nx and 0 <= my < ny):
        return []
    cmap = np.ascontiguousarray(to_costmap(cells).T).ravel()
    ox, oy = float(origin_xy[0]), float(origin_xy[1])
    ints, floats = _search_kernel(cmap, my * nx + mx, nx, ny, ox, oy, float(resolution_m))
    out = [
        _frontier(ints[k], floats[k], nx, ox, oy, resolution_m, potential_scale, gain_scale)
        for k in range(len(ints))
        if ints[k, 1] * resolution_m >= min_frontier_size_m
    ]
    return sorted(out, key=lambda f: f.cost)


def _frontier(ints, floats, nx, ox, oy, res, potential_scale, gain_scale) -> Frontier:
    """Return the Frontier of one kernel row, with explore_lite's cost."""
    initial, size, middle = (int(v) for v in ints)
    sum_x, sum_y, min_d = (float(v) for v in floats)
    return Frontier(
        size=size,
        centroid_xy=(sum_x / size, sum_y / size),
        initial_xy=_cell_xy(initial, nx, ox, oy, res),
        middle_xy=_cell_xy(middle, nx, ox, oy, res) if middle >= 0 else (math.nan, math.nan),
        min_distance_m=min_d,
        cost=potential_scale * min_d * res - gain_scale * size * res,
    )


def _cell_xy(idx: int, nx: int, ox: float, oy: float, res: float) -> tuple[float, float]:
    """Return the centre (metres) of costmap cell ``idx``."""
    return ox + (idx % nx + 0.5) * res, oy + (idx // nx + 0.5) * res
