"""ObstacleMemory: a column hit in the height band in ``min_hits`` frames stays an obstacle."""

from __future__ import annotations

import numpy as np

from shared.robot.obstacle_memory import ObstacleMemory

CELL = 0.05


def _mem(min_hits: int = 2) -> ObstacleMemory:
    return ObstacleMemory(CELL, 0.08, 0.55, min_hits=min_hits)


def test_a_column_becomes_an_obstacle_after_min_hits_frames():
    m = _mem()
    frame = np.array([[1.02, 0.52, 0.3]])
    m.add_hits(frame)
    assert not m.obstacle_at(np.array([[1.02, 0.52]]))[0]
    m.add_hits(frame)
    assert m.obstacle_at(np.array([[1.02, 0.52]]))[0]
    assert not m.obstacle_at(np.array([[1.08, 0.52]]))[0]


def test_many_hits_in_one_frame_count_once():
    m = _mem()
    m.add_hits(np.array([[1.01, 0.51, 0.1], [1.02, 0.52, 0.2], [1.03, 0.53, 0.4]]))
    assert not m.obstacle_at(np.array([[1.02, 0.52]]))[0]


def test_hits_outside_the_height_band_are_ignored():
    m = _mem(min_hits=1)
    m.add_hits(np.array([[0.0, 0.0, 0.02], [0.5, 0.5, 0.9], [1.0, 1.0, 0.3]]))  # floor, overhead, body
    probe = np.array([[0.01, 0.01], [0.51, 0.51], [1.01, 1.01]])
    assert m.obstacle_at(probe).tolist() == [False, False, True]
    m.add_hits(np.zeros((0, 3)))  # an empty frame is fine


def test_block_matches_obstacle_at():
    m = _mem(min_hits=1)
    m.add_hits(np.array([[-0.52, -0.27, 0.3], [0.13, 0.02, 0.3]]))
    origin = np.array([-20, -10]) * CELL
    block = m.block(origin, (30, 20))
    assert block.sum() == 2
    assert block[(-11) - (-20), (-6) - (-10)]
    assert block[2 - (-20), 0 - (-10)]


def test_forget_within_clears_the_columns_near_the_points_only():
    m = _mem(min_hits=1)
    ring = np.array([[1.0 + 0.2 * np.cos(a), 1.0 + 0.2 * np.sin(a), 0.3] for a in np.linspace(0, 6.2, 40)])
    wall = np.array([[1.0 + 0.6, 1.0, 0.3]])  # 0.6 m from the centre: beyond the radius
    m.add_hits(np.concatenate([ring, wall]))
    cleared = m.forget_within(np.array([[1.0, 1.0]]), 0.23)
    assert cleared > 0
    assert not m.obstacle_at(ring[:, :2]).any()
    assert m.obstacle_at(wall[:, :2]).all()
    assert m.forget_within(np.array([[1.0, 1.0]]), 0.23) == 0  # nothing left to forget
    assert m.forget_within(np.zeros((0, 2)), 0.23) == 0
