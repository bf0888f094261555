"""explore-lite's goal selection: blacklist box, progress timeout, replanning period, stopping."""

from __future__ import annotations

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.exploration.frontier_search import Frontier
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.mapping import FREE
from shared.mapping.voxel_map import VoxelMap
from shared.strategies import ExplorationContext, make_strategy


def frontier(x: float, y: float, size: int = 20, d: float = 1.0) -> Frontier:
    """Return a frontier with centroid (x, y) and explore_lite's cost at 5 cm."""
    return Frontier(size, (x, y), (x, y), (x, y), d, 3.0 * d * 0.05 - size * 0.05)


def ctx(now_s: float = 0.0, vmap: VoxelMap | None = None) -> ExplorationContext:
    """Return a context around an empty map at the origin."""
    return ExplorationContext(
        vmap or VoxelMap(resolution_m=0.05),
        Pose2D(),
        Boundary(Aabb((-2.0, -2.0, 0.0), (2.0, 2.0, 0.5))),
        GoalSet(0.15),
        now_s,
        np.random.default_rng(0),
    )


@pytest.fixture
def lite(monkeypatch):
    """Return an explore-lite whose frontier search returns the list in ``lite.fake``."""
    s = make_strategy("explore-lite")
    s.fake = []
    monkeypatch.setattr(s, "frontiers", lambda c: sorted(s.fake, key=lambda f: f.cost))
    return s


def test_launch_parameters() -> None:
    """explore.launch's values; replanning every 1/0.33 s; no rotation on arrival."""
    s = make_strategy("explore-lite")
    assert (s.potential_scale, s.gain_scale, s.min_frontier_size, s.progress_timeout_s) == (
        3.0,
        1.0,
        0.75,
        30.0,
    )
    assert s.reconsider_period_s == pytest.approx(1 / 0.33)
    assert s.scan_on_arrival is False and s.coordinator is None


def test_candidates_cheapest_first_and_stop_when_none(lite) -> None:
    """Goals are frontier centroids, cheapest first; no frontier: no candidate (done)."""
    lite.fake = [frontier(1.0, 0.0, 20), frontier(0.0, 1.0, 40)]
    assert lite.candidates(ctx())[:, :2].tolist() == [[0.0, 1.0], [1.0, 0.0]]
    lite.fake = []
    assert lite.candidates(ctx()).shape == (0, 3)


def test_failed_plan_blacklists_a_five_cell_box(lite) -> None:
    """A goal whose plan fails is blacklisted; frontiers within 5 cells in x and y are skipped too."""
    lite.fake = [frontier(1.0, 0.0, 40), frontier(1.2, 0.2, 30), frontier(1.0, 0.26, 20)]
    lite.on_unreachable(np.array([1.0, 0.0, 0.3]), ctx())
    assert lite.candidates(ctx())[:, :2].tolist() == [[1.0, 0.26]]


def test_no_progress_for_the_timeout_blacklists(lite) -> None:
    """The same goal with no shrinking distance for more than 30 s is blacklisted; progress resets it."""
    near, far = frontier(1.0, 0.0, 40, d=2.0), frontier(-1.0, 0.0, 20, d=2.0)
    lite.fake = [near, far]
    goal = lite.candidates(ctx(0.0))[0]
    assert lite.still_useful(goal, ctx(29.0))
    assert not lite.still_useful(goal, ctx(31.0))
    assert lite.candidates(ctx(31.0))[:, :2].tolist() == [[-1.0, 0.0]]


def test_progress_keeps_the_goal(lite) -> None:
    """A shrinking distance to the frontier counts as progress."""
    lite.fake = [frontier(1.0, 0.0, 40, d=2.0)]
    goal = lite.candidates(ctx(0.0))[0]
    for k, t in enumerate((20.0, 40.0, 60.0)):
        lite.fake = [frontier(1.0, 0.0, 40, d=1.9 - 0.1 * k)]
        assert lite.still_useful(goal, ctx(t))


def test_a_new_best_frontier_drops_the_goal(lite) -> None:
    """still_useful asks "is the current goal still the best?"."""
    lite.fake = [frontier(1.0, 0.0, 40)]
    goal = lite.candidates(ctx())[0]
    lite.fake = [frontier(1.0, 0.0, 40), frontier(0.0, 1.0, 80)]
    assert not lite.still_useful(goal, ctx(3.0))


def test_frontiers_on_the_robots_projected_map() -> None:
    """On a real map: rays cleared in all directions around the robot leave a free disc ringed by one
    frontier, centred on the robot."""
    vmap = VoxelMap(resolution_m=0.05)
    a, z = np.meshgrid(np.linspace(0, 2 * np.pi, 720, endpoint=False), np.arange(0.12, 0.5, 0.05))
    ends = np.stack([0.8 * np.cos(a).ravel(), 0.8 * np.sin(a).ravel(), z.ravel()], axis=1)
    vmap.insert_scan(np.array([0.0, 0.0, 0.3]), np.zeros((0, 3)), ends)
    assert vmap.states_at(np.array([[0.4, 0.0, 0.3]]))[0] == FREE
    (f,) = make_strategy("explore-lite").frontiers(ctx(vmap=vmap))
    assert f.size * 0.05 > 2 * np.pi * 0.7
    assert np.hypot(*f.centroid_xy) < 0.1
