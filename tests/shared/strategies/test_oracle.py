"""oracle: set cover, 2-opt and grid distances on hand-made cases, and a tour that covers a small world."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from shared.knowledge import WorldKnowledge
from shared.strategies.oracle import (
    Oracle,
    greedy_set_cover,
    grid_graph,
    nearest_neighbour_tour,
    seen_voxels,
    tour_length,
    two_opt,
)
from shared.world import parse_world

SMALL_WORLD = """\
format: octofleet-world/1
name: oracle-small
arena: {min: [-1.5, -1.5], max: [1.5, 1.5]}
evaluation: {min: [-1.4, -1.4, 0.0], max: [1.4, 1.4, 0.5]}
obstacles:
  - {shape: box, center: [0.3, 0.2, 0.3], size: [0.5, 0.7, 0.6]}
starts:
  - [-1.0, -1.0, 0]
"""


def test_greedy_set_cover_takes_the_biggest_gain_first() -> None:
    """Sets {0..5}, {4..7}, {6, 7}: the first two cover everything; a gain below the minimum stops."""
    sets = [np.arange(6), np.arange(4, 8), np.array([6, 7])]
    assert greedy_set_cover(sets, 8, 1) == [0, 1]
    assert greedy_set_cover(sets, 8, 3) == [0]


def test_two_opt_removes_a_crossing() -> None:
    """A tour that crosses itself is uncrossed; the first node stays first."""
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])
    dist = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    crossed = [0, 2, 1, 3]
    better = two_opt(crossed, dist)
    assert better[0] == 0 and tour_length(better, dist) == pytest.approx(3.0)
    assert nearest_neighbour_tour(dist, 0) == [0, 1, 2, 3]


def test_grid_distances_go_round_walls_without_cutting_corners() -> None:
    """Straight runs cost their length; a wall forces a detour; diagonals need both side cells free."""
    free = np.ones((5, 5), dtype=bool)
    g = grid_graph(free, 0.1)
    assert dijkstra(g, indices=0)[4 * 5 + 0] == pytest.approx(0.4)
    assert dijkstra(g, indices=0)[4 * 5 + 4] == pytest.approx(0.4 * np.sqrt(2))
    free[1, 0:4] = False
    d = dijkstra(grid_graph(free, 0.1), indices=0)[2 * 5 + 0]
    assert d > 0.6


def test_tour_covers_the_explorable_volume(monkeypatch, tmp_path) -> None:
    """The viewpoints of the tour, with the start, see ≥ 99 % of the small world's explorable volume."""
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))
    from sim.raycast import Open3dRaycaster
    from sim.truth import TruthSettings, cached_explorable_volume
    from sim.world_knowledge import TrueWorldKnowledge

    world = parse_world(SMALL_WORLD, "<test>")
    oracle = Oracle(knowledge=TrueWorldKnowledge(world), initial_pose_world=world.start_pose(0).as_tuple())
    tour = oracle.cached_tour()
    assert len(tour) >= 1
    explorable = cached_explorable_volume(world, TruthSettings())
    points = np.vstack([np.array([world.starts[0][:2]]), tour])
    seen = np.zeros(explorable.mask.size, dtype=bool)
    for s in seen_voxels(Open3dRaycaster(world), points, oracle.headings, explorable, TruthSettings().sensor):
        seen[s] = True
    assert seen.sum() >= 0.99 * explorable.count
    assert np.allclose(oracle.cached_tour(), tour)


class FixedKnowledge(WorldKnowledge):
    """A stand-in for the truth that no test here asks: the tour is set by hand."""

    def __init__(self, world) -> None:
        self.world = world

    def explorable_volume(self):
        raise AssertionError("not used")

    def reachable_floor(self, clearance_m):
        raise AssertionError("not used")

    def raycaster(self):
        raise AssertionError("not used")

    def memo(self, key, compute):
        return compute()


def test_oracle_refuses_to_run_without_the_truth() -> None:
    with pytest.raises(ValueError, match="ground truth"):
        Oracle()


def test_goals_are_in_the_robots_frame() -> None:
    """A robot starting at (1, 2) facing +y gets world viewpoint (1, 3) as local (1, 0)."""
    world = parse_world(SMALL_WORLD, "<test>")
    oracle = Oracle(knowledge=FixedKnowledge(world), initial_pose_world=(1.0, 2.0, np.pi / 2))
    oracle.tour_world = np.array([[1.0, 3.0]])
    assert oracle.tour_local()[0, :2] == pytest.approx([1.0, 0.0])
    oracle.on_finished(oracle.tour_local()[0], None)
    assert oracle.tour_local().shape == (0, 3)
