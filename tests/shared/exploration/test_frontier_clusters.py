"""Frontier clusters: the incremental update equals a rebuild, and the frontier is Algorithm 1's."""

from __future__ import annotations

import math

import numpy as np

from shared.boundary import Boundary
from shared.exploration.frontier_clusters import FrontierClusters
from shared.exploration.unexplored_clusters import frontier_voxels
from shared.geometry import Aabb
from shared.mapping.voxel_map import BLOCK_VOXELS, VoxelMap
from tests.shared.exploration.scan_world import scan

AREA = Boundary(Aabb((-2.5, -2.5, 0.0), (2.5, 2.5, 0.5)))


def _state(fc: FrontierClusters):
    return fc.frontier.copy(), [(c.tile, c.voxels, c.centroid) for c in fc.clusters()]


def test_incremental_update_equals_rebuild_and_touches_only_changed_tiles():
    vmap = VoxelMap(0.05)
    inc = FrontierClusters()
    poses = [(-1.5, -1.5, 0.8), (-1.5, -1.5, 1.6), (-0.5, -1.2, 0.3), (0.8, -1.0, 1.2), (1.2, 0.5, 2.5)]
    all_tiles = math.ceil(5.0 / (0.05 * BLOCK_VOXELS)) ** 2
    touched = []
    for x, y, yaw in poses:
        scan(vmap, x, y, yaw)
        inc.update(vmap, AREA)
        touched.append(inc.last_update_tiles)
        fresh = FrontierClusters()
        fresh.update(vmap, AREA)
        (fa, ca), (fb, cb) = _state(inc), _state(fresh)
        assert np.array_equal(fa, fb)
        assert ca == cb
        assert np.array_equal(inc.gain_states, fresh.gain_states)
    assert inc.frontier_count() > 0 and len(inc.clusters()) > 0
    assert max(touched[1:]) < all_tiles  # later frames recompute only the tiles they changed
    inc.update(vmap, AREA)  # nothing changed: nothing recomputed, same clusters
    assert _state(inc)[1] == _state(fresh)[1]


def test_frontier_is_unknown_next_to_free_inside_the_area():
    vmap = VoxelMap(0.05)
    scan(vmap, 0.0, 0.0, 0.0)
    scan(vmap, 0.0, 0.0, 2.0)
    fc = FrontierClusters()
    fc.update(vmap, AREA)
    states, _ = vmap.states_box((-2.5 - 0.025, -2.5 - 0.025, -0.025), (2.5 + 0.025, 2.5 + 0.025, 0.525))
    want = frontier_voxels(states)[1:-1, 1:-1, 1:-1]
    assert fc.frontier.shape == want.shape
    assert np.array_equal(fc.frontier, want)
    for c in fc.clusters():
        assert c.voxels >= fc.settings.min_cluster_voxels
        assert all(lo <= m <= hi for lo, m, hi in zip(c.lo, c.centroid, c.hi, strict=True))


def test_map_reports_the_blocks_a_scan_changed():
    vmap = VoxelMap(0.05)
    scan(vmap, 0.0, 0.0, 0.0)
    first = vmap.scan_count
    assert len(vmap.changed_blocks_since(0)) > 0
    assert len(vmap.changed_blocks_since(first)) == 0
    scan(vmap, 1.0, 0.0, 0.0)  # looking +x from x = 1: nothing changes behind x = 0.5
    blocks = vmap.changed_blocks_since(first)
    assert len(blocks) > 0
    assert blocks[:, 0].min() * 0.05 >= 0.5 - 2 * 0.05 - BLOCK_VOXELS * 0.05
