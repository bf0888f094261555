"""VoxelMap: OctoMap update rules on hand-made rays, queries, growth, and agreement with OctoMap itself."""

import numpy as np
import octomap
import pytest

from services.bench.mapping_bench import room_ranges
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import CHUNK_VOXELS, OccupancyParams, VoxelMap, logodds
from shared.sensor import SensorSpec, ranges_to_points

RES = 0.05
NO_POINTS = np.zeros((0, 3))
HIT = np.float32(logodds(OccupancyParams().prob_hit))
MISS = np.float32(logodds(OccupancyParams().prob_miss))
CLAMP_HI = np.float32(logodds(OccupancyParams().clamp_max))


def centre(i: int, j: int, k: int) -> np.ndarray:
    """Return the centre (metres) of voxel (i, j, k) at RES."""
    return (np.array([i, j, k], dtype=np.float64) + 0.5) * RES


def row(i_values, j: int = 0, k: int = 10) -> np.ndarray:
    """Return the centres of voxels (i, j, k) for each i."""
    return np.array([centre(i, j, k) for i in i_values])


ORIGIN = centre(0, 0, 10)  # rays along +x from here stay in voxel row j = 0, k = 10


def test_hit_ray_frees_the_voxels_before_the_end_and_occupies_the_end():
    vmap = VoxelMap(RES)
    vmap.insert_scan(ORIGIN, centre(20, 0, 10)[None], NO_POINTS)
    states = vmap.states_at(row(range(22)))
    assert np.all(states[:20] == FREE)
    assert states[20] == OCCUPIED
    assert states[21] == UNKNOWN
    assert vmap.states_at(centre(5, 1, 10)[None])[0] == UNKNOWN
    assert vmap.count_known() == 21


def test_max_range_ray_clears_without_touching_its_end_voxel():
    vmap = VoxelMap(RES)
    vmap.insert_scan(ORIGIN, NO_POINTS, centre(20, 0, 10)[None])
    states = vmap.states_at(row(range(21)))
    assert np.all(states[:20] == FREE)
    assert states[20] == UNKNOWN  # computeRayKeys excludes the end key for max-range rays too
    assert vmap.count_known() == 20


def test_repeated_hits_saturate_at_clamp_max():
    vmap = VoxelMap(RES)
    end = centre(20, 0, 10)[None]
    vmap.insert_scan(ORIGIN, end, NO_POINTS)
    assert vmap.logodds_at(end)[0] == HIT
    for _ in range(10):
        vmap.insert_scan(ORIGIN, end, NO_POINTS)
    assert vmap.logodds_at(end)[0] == CLAMP_HI


def test_saturated_voxel_is_freed_by_enough_misses():
    vmap = VoxelMap(RES)
    wall = centre(20, 0, 10)
    for _ in range(20):
        vmap.insert_scan(ORIGIN, wall[None], NO_POINTS)
    # Clamped at 3.51 log-odds, each miss adds -0.405: the 9th miss takes it below 0.
    for n_misses in range(1, 10):
        vmap.insert_scan(ORIGIN, centre(30, 0, 10)[None], NO_POINTS)
        expected = FREE if n_misses == 9 else OCCUPIED
        assert vmap.states_at(wall[None])[0] == expected, n_misses


def test_occupied_wins_and_each_voxel_updates_once_per_scan():
    vmap = VoxelMap(RES)
    near, far = centre(20, 0, 10), centre(30, 0, 10)
    vmap.insert_scan(ORIGIN, np.array([far, near]), far[None] + [0.2, 0.0, 0.0])
    values = vmap.logodds_at(np.array([near, centre(10, 0, 10), far]))
    assert values[0] == HIT  # also on the far rays' path: gets only the hit update
    assert values[1] == MISS  # crossed by three rays, updated once
    assert values[2] == HIT  # the max-range ray's free update loses to the hit


def test_grid_grows_in_aligned_chunks_and_keeps_its_contents():
    vmap = VoxelMap(RES)
    vmap.insert_scan(ORIGIN, centre(20, 0, 10)[None], NO_POINTS)
    before = vmap.states_at(row(range(22)))
    (lo0, hi0) = vmap.extent()
    far_origin = np.array([10.0, -7.0, 0.5])
    vmap.insert_scan(far_origin, (far_origin + [1.0, -0.5, 0.0])[None], NO_POINTS)
    lo1, hi1 = vmap.extent()
    assert lo1[0] <= lo0[0] and lo1[1] < lo0[1] and hi1[0] > hi0[0] and hi1[1] <= hi0[1]
    assert (lo1[2], hi1[2]) == (lo0[2], hi0[2])
    assert all(v % CHUNK_VOXELS == 0 for v in lo1[:2] + hi1[:2])
    np.testing.assert_array_equal(vmap.states_at(row(range(22))), before)
    assert vmap.states_at((far_origin + [1.0, -0.5, 0.0])[None])[0] == OCCUPIED


