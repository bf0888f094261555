import numpy as np
import pytest

from shared.planning.grid import OccupancyGrid2D
from shared.planning.path_simplify import cells_to_waypoints, line_is_clear, shortcut_path, simplify_path


def test_drops_cells_on_straight_runs():
    cells = [(0, 0), (1, 0), (2, 0), (3, 1), (4, 2), (4, 3), (4, 4)]
    assert simplify_path(cells) == [(0, 0), (2, 0), (4, 2), (4, 4)]


def test_short_paths_unchanged():
    assert simplify_path([]) == []
    assert simplify_path([(1, 1)]) == [(1, 1)]
    assert simplify_path([(1, 1), (2, 2)]) == [(1, 1), (2, 2)]
    assert simplify_path([(0, 0), (1, 0), (2, 0)]) == [(0, 0), (2, 0)]


def test_cells_to_waypoints():
    g = OccupancyGrid2D(np.zeros((10, 10), np.int8), (1.0, -1.0), 0.2)
    assert cells_to_waypoints(g, [(0, 0), (4, 2)]) == [pytest.approx((1.1, -0.9)), pytest.approx((1.9, -0.5))]


def test_line_of_sight():
    b = np.zeros((5, 5), bool)
    assert line_is_clear(b, (0, 0), (4, 3))
    b[2, 1] = True
    assert not line_is_clear(b, (0, 0), (4, 2))
    b = np.zeros((2, 2), bool)
    b[1, 0] = True
    assert not line_is_clear(b, (0, 0), (1, 1))  # would cut the corner


def test_shortcut_path_skips_around_corner_only_where_clear():
    b = np.zeros((6, 6), bool)
    b[2:4, 2:4] = True
    cells = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (1, 5), (2, 5), (3, 5), (4, 5), (5, 5)]
    out = shortcut_path(b, cells)
    assert out[0] == (0, 0) and out[-1] == (5, 5)
    assert len(out) < len(cells)
    for a, c in zip(out[:-1], out[1:], strict=True):
        assert line_is_clear(b, a, c)
    assert shortcut_path(np.zeros((6, 6), bool), cells) == [(0, 0), (5, 5)]


def _l_path_around_block():
    """Return a blocked 10 x 10 block and an L path 5 cells off its lower and left sides."""
    b = np.zeros((40, 40), bool)
    b[15:25, 15:25] = True
    cells = [(x, 10) for x in range(20, 9, -1)] + [(10, y) for y in range(11, 31)]
    return b, cells


def test_shortcuts_keep_the_clearance_of_the_path_they_replace():
    from shared.planning.grid import distance_to_mask_m
    from shared.planning.path_simplify import line_min_clearance_m

    res = 0.05
    b, cells = _l_path_around_block()
    clearance = distance_to_mask_m(b, res)
    path = cells  # every cell a candidate, as on a searched bend (direction changes all along it)
    kept = min(line_min_clearance_m(clearance, p, q) for p, q in zip(path[:-1], path[1:], strict=True))
    slack = 0.05
    out = shortcut_path(b, path, clearance, slack)
    assert out[0] == cells[0] and out[-1] == cells[-1]
    for p, q in zip(out[:-1], out[1:], strict=True):
        assert line_is_clear(b, p, q) and line_min_clearance_m(clearance, p, q) >= kept - slack - 1e-9
    # A line of sight alone cuts the bend onto the block's edge: what the clearance rule prevents.
    bare = shortcut_path(b, path)
    least = min(line_min_clearance_m(clearance, p, q) for p, q in zip(bare[:-1], bare[1:], strict=True))
    assert least < kept - slack


def test_line_min_clearance_reads_every_cell_of_the_line():
    from shared.planning.path_simplify import line_min_clearance_m

    c = np.ones((5, 5))
    c[2, 1] = 0.25
    assert line_min_clearance_m(c, (0, 0), (4, 2)) == 0.25
    assert line_min_clearance_m(c, (0, 0), (0, 4)) == 1.0
