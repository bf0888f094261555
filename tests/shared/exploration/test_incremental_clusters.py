"""IncrementalClusters gives unexplored_clusters' goals on random update sequences, evaluating less."""

from __future__ import annotations

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.exploration.goal_set import GoalSet
from shared.exploration.incremental_clusters import IncrementalClusters
from shared.exploration.unexplored_clusters import ClusterGoalSettings, unexplored_clusters
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap


def _random_scan(rng: np.random.Generator, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return a small random scan (origin, hits, max-range ends) near ``centre``: a few short rays."""
    origin = np.array([*(centre + rng.uniform(-0.5, 0.5, 2)), rng.uniform(0.2, 0.4)])
    n = int(rng.integers(5, 60))
    ends = origin + rng.normal(0.0, 1.0, (n, 3)) * np.array([0.8, 0.8, 0.15])
    split = int(rng.integers(0, n + 1))
    return origin, ends[:split], ends[split:]


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("seed", range(4))
def test_incremental_equals_full_evaluation_on_random_updates(seed: int) -> None:
    rng = np.random.default_rng(seed)
    settings = ClusterGoalSettings(
        cluster_size_m=(0.25, 0.2, 0.25), frontier_only=bool(seed % 2 == 0), skip_obstacle_columns=seed != 1
    )
    yaw = 0.0 if seed < 2 else 0.4
    boundary = Boundary(Aabb((-2.1, -1.9, 0.0), (2.3, 2.0, 0.5)), Pose2D(0.1, -0.2, yaw))
    vmap, unreachable = VoxelMap(0.05), GoalSet(0.15)
    inc = IncrementalClusters(settings)
    centres = rng.uniform(-2.0, 2.0, (3, 2))  # a few robots' neighbourhoods
    evaluated = []
    for step in range(40):
        for _ in range(int(rng.integers(0, 3))):
            vmap.insert_scan(*_random_scan(rng, centres[int(rng.integers(0, len(centres)))]))
        if step == 20:
            boundary = Boundary(Aabb((-1.5, -1.7, 0.0), (2.0, 1.6, 0.5)), Pose2D(-0.1, 0.0, yaw))
        full = unexplored_clusters(vmap, boundary, unreachable, settings)
        if step % 7 == 3 and len(full):
            unreachable.add(full[int(rng.integers(0, len(full)))])
            full = unexplored_clusters(vmap, boundary, unreachable, settings)
        assert _same(inc.goals(vmap, boundary, unreachable), full), f"step {step}"
        evaluated.append(inc.last_clusters_evaluated)
    assert inc.full_evaluations == 2  # the first call and the new boundary
    whole = max(evaluated)
    assert 0 < np.median(evaluated) < whole  # the other calls evaluated only part of the area


def test_a_new_map_object_is_evaluated_whole() -> None:
    rng = np.random.default_rng(7)
    settings = ClusterGoalSettings()
    boundary = Boundary(Aabb((-2.0, -2.0, 0.0), (2.0, 2.0, 0.5)))
    inc, unreachable = IncrementalClusters(settings), GoalSet(0.15)
    first = VoxelMap(0.05)
    for _ in range(5):
        first.insert_scan(*_random_scan(rng, np.zeros(2)))
    inc.goals(first, boundary, unreachable)
    rebuilt = VoxelMap(0.05)  # e.g. the server rebuilding its merged map: fewer scans, other voxels
    rebuilt.insert_scan(*_random_scan(rng, np.array([1.0, 1.0])))
    got = inc.goals(rebuilt, boundary, unreachable)
    assert _same(got, unexplored_clusters(rebuilt, boundary, unreachable, settings))
    assert inc.full_evaluations == 2
