import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from shared.planning.astar import astar, path_cost


def dijkstra_cost(blocked, start, goal, extra=None):
    """Brute-force cheapest cost with astar's step rule (8-connected, no corner cutting)."""
    nx, ny = blocked.shape
    rows, cols, w = [], [], []
    for x in range(nx):
        for y in range(ny):
            if blocked[x, y]:
                continue
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    u, v = x + dx, y + dy
                    if (dx, dy) == (0, 0) or not (0 <= u < nx and 0 <= v < ny) or blocked[u, v]:
                        continue
                    if dx and dy and (blocked[u, y] or blocked[x, v]):
                        continue
                    step = math.sqrt(2) if dx and dy else 1.0
                    rows.append(x * ny + y)
                    cols.append(u * ny + v)
                    w.append(step * (1.0 + (float(extra[u, v]) if extra is not None else 0.0)))
    graph = coo_matrix((w, (rows, cols)), shape=(nx * ny, nx * ny)).tocsr()
    return dijkstra(graph, indices=start[0] * ny + start[1])[goal[0] * ny + goal[1]]


def assert_valid(blocked, path, start, goal):
    assert path[0] == start and path[-1] == goal
    for (ax, ay), (bx, by) in zip(path[:-1], path[1:], strict=True):
        assert max(abs(ax - bx), abs(ay - by)) == 1
        assert not blocked[bx, by]
        if ax != bx and ay != by:
            assert not blocked[bx, ay] and not blocked[ax, by]


def test_start_equals_goal():
    assert astar(np.zeros((3, 3), bool), (1, 1), (1, 1)) == [(1, 1)]


def test_straight_and_diagonal():
    free = np.zeros((5, 5), bool)
    assert astar(free, (0, 0), (4, 0)) == [(i, 0) for i in range(5)]
    assert astar(free, (0, 0), (4, 4)) == [(i, i) for i in range(5)]


def test_blocked_corridor_gives_none():
    b = np.zeros((6, 6), bool)
    b[3, :] = True
    assert astar(b, (0, 0), (5, 5)) is None


def test_blocked_or_outside_endpoints_give_none():
    b = np.zeros((4, 4), bool)
    b[3, 3] = True
    assert astar(b, (0, 0), (3, 3)) is None
    assert astar(b, (3, 3), (0, 0)) is None
    assert astar(b, (0, 0), (4, 0)) is None
    assert astar(b, (-1, 0), (0, 0)) is None


def test_no_corner_cutting_through_diagonal_gap():
    b = np.zeros((2, 2), bool)
    b[1, 0] = b[0, 1] = True
    assert astar(b, (0, 0), (1, 1)) is None
    b = np.zeros((3, 3), bool)
    b[1, 0] = True
    path = astar(b, (0, 0), (2, 1))
    assert_valid(b, path, (0, 0), (2, 1))
    assert path_cost(path) == pytest.approx(3.0)  # cutting the corner at (1, 0) would cost 1 + sqrt 2


def test_detour_around_wall():
    b = np.zeros((7, 7), bool)
    b[3, 0:6] = True
    path = astar(b, (0, 0), (6, 0))
    assert_valid(b, path, (0, 0), (6, 0))
    assert path_cost(path) == pytest.approx(dijkstra_cost(b, (0, 0), (6, 0)))


@pytest.mark.parametrize("seed", range(12))
def test_cost_is_optimal_on_random_grids(seed):
    rng = np.random.default_rng(seed)
    nx, ny = rng.integers(5, 25, size=2)
    b = rng.random((nx, ny)) < 0.3
    start, goal = (0, 0), (int(nx) - 1, int(ny) - 1)
    b[start] = b[goal] = False
    extra = rng.random((nx, ny)).astype(np.float32) * 3 if seed % 2 else None
    expected = dijkstra_cost(b, start, goal, extra)
    path = astar(b, start, goal, extra)
    if np.isinf(expected):
        assert path is None
        return
    assert_valid(b, path, start, goal)
    assert path_cost(path, extra) == pytest.approx(expected, rel=1e-9)


def test_extra_cost_pushes_path_off_a_cell_row():
    b = np.zeros((9, 5), bool)
    extra = np.zeros((9, 5), np.float32)
    extra[1:8, 2] = 5.0
    path = astar(b, (0, 2), (8, 2), extra)
    assert all(y != 2 for x, y in path[1:-1])


def test_rejects_negative_or_misshapen_extra_cost():
    b = np.zeros((3, 3), bool)
    with pytest.raises(ValueError):
        astar(b, (0, 0), (2, 2), -np.ones((3, 3), np.float32))
    with pytest.raises(ValueError):
        astar(b, (0, 0), (2, 2), np.ones((2, 3), np.float32))
