"""CountGrid: an unbounded, chunk-grown 2D counter grid aligned to floor(x / cell)."""

from __future__ import annotations

import numpy as np

from shared.planning.count_grid import CHUNK_CELLS, COUNT_MAX, CountGrid

CELL = 0.05


def test_cells_of_floors_including_negative_coordinates():
    g = CountGrid(CELL)
    cells = g.cells_of(np.array([[0.01, 0.049], [-0.01, -0.051], [1.0, -1.0]]))
    np.testing.assert_array_equal(cells, [[0, 0], [-1, -2], [20, -20]])


def test_empty_grid_counts_zero_everywhere():
    g = CountGrid(CELL)
    assert g.counts_at(np.array([[0.0, 0.0], [-5.0, 7.0]])).tolist() == [0, 0]
    assert not g.block(np.array([-1.0, -1.0]), (4, 5)).any()
    g.increment(np.zeros((0, 2), dtype=np.int64))  # no-op
    assert g.counts_at(np.array([[0.0, 0.0]]))[0] == 0


def test_increment_then_count_at_the_cells_points():
    g = CountGrid(CELL)
    g.increment(np.array([[2, 3], [4, 5]]))
    g.increment(np.array([[2, 3]]))
    pts = (np.array([[2, 3], [4, 5], [3, 3]]) + 0.5) * CELL
    assert g.counts_at(pts).tolist() == [2, 1, 0]


def test_growth_in_negative_directions_keeps_earlier_counts():
    g = CountGrid(CELL)
    g.increment(np.array([[1, 1]]))
    g.increment(np.array([[-200, 3]]))  # far in -x: more than one chunk away
    g.increment(np.array([[5, -300]]))  # far in -y
    g.increment(np.array([[150, 170]]))  # and in +x, +y
    pts = (np.array([[1, 1], [-200, 3], [5, -300], [150, 170], [0, 0]]) + 0.5) * CELL
    assert g.counts_at(pts).tolist() == [1, 1, 1, 1, 0]
    # The allocation stays chunk-aligned.
    assert np.all(g._lo % CHUNK_CELLS == 0)
    assert all(s % CHUNK_CELLS == 0 for s in g._counts.shape)
    assert g._lo[0] <= -200 and g._lo[1] <= -300


def test_counts_saturate_instead_of_wrapping():
    g = CountGrid(CELL)
    g._grow(np.array([0, 0]), np.array([1, 1]))
    g._counts[0, 0] = COUNT_MAX - 1
    g.increment(np.array([[0, 0]]))
    g.increment(np.array([[0, 0]]))
    assert g.counts_at(np.array([[0.01, 0.01]]))[0] == COUNT_MAX


def test_block_is_aligned_with_counts_at_for_negative_origins():
    g = CountGrid(CELL)
    rng = np.random.default_rng(3)
    cells = np.unique(rng.integers(-90, 40, size=(200, 2)), axis=0)
    g.increment(cells)
    # An origin as a map's cell [0, 0] corner would be: index * cell, with float rounding.
    origin_idx = np.array([-97, -33])
    origin = origin_idx * CELL
    shape = (150, 90)
    block = g.block(origin, shape)
    ii, jj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    centres = origin + (np.stack([ii.ravel(), jj.ravel()], axis=1) + 0.5) * CELL
    np.testing.assert_array_equal(block.ravel(), g.counts_at(centres))
    assert block.sum() == len(cells[(cells[:, 1] >= -33) & (cells[:, 1] < 57)])


def test_block_partly_outside_the_grid_is_zero_there():
    g = CountGrid(CELL)
    g.increment(np.array([[0, 0], [1, 0]]))
    block = g.block(np.array([-0.1, -0.05]), (4, 2))  # cells x -2..1, y -1..0
    expected = np.zeros((4, 2), dtype=np.int16)
    expected[2, 1] = expected[3, 1] = 1
    np.testing.assert_array_equal(block, expected)
    # Entirely away from the allocation.
    assert not g.block(np.array([100.0, 100.0]), (3, 3)).any()


def test_clear_within_zeroes_exactly_the_cells_whose_centres_lie_within_the_radius():
    g = CountGrid(0.1)
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.0, 1.0, size=(400, 2))
    g.increment(np.unique(g.cells_of(pts), axis=0))
    centre, radius = np.array([[0.13, -0.27]]), 0.35
    before = g.counts_at(pts)
    cleared = g.clear_within(centre, radius)
    cell_centres = (g.cells_of(pts) + 0.5) * 0.1
    inside = np.hypot(*(cell_centres - centre).T) <= radius
    after = g.counts_at(pts)
    assert (after[inside] == 0).all()
    assert (after[~inside] == before[~inside]).all()
    assert cleared == len(np.unique(g.cells_of(pts[inside]), axis=0))
    assert CountGrid(0.1).clear_within(centre, radius) == 0  # an empty grid
