"""explore_lite's frontier search on hand-made grids (cells indexed [ix, iy])."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.exploration.frontier_search import search_frontiers
from shared.mapping import FREE, OCCUPIED, UNKNOWN

RES = 0.1


def grid(nx: int, ny: int, fill: int = UNKNOWN) -> np.ndarray:
    """Return an (nx, ny) grid of one state."""
    return np.full((nx, ny), fill, dtype=np.int8)


def centre(ix: int, iy: int) -> tuple[float, float]:
    """Return the centre of cell (ix, iy) with the origin at (0, 0)."""
    return ((ix + 0.5) * RES, (iy + 0.5) * RES)


def search(cells: np.ndarray, robot_cell: tuple[int, int], min_size_m: float = 0.0):
    """Run the search with explore.launch's scales."""
    return search_frontiers(cells, (0.0, 0.0), RES, centre(*robot_cell), 3.0, 1.0, min_size_m)


def test_free_room_in_unknown_is_one_ring_without_corners() -> None:
    """Frontier cells need a free 4-neighbour (ring corners have none); the ring joins 8-connected."""
    cells = grid(10, 10)
    cells[2:8, 2:8] = FREE
    (f,) = search(cells, (4, 4))
    assert f.size == 24


def test_min_frontier_size_is_size_times_resolution() -> None:
    """24 cells at 0.1 m is 2.4 m: kept at 2.4, dropped above."""
    cells = grid(10, 10)
    cells[2:8, 2:8] = FREE
    assert len(search(cells, (4, 4), 2.4)) == 1
    assert search(cells, (4, 4), 2.41) == []


def test_occupied_and_diagonal_only_cells_are_no_frontier() -> None:
    """An unknown cell touching free space only diagonally, or an occupied cell, is not a frontier cell."""
    cells = grid(5, 5, OCCUPIED)
    cells[1:4, 1:4] = FREE
    cells[0, 0] = UNKNOWN  # diagonal to free (1, 1) only
    assert search(cells, (2, 2)) == []
    cells[0, 2] = UNKNOWN  # 4-neighbour of free (1, 2)
    (f,) = search(cells, (2, 2))
    assert f.size == 1


def test_bfs_does_not_cross_walls() -> None:
    """The BFS runs over free cells only: unknown space behind a wall, in another room, is not found."""
    cells = grid(12, 5, FREE)
    cells[:, 0] = cells[:, -1] = OCCUPIED
    cells[0, :] = cells[-1, :] = OCCUPIED
    cells[6, :] = OCCUPIED
    cells[9, 2] = UNKNOWN
    assert search(cells, (2, 2)) == []
    assert len(search(cells, (8, 2))) == 1


def test_bfs_is_four_connected() -> None:
    """Free regions touching only at a corner are not joined by the search."""
    cells = grid(6, 6, OCCUPIED)
    cells[0:3, 0:3] = FREE
    cells[3:6, 3:6] = FREE
    cells[5, 5] = UNKNOWN
    assert search(cells, (1, 1)) == []
    assert len(search(cells, (4, 4))) == 1


def test_min_distance_centroid_and_cost_as_coded() -> None:
    """A straight frontier seeded next to the robot: the seed cell counts in size but not in the
    centroid sum nor in min_distance; cost = 3·d·res − 1·size·res."""
    cells = grid(7, 10, FREE)
    cells[5, :] = UNKNOWN
    cells[6, :] = OCCUPIED
    (f,) = search(cells, (4, 4))
    assert f.size == 10
    assert f.initial_xy == pytest.approx(centre(5, 4))
    assert f.min_distance_m == pytest.approx(math.sqrt(2) * RES)
    others = [centre(5, iy) for iy in range(10) if iy != 4]
    assert f.centroid_xy == pytest.approx((sum(p[0] for p in others) / 10, sum(p[1] for p in others) / 10))
    assert f.cost == pytest.approx(3.0 * math.sqrt(2) * RES * RES - 10 * RES)


def test_cheapest_first_big_beats_near() -> None:
    """Size (cells) outweighs distance (metres): the long far frontier ranks before the short near one."""
    cells = grid(30, 12, OCCUPIED)
    cells[1:29, 1:11] = FREE
    cells[3, 0] = UNKNOWN  # 1 cell, near the robot
    cells[29, 1:11] = UNKNOWN  # 10 cells, far away
    fs = search(cells, (3, 1))
    assert [f.size for f in fs] == [10, 1]
    assert fs[0].cost < fs[1].cost


def test_search_starts_from_the_nearest_free_cell() -> None:
    """A robot on an occupied cell searches from the nearest free cell."""
    cells = grid(6, 6, OCCUPIED)
    cells[2:5, 2:5] = FREE
    cells[5, 3] = UNKNOWN
    assert len(search(cells, (1, 1))) == 1


def test_robot_outside_the_map_finds_nothing() -> None:
    """Out of the costmap: no frontiers (explore_lite then stops)."""
    cells = grid(5, 5, FREE)
    cells[0, 0] = UNKNOWN
    assert search_frontiers(cells, (0.0, 0.0), RES, (-1.0, 0.2)) == []