def test_points_outside_the_z_range_still_clear_the_part_inside():
    vmap = VoxelMap(RES, z_min_m=-0.2, z_max_m=1.8)
    above = np.array([1.525, 0.025, 3.0])
    below = np.array([-1.525, 0.025, -1.0])
    vmap.insert_scan(ORIGIN, np.array([above, below]), NO_POINTS)
    states, _ = vmap.states_box((-3.0, -1.0, -1.0), (3.0, 1.0, 3.0))
    assert not np.any(states == OCCUPIED)
    inside = ORIGIN + (1.5 - ORIGIN[2]) / (above[2] - ORIGIN[2]) * (above - ORIGIN)  # on the ray, z = 1.5 m
    assert vmap.states_at(np.array([inside, above, below])).tolist() == [FREE, UNKNOWN, UNKNOWN]
    assert vmap.extent()[0][2] == -4 and vmap.extent()[1][2] == 36  # z voxels cover [-0.2, 1.8)


def test_max_range_cuts_long_hits_to_free_space():
    vmap = VoxelMap(RES, max_range_m=1.0)
    vmap.insert_scan(ORIGIN, centre(40, 0, 10)[None], NO_POINTS)
    states = vmap.states_at(row(range(41)))
    assert np.all(states[:20] == FREE)  # cut at x = 1.025 m, inside voxel 20, which is excluded
    assert np.all(states[20:] == UNKNOWN)


def test_states_box_and_projection_report_voxels_by_their_centres():
    vmap = VoxelMap(RES)
    vmap.insert_scan(ORIGIN, centre(20, 0, 10)[None], NO_POINTS)
    states, corner = vmap.states_box((0.0, 0.0, 0.5), (1.1, 0.05, 0.55))
    assert states.shape == (22, 1, 1)
    np.testing.assert_allclose(corner, [0.0, 0.0, 0.5])
    assert states[:, 0, 0].tolist() == [FREE] * 20 + [OCCUPIED, UNKNOWN]

    grid, corner_xy = vmap.project_2d(0.0, 1.0, (0.0, -0.05), (1.1, 0.05))
    assert grid.shape == (22, 2)
    np.testing.assert_allclose(corner_xy, [0.0, -0.05])
    assert grid[:, 1].tolist() == [FREE] * 20 + [OCCUPIED, UNKNOWN]
    assert np.all(grid[:, 0] == UNKNOWN)

    outside, _ = vmap.states_box((50.0, 50.0, 0.0), (50.5, 50.5, 0.5))
    assert outside.shape == (10, 10, 10) and np.all(outside == UNKNOWN)


def test_known_mask_and_copy():
    vmap = VoxelMap(RES)
    vmap.insert_scan(ORIGIN, centre(20, 0, 10)[None], NO_POINTS)
    mask = vmap.known_mask((-1, 0, 10), (23, 1, 1))
    assert mask[:, 0, 0].tolist() == [False] + [True] * 21 + [False]
    twin = vmap.copy()
    twin.insert_scan(ORIGIN, NO_POINTS, centre(0, 30, 10)[None])
    assert twin.count_known() > vmap.count_known() == 21


# -- agreement with the OctoMap library -------------------------------------------------------------------


def octomap_labels(tree: octomap.OcTree, lo_index: np.ndarray, shape: tuple) -> np.ndarray:
    """Return OctoMap's -1/0/1 labels at the centres of a block of voxels (global indices)."""
    idx = np.indices(shape).reshape(3, -1).T + lo_index
    return tree.getLabels((idx + 0.5) * tree.getResolution()).reshape(shape)


