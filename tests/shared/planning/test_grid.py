import numpy as np
import pytest

from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.planning.grid import (
    OccupancyGrid2D,
    blocked_mask,
    clearance_cost,
    distance_to_mask_m,
    inflated_mask,
    nearest_free_cell,
)


def make_grid(cells, res=0.1, origin=(-1.0, 2.0)):
    return OccupancyGrid2D(np.asarray(cells, dtype=np.int8), origin, res)


def test_world_cell_round_trip():
    g = make_grid(np.zeros((20, 10)))
    assert g.world_to_cell(-1.0, 2.0) == (0, 0)
    assert g.world_to_cell(-0.95, 2.99) == (0, 9)
    assert g.world_to_cell(-1.01, 2.0) == (-1, 0)
    assert g.cell_to_world(3, 4) == pytest.approx((-0.65, 2.45))
    assert g.world_to_cell(*g.cell_to_world(7, 2)) == (7, 2)
    assert g.in_bounds(19, 9) and not g.in_bounds(20, 0) and not g.in_bounds(0, -1)


def test_inflation_is_a_disk():
    cells = np.full((11, 11), FREE)
    cells[5, 5] = OCCUPIED
    b = blocked_mask(make_grid(cells), robot_radius_m=0.2, unknown_is_free=True)
    ix, iy = np.nonzero(b)
    assert np.all((ix - 5) ** 2 + (iy - 5) ** 2 <= 4)
    assert b.sum() == 13  # cells within 2 cells: 1 + 4 + 4 + 4
    assert blocked_mask(make_grid(cells), 0.0, True).sum() == 1


def test_keep_out_cells_are_blocked_but_not_inflated():
    cells = np.full((11, 11), FREE)
    keep_out = np.zeros((11, 11), dtype=bool)
    keep_out[:, 8:] = True
    g = OccupancyGrid2D(cells, (0.0, 0.0), 0.1, keep_out=keep_out)
    b = blocked_mask(g, robot_radius_m=0.2, unknown_is_free=True)
    assert np.array_equal(b, keep_out)


def test_unknown_cells_block_unless_free():
    cells = np.full((5, 5), FREE)
    cells[0, 0] = UNKNOWN
    assert not blocked_mask(make_grid(cells), 0.1, unknown_is_free=True).any()
    assert blocked_mask(make_grid(cells), 0.1, unknown_is_free=False).sum() == 3


def test_all_free_grid():
    g = make_grid(np.zeros((4, 4)))
    b = blocked_mask(g, 0.3, True)
    assert not b.any()
    assert not clearance_cost(g, b, 0.5).any()


def test_clearance_cost_falls_to_zero_at_decay():
    cells = np.full((1, 12), FREE)
    cells[0, 0] = OCCUPIED
    g = make_grid(cells)
    b = blocked_mask(g, 0.0, True)
    c = clearance_cost(g, b, decay_m=0.5, max_cost=4.0)
    assert c.dtype == np.float32
    np.testing.assert_allclose(c[0, :7], [4.0, 3.2, 2.4, 1.6, 0.8, 0.0, 0.0], atol=1e-6)
    assert np.all(np.diff(c[0]) <= 0)


def test_nearest_free_cell():
    b = np.ones((7, 7), bool)
    assert nearest_free_cell(b, (3, 3), 5) is None
    b[3, 6] = False
    b[6, 5] = False
    assert nearest_free_cell(b, (3, 3), 5) == (3, 6)
    assert nearest_free_cell(b, (3, 3), 2) is None
    b[3, 3] = False
    assert nearest_free_cell(b, (3, 3), 0) == (3, 3)
    b[0, 6] = False
    assert nearest_free_cell(b, (-2, 6), 3) == (0, 6)  # a cell outside the grid


@pytest.mark.parametrize("radius_m", [0.0, 0.05, 0.12, 0.25, 0.35, 0.5 + 1e-9, 0.7])
def test_inflated_mask_equals_the_distance_transforms_threshold(radius_m):
    rng = np.random.default_rng(7)
    mask = rng.random((97, 61)) < 0.02
    mask[:20, :15] = True  # a solid block: its inside and its edge
    mask[-1, -1] = True  # a corner cell: the dilation must not wrap or spill
    want = distance_to_mask_m(mask, 0.05) <= radius_m
    assert np.array_equal(inflated_mask(mask, radius_m, 0.05), want)


def test_inflated_mask_of_an_empty_mask_is_empty():
    assert not inflated_mask(np.zeros((10, 10), dtype=bool), 0.3, 0.05).any()


def test_unknown_cells_beside_an_obstacle_count_as_its_unseen_side():
    cells = np.full((1, 8), UNKNOWN)
    cells[0, 0] = OCCUPIED
    cells[0, 5:] = FREE
    g = make_grid(cells)  # 0.1 m cells
    assert blocked_mask(g, 0.0, True).sum() == 1  # off: only the hit cell
    b = blocked_mask(g, 0.0, True, unseen_side_m=0.2)
    assert b[0, :3].all() and not b[0, 3:].any()  # the unknown cells within 0.2 m, and no further
    cells[0, 1] = FREE  # a cell seen free stays free
    assert blocked_mask(make_grid(cells), 0.0, True, unseen_side_m=0.2)[0].tolist()[:3] == [True, False, True]
