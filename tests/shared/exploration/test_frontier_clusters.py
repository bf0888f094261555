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


def test_the_gain_copy_seals_a_gap_in_a_seen_face_and_leaves_unknown_floor_open():
    from shared.mapping import OCCUPIED, UNKNOWN
    from shared.mapping.viewpoint_gain import seen_voxels

    res, origin = 0.05, np.array([0.0, 0.0, 0.35])
    gap = np.array([1.025, 0.025, 0.325])  # one voxel of a seen face with no return
    ys, zs = (np.arange(-10, 10) + 0.5) * res, (np.arange(1, 10) + 0.5) * res
    face = np.array([(1.025, y, z) for y in ys for z in zs
                     if not (np.isclose(y, gap[1]) and np.isclose(z, gap[2]))])
    floor = np.array([(x, y, 0.025) for x in (np.arange(-20, -10) + 0.5) * res for y in ys])
    vmap = VoxelMap(res)
    vmap.insert_scan(origin, np.vstack([face, floor]), np.zeros((0, 3)))
    fc = FrontierClusters()
    fc.update(vmap, AREA)
    lo = fc.lo_corner_m
    raw, _ = vmap.states_box(tuple(lo + res / 2), tuple(lo + (np.asarray(fc.gain_states.shape) - 0.5) * res))
    ray = ((gap - origin) / np.linalg.norm(gap - origin))[None, :]
    past_face = (lo[0] + (np.arange(raw.shape[0]) + 0.5) * res > 1.05)[:, None, None]
    behind = [int((seen_voxels(s, lo, res, origin, ray, 0.45, 3.0) & past_face).sum())
              for s in (raw, fc.gain_states)]
    assert behind[0] > 20 and behind[1] == 0  # through the gap, the face's inside counted; sealed, nothing
    ij = np.floor((gap - lo) / res).astype(int)
    assert raw[tuple(ij)] == UNKNOWN and fc.gain_states[tuple(ij)] == OCCUPIED
    beside_floor = np.floor((np.array([-1.025, 0.025, 0.025]) - lo) / res).astype(int)  # next to seen floor
    assert raw[tuple(beside_floor)] == UNKNOWN and fc.gain_states[tuple(beside_floor)] == UNKNOWN