def compare_with_octomap(vmap: VoxelMap, tree: octomap.OcTree) -> tuple[float, int]:
    """Return the share of voxels known to either map that both classify alike, and that voxel count."""
    known_lo, known_hi = _known_bounds(vmap)
    tree_lo = np.floor(np.asarray(tree.getMetricMin()) / RES + 1e-6).astype(np.int64)
    tree_hi = np.floor(np.asarray(tree.getMetricMax()) / RES + 1e-6).astype(np.int64)
    z_lo, z_hi = vmap.extent()[0][2], vmap.extent()[1][2]  # compare within our map's fixed z range
    lo = np.maximum(np.minimum(known_lo, tree_lo), [-(10**6), -(10**6), z_lo])
    hi = np.minimum(np.maximum(known_hi, tree_hi), [10**6, 10**6, z_hi])
    shape = tuple(int(v) for v in hi - lo)
    ours, _ = vmap.states_box(tuple((lo + 0.5) * RES), tuple((hi - 0.5) * RES))
    theirs = octomap_labels(tree, lo, shape)
    union = (ours != UNKNOWN) | (theirs != UNKNOWN)
    return float(np.mean(ours[union] == theirs[union])), int(union.sum())


def _known_bounds(vmap: VoxelMap) -> tuple[np.ndarray, np.ndarray]:
    """Return the (lowest, one-past-highest) global index box of the map's known voxels."""
    lo, hi = vmap.extent()
    known = np.argwhere(vmap.known_mask(lo, tuple(h - low for h, low in zip(hi, lo, strict=True))))
    return known.min(axis=0) + lo, known.max(axis=0) + 1 + lo


def insert_into_both(vmap: VoxelMap, tree: octomap.OcTree, origin, hits, ends, max_range: float) -> None:
    """Insert one scan into both maps; OctoMap sees max-range ends as points beyond its maxrange."""
    directions = (ends - origin) / np.linalg.norm(ends - origin, axis=1, keepdims=True)
    beyond = origin + directions * (max_range + 1.0)  # cut back to max_range by insertPointCloud
    tree.insertPointCloud(np.vstack([hits, beyond]).astype(np.float64), origin.astype(np.float64), max_range)
    vmap.insert_scan(origin, hits, ends)


POSES = [(0.5, 0.3, 0.3), (-1.0, -1.0, 1.2), (2.0, 1.5, -2.5), (0.0, 1.0, 3.0), (-2.0, 0.0, -0.4)]


def test_room_scans_agree_with_octomap():
    spec = SensorSpec()
    rng = np.random.default_rng(1)
    vmap, tree = VoxelMap(RES), octomap.OcTree(RES)
    for x, y, yaw in POSES:
        origin, hits, ends = ranges_to_points(spec, room_ranges(spec, x, y, yaw, rng), x, y, yaw)
        insert_into_both(vmap, tree, origin, hits, ends, spec.max_range_m)
    agreement, n_voxels = compare_with_octomap(vmap, tree)
    print(f"room scans: OctoMap agreement {agreement:.5%} over {n_voxels} voxels")
    assert n_voxels > 50_000
    assert agreement >= 0.99


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_clouds_agree_with_octomap(seed):
    """Both maps get the same max range: points beyond it become cut, free-only rays in both."""
    rng = np.random.default_rng(seed)
    vmap, tree = VoxelMap(RES, max_range_m=2.0), octomap.OcTree(RES)
    for _ in range(4):
        origin = rng.uniform([-1.0, -1.0, 0.2], [1.0, 1.0, 1.2])
        points = origin + rng.normal(size=(1500, 3)) * [1.5, 1.5, 0.3]
        points[:, 2] = np.clip(points[:, 2], -0.15, 1.75)
        tree.insertPointCloud(points, origin, 2.0)
        vmap.insert_scan(origin, points, NO_POINTS)
    agreement, n_voxels = compare_with_octomap(vmap, tree)
    print(f"random clouds (seed {seed}): OctoMap agreement {agreement:.5%} over {n_voxels} voxels")
    assert agreement >= 0.99


def test_project_2d_equals_the_column_rule_over_states_box():
    """The compiled projection says what the states do: OCCUPIED if any voxel of the column is, else FREE
    if any is known, else UNKNOWN (a scanned room, over a box wider than the map)."""
    vmap = VoxelMap(0.05)
    spec = SensorSpec()
    for yaw in (0.0, 2.1, 4.2):
        vmap.insert_scan(*ranges_to_points(spec, room_ranges(spec, 0.2, -0.1, yaw), 0.2, -0.1, yaw))
    lo, hi = (-4.0, -3.5), (3.7, 4.1)
    grid, corner = vmap.project_2d(0.05, 0.6, lo, hi)
    states, corner3 = vmap.states_box((lo[0], lo[1], 0.05), (hi[0], hi[1], 0.6))
    want = np.where((states == OCCUPIED).any(axis=2), OCCUPIED,
                    np.where((states != UNKNOWN).any(axis=2), FREE, UNKNOWN))
    assert (want == FREE).any() and (want == OCCUPIED).any() and (want == UNKNOWN).any()
    np.testing.assert_allclose(corner, corner3[:2])
    assert np.array_equal(grid, want)


