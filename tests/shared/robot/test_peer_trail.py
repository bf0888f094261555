"""PeerTrail: an unplaced peer's reported positions, decimated and bounded; and the robot forgetting its
memory along a trail once the peer's start is known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Aabb, Pose2D
from shared.robot.peer_trail import PeerTrail
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.oens import Oens


def test_positions_closer_than_the_spacing_to_the_last_kept_are_skipped():
    t = PeerTrail(spacing_m=0.1)
    for x in (0.0, 0.05, 0.11, 0.15, 0.3):
        t.add(x, 0.0)
    np.testing.assert_allclose(t.points(), [[0.0, 0.0], [0.11, 0.0], [0.3, 0.0]])


def test_non_finite_positions_are_dropped():
    t = PeerTrail()
    t.add(math.nan, 0.0)
    t.add(0.0, math.inf)
    assert len(t) == 0
    assert t.points().shape == (0, 2)


def test_a_full_trail_is_thinned_keeping_its_start():
    t = PeerTrail(spacing_m=0.1, max_points=10)
    for i in range(40):
        t.add(0.2 * i, 0.0)
    assert len(t) <= 10
    assert t.points()[0].tolist() == [0.0, 0.0]
    assert t.thinned >= 1 and t.spacing_m > 0.1


@pytest.mark.parametrize("spacing, cap", [(0.0, 10), (math.nan, 10), (0.1, 1)])
def test_bad_settings_are_refused(spacing, cap):
    with pytest.raises(ValueError):
        PeerTrail(spacing, cap)


def test_the_robot_forgets_its_memory_along_a_trail_moved_into_its_frame():
    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    a = np.linspace(0.0, 2 * math.pi, 48, endpoint=False)
    body = np.column_stack([1.0 + 0.19 * np.cos(a), 2.0 + 0.19 * np.sin(a), np.full_like(a, 0.3)])
    wall = np.array([[1.0, 2.6, 0.3]])
    for _ in range(2):
        r.memory.add_hits(np.concatenate([body, wall]))
    # The peer started at fleet (1, 2) facing -x; its own-frame origin is that start.
    cleared = r.forget_peer_trail(Pose2D(1.0, 2.0, math.pi), np.array([[0.0, 0.0]]))
    assert cleared > 0 and r.peer_trail_cells_cleared == cleared
    assert not r.memory.obstacle_at(body[:, :2]).any()
    assert r.memory.obstacle_at(wall[:, :2])[0]


def test_the_robot_forgets_the_body_in_its_map_too():
    """The peer's body seen at its start is OCCUPIED in the 3D map as well; along the trail those voxels
    become unknown again (a wall beside them stays), so the planner no longer keeps around a phantom."""
    from shared.mapping import OCCUPIED, UNKNOWN

    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    a = np.linspace(-0.6, 0.6, 24)
    near_side = [1.0 - 0.19 * np.cos(a), 2.0 + 0.19 * np.sin(a), np.full_like(a, 0.3)]
    body = np.column_stack(near_side)
    wall = np.array([[1.0, 2.6, 0.3]])
    for _ in range(3):
        r.map.insert_scan(np.array([0.0, 2.0, 0.3]), np.concatenate([body, wall]), np.empty((0, 3)))
    assert (r.map.states_at(body) == OCCUPIED).all()
    before = r.map.scan_count
    r.forget_peer_trail(Pose2D(1.0, 2.0, math.pi), np.array([[0.0, 0.0]]))
    assert (r.map.states_at(body) == UNKNOWN).all()
    assert r.map.states_at(wall)[0] == OCCUPIED
    assert r.peer_trail_voxels_forgotten >= len(np.unique(np.floor(body / 0.05), axis=0))
    assert r.map.scan_count > before  # a change the incremental consumers see
    assert len(r.map.changed_blocks_since(before)) > 0
