import numpy as np
import pytest

from shared.exploration.cluster_goals import cluster_goals, cluster_voxels, remove_unreachable
from shared.exploration.goal_set import GoalSet
from shared.mapping import FREE, OCCUPIED, UNKNOWN


def brute_force(states, origin, res, csize, frac, require=None):
    """Algorithm 1 as the thesis writes it: loop over clusters, count unknown voxels."""
    c = cluster_voxels(csize, res)
    out = []
    for i in range(0, states.shape[0], c[0]):
        for j in range(0, states.shape[1], c[1]):
            for k in range(0, states.shape[2], c[2]):
                block = states[i : i + c[0], j : j + c[1], k : k + c[2]]
                if require is not None and not require[i : i + c[0], j : j + c[1], k : k + c[2]].any():
                    continue
                if np.count_nonzero(block == UNKNOWN) >= frac * block.size:
                    hi = np.array([i, j, k]) + np.array(block.shape)
                    out.append(origin + 0.5 * (np.array([i, j, k]) + hi) * res)
    return np.array(out).reshape(-1, 3)


def test_cluster_voxels_rounds_and_floors_at_one():
    assert cluster_voxels((0.5, 0.26, 0.01), 0.1) == (5, 3, 1)


def test_known_fractions_and_threshold_edge():
    states = np.full((4, 2, 1), FREE, dtype=np.int8)
    states[0:2, 0, 0] = UNKNOWN  # cluster 0: 2 of 4 unknown -> 0.5
    states[2, :, 0] = UNKNOWN
    states[3, 0, 0] = UNKNOWN  # cluster 1: 3 of 4 -> 0.75
    origin = np.array([1.0, -1.0, 0.0])
    got = cluster_goals(states, origin, 0.5, (1.0, 1.0, 0.5), 0.5)
    np.testing.assert_allclose(got, [[1.5, -0.5, 0.25], [2.5, -0.5, 0.25]])
    got = cluster_goals(states, origin, 0.5, (1.0, 1.0, 0.5), 0.75)
    np.testing.assert_allclose(got, [[2.5, -0.5, 0.25]])
    assert len(cluster_goals(states, origin, 0.5, (1.0, 1.0, 0.5), 0.76)) == 0


def test_occupied_is_not_unknown():
    states = np.full((2, 2, 2), OCCUPIED, dtype=np.int8)
    assert len(cluster_goals(states, np.zeros(3), 0.1, (0.2, 0.2, 0.2), 0.1)) == 0
    states[0, 0, 0] = UNKNOWN
    assert len(cluster_goals(states, np.zeros(3), 0.1, (0.2, 0.2, 0.2), 0.125)) == 1


def test_partial_edge_cluster_counts_existing_voxels_only():
    states = np.full((5, 3, 1), FREE, dtype=np.int8)
    states[4, 0:2, 0] = UNKNOWN  # edge cluster x=4 (1 wide) and y=0..1: 2 of 2 unknown -> 1.0
    got = cluster_goals(states, np.zeros(3), 1.0, (2.0, 2.0, 1.0), 1.0)
    np.testing.assert_allclose(got, [[4.5, 1.0, 0.5]])
    states[4, 2, 0] = UNKNOWN  # corner cluster x=4, y=2: a single voxel, all unknown
    got = cluster_goals(states, np.zeros(3), 1.0, (2.0, 2.0, 1.0), 1.0)
    np.testing.assert_allclose(got, [[4.5, 1.0, 0.5], [4.5, 2.5, 0.5]])


def test_order_is_x_major():
    states = np.full((4, 4, 2), UNKNOWN, dtype=np.int8)
    got = cluster_goals(states, np.zeros(3), 1.0, (2.0, 2.0, 1.0), 0.5)
    expected = [[x, y, z] for x in (1.0, 3.0) for y in (1.0, 3.0) for z in (0.5, 1.5)]
    np.testing.assert_allclose(got, expected)


def test_empty_block():
    assert cluster_goals(np.zeros((0, 3, 3), np.int8), np.zeros(3), 0.1, (1, 1, 1), 0.5).shape == (0, 3)


@pytest.mark.parametrize("seed", range(5))
def test_matches_brute_force_on_random_maps(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(rng.integers(1, 14, size=3))
    states = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=shape, p=[0.5, 0.3, 0.2])
    origin = rng.normal(size=3)
    csize = tuple(rng.integers(1, 5, size=3) * 0.1)
    frac = float(rng.choice([0.25, 0.5, 0.6, 1.0]))
    np.testing.assert_allclose(
        cluster_goals(states, origin, 0.1, csize, frac), brute_force(states, origin, 0.1, csize, frac)
    )


@pytest.mark.parametrize("seed", range(5))
def test_matches_brute_force_with_a_required_mask_on_strided_maps(seed):
    rng = np.random.default_rng(100 + seed)
    shape = tuple(rng.integers(2, 16, size=3))
    states = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=shape, p=[0.5, 0.3, 0.2])
    states = states[::-1, :, ::2]  # a strided view, as the incremental evaluator's regions are
    require = rng.random(states.shape) < 0.1
    origin = rng.normal(size=3)
    csize = tuple(rng.integers(1, 5, size=3) * 0.1)
    frac = float(rng.choice([0.25, 0.5, 1.0]))
    np.testing.assert_allclose(
        cluster_goals(states, origin, 0.1, csize, frac, require),
        brute_force(states, origin, 0.1, csize, frac, require),
    )


def test_remove_unreachable():
    goals = np.array([[0.0, 0.0, 0.2], [1.0, 0.0, 0.2], [2.0, 0.0, 0.2]])
    unreachable = GoalSet.from_list([[1.05, 0.0, 0.7]], tolerance_m=0.1)
    np.testing.assert_allclose(remove_unreachable(goals, unreachable), goals[[0, 2]])