def test_forget_occupied_within_makes_only_nearby_occupied_band_voxels_unknown():
    m = VoxelMap(0.05)
    hits = np.array([[1.0, 0.0, 0.3], [1.0, 0.0, 1.2], [1.5, 0.0, 0.3]])
    for _ in range(3):
        m.insert_scan(np.array([0.0, 0.0, 0.3]), hits, np.empty((0, 3)))
    free_pt = np.array([[0.5, 0.0, 0.3]])
    assert (m.states_at(hits) == OCCUPIED).all() and m.states_at(free_pt)[0] == FREE
    n = m.forget_occupied_within(np.array([[1.0, 0.0], [np.nan, 0.0]]), 0.2, 0.05, 0.55)
    assert n == 1
    assert m.states_at(hits).tolist() == [UNKNOWN, OCCUPIED, OCCUPIED]  # above the band, beyond the radius
    assert m.states_at(free_pt)[0] == FREE
    assert m.forget_occupied_within(np.empty((0, 2)), 0.2, 0.05, 0.55) == 0
    assert VoxelMap(0.05).forget_occupied_within(np.array([[0.0, 0.0]]), 0.2, 0.0, 0.5) == 0


# -- one ray per end voxel (the server's merge) -----------------------------------------------------------


def _first_ray_per_end_voxel(origin, hits, ends, max_range_m):
    """Return (hits, clear-only ends) of the rays a deduplicating scan walks, by brute force: the first ray
    (hits, then ends) per voxel of its end cut at the range; the dropped in-range hits as their voxels."""
    walked, kept_hits, kept_ends, dropped_hits = set(), [], [], []
    for is_hit, p in [(True, h) for h in hits] + [(False, e) for e in ends]:
        d = np.linalg.norm(p - origin)
        in_range = max_range_m is None or d <= max_range_m
        cut = p if in_range else origin + (p - origin) * (max_range_m / d)
        key = tuple(np.floor(cut.astype(np.float32).astype(np.float64) / RES).astype(int))
        if key in walked:
            if is_hit and in_range:
                dropped_hits.append(p)
            continue
        walked.add(key)
        (kept_hits if is_hit else kept_ends).append(p)
    as_array = lambda points: np.array(points).reshape(-1, 3)  # noqa: E731
    return as_array(kept_hits), as_array(kept_ends), as_array(dropped_hits)


@pytest.mark.parametrize("max_range_m", [None, 1.0])
def test_one_ray_per_end_voxel_walks_the_first_ray_of_each_end_voxel(max_range_m):
    rng = np.random.default_rng(3)
    origin = np.array([0.02, -0.01, 0.33])
    hits = origin + rng.normal(size=(600, 3)) * [0.4, 0.4, 0.15]
    ends = origin + rng.normal(size=(200, 3)) * [0.6, 0.6, 0.1]
    deduped = VoxelMap(RES, max_range_m=max_range_m)
    deduped.insert_scan(origin, hits, ends, dedupe_end_voxels=True)
    kept_hits, kept_ends, dropped_hits = _first_ray_per_end_voxel(origin, hits, ends, max_range_m)
    assert len(dropped_hits) > 0 and len(kept_hits) + len(kept_ends) < len(hits) + len(ends)
    # The same map as the full scan of the rays walked, whose dropped hits' voxels are hit all the same
    # (each voxel takes one update per scan, and HIT wins).
    full = VoxelMap(RES, max_range_m=max_range_m)
    full.insert_scan(origin, kept_hits, kept_ends)
    lo, hi = deduped.extent()
    box = (tuple((np.array(lo) + 0.5) * RES), tuple((np.array(hi) - 0.5) * RES))
    a, _ = full.states_box(*box)
    b, _ = deduped.states_box(*box)
    hit_voxels = np.floor(dropped_hits.astype(np.float32).astype(np.float64) / RES).astype(int) - lo
    assert np.all(b[tuple(hit_voxels.T)] == OCCUPIED)
    a[tuple(hit_voxels.T)] = OCCUPIED
    assert np.array_equal(a, b)


def _maps_from_room_scans(max_range_m: float | None) -> tuple[VoxelMap, VoxelMap]:
    spec = SensorSpec()
    rng = np.random.default_rng(2)
    full, deduped = VoxelMap(RES, max_range_m=max_range_m), VoxelMap(RES, max_range_m=max_range_m)
    for x, y, yaw in POSES:
        origin, hits, ends = ranges_to_points(spec, room_ranges(spec, x, y, yaw, rng), x, y, yaw)
        full.insert_scan(origin, hits, ends)
        deduped.insert_scan(origin, hits, ends, dedupe_end_voxels=True)
    return full, deduped


@pytest.mark.parametrize("max_range_m", [None, 2.0])
def test_one_ray_per_end_voxel_keeps_every_occupied_voxel_and_loses_little_free_space(max_range_m):
    full, deduped = _maps_from_room_scans(max_range_m)
    lo, hi = full.extent()
    assert deduped.extent() == (lo, hi)
    box = (tuple((np.array(lo) + 0.5) * RES), tuple((np.array(hi) - 0.5) * RES))
    a, _ = full.states_box(*box)
    b, _ = deduped.states_box(*box)
    assert np.all(b[a == OCCUPIED] == OCCUPIED)  # each end voxel still gets its hit
    assert np.all(a[b != UNKNOWN] != UNKNOWN)  # the kept rays are some of the full scan's
    lost = np.count_nonzero((a != UNKNOWN) & (b == UNKNOWN)) / np.count_nonzero(a != UNKNOWN)
    print(f"one ray per end voxel (max range {max_range_m}): {lost:.3%} of the known voxels unknown")
    # Five scans: 3.7 % unlimited, 0.7 % at 2 m; a wandering fleet's overlapping frames leave 0.6 % (3 m).
    assert 0.0 < lost < 0.05


def test_one_ray_per_end_voxel_is_the_full_scan_when_every_point_has_its_own_voxel():
    hits = row([5, 9, 14]) + [0.01, 0.0, 0.0]
    full, deduped = VoxelMap(RES), VoxelMap(RES)
    full.insert_scan(ORIGIN, hits, row([20], j=3))
    deduped.insert_scan(ORIGIN, hits, row([20], j=3), dedupe_end_voxels=True)
    assert np.array_equal(full._logodds, deduped._logodds, equal_nan=True)


def test_an_out_of_range_point_in_a_voxel_never_takes_an_in_range_hit_away():
    vmap = VoxelMap(RES, max_range_m=1.0)
    end = centre(20, 0, 10)  # 1 m from ORIGIN: the voxel straddles its 1 m range
    beyond = end + [0.02, 0.0, 0.0]
    inside = end - [0.02, 0.0, 0.0]
    assert np.linalg.norm(beyond - ORIGIN) > 1.0 > np.linalg.norm(inside - ORIGIN)
    vmap.insert_scan(ORIGIN, np.array([beyond, inside]), NO_POINTS, dedupe_end_voxels=True)
    assert vmap.states_at(end[None])[0] == OCCUPIED


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_states_box_read_in_place_matches_each_voxel_centres_log_odds_on_boxes_across_the_grids_edge(seed):
    """states_box classifies straight from the map: on boxes partly, wholly or not at all over the allocated
    grid, each voxel is what its centre's log-odds say (NaN unknown, >= the threshold occupied)."""
    vmap = VoxelMap(0.05)
    spec = SensorSpec()
    vmap.insert_scan(*ranges_to_points(spec, room_ranges(spec, 0.2, -0.1, 1.0), 0.2, -0.1, 1.0))
    (lo_i, hi_i) = vmap.extent()
    grid_lo, grid_hi = np.array(lo_i) * 0.05, np.array(hi_i) * 0.05
    rng = np.random.default_rng(seed)
    kinds = set()
    for _ in range(20):
        lo = rng.uniform(grid_lo - 1.0, grid_hi)
        hi = lo + rng.uniform(0.0, 1.5, 3)
        states, corner = vmap.states_box(tuple(lo), tuple(hi))
        idx = np.indices(states.shape).reshape(3, -1).T
        centres = corner + (idx + 0.5) * 0.05
        values = vmap.logodds_at(centres)
        want = np.where(np.isnan(values), UNKNOWN, np.where(values >= vmap._threshold, OCCUPIED, FREE))
        assert np.array_equal(states.reshape(-1), want.astype(np.int8))
        inside = np.all((lo >= grid_lo) & (hi <= grid_hi))
        apart = np.any((hi < grid_lo) | (lo > grid_hi))
        kinds.add("inside" if inside else "apart" if apart else "across")
    assert "across" in kinds
