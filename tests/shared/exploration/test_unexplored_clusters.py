"""Algorithm 1 as the robot and the server run it (unexplored_clusters.py), on hand-made voxel maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.exploration.goal_set import GoalSet
from shared.exploration.unexplored_clusters import (
    OBSTACLE_COLUMN_MIN_Z_M,
    ClusterGoalSettings,
    frontier_voxels,
    goal_states,
    known_inside_obstacles,
    unexplored_clusters,
)
from shared.geometry import Aabb, Pose2D
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import VoxelMap

RES = 0.05  # the maps' voxel edge (m)


def centres(lo: float, hi: float) -> np.ndarray:
    """Return voxel-centre coordinates between lo and hi (so rays never run along voxel borders)."""
    i0, i1 = math.floor(lo / RES + 1e-9), math.ceil(hi / RES - 1e-9)
    return (np.arange(i0, i1) + 0.5) * RES


def free_box(vmap: VoxelMap, x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> None:
    """Make a box known free with horizontal max-range rays along +x (one scan per row)."""
    for y in centres(y0, y1):
        for z in centres(z0, z1):
            vmap.insert_scan(np.array([x0, y, z]), np.zeros((0, 3)), np.array([[x1, y, z]]))


# A 3-4-5 rotation: the rotated unit box's corners are (0,0), (0.8,0.6), (-0.6,0.8), (0.2,1.4).
YAW_345 = math.atan2(3.0, 4.0)
CLUSTER = 5  # voxels per cluster edge for the default 0.25 m clusters at RES


def _none_unreachable() -> GoalSet:
    return GoalSet(0.01)


def _box(x0, x1, y0, y1, z0=0.0, z1=0.25, pose: Pose2D | None = None) -> Boundary:
    return Boundary(Aabb((x0, y0, z0), (x1, y1, z1)), pose or Pose2D())


def _as_set(goals: np.ndarray) -> set[tuple[float, float, float]]:
    return {tuple(round(float(v), 6) for v in g) for g in goals}


def _free_x_rows(vmap: VoxelMap, x_end: float, y0: float, y1: float, z0: float, z1: float) -> None:
    """Clear voxels along +x from x = RES/2 up to (not including) the voxel holding ``x_end``."""
    for y in centres(y0, y1):
        for z in centres(z0, z1):
            vmap.insert_scan(np.array([0.5 * RES, y, z]), np.zeros((0, 3)), np.array([[x_end, y, z]]))


# -- ClusterGoalSettings -----------------------------------------------------------------------------


def test_settings_defaults_construct():
    s = ClusterGoalSettings()
    assert s.cluster_size_m == (0.25, 0.25, 0.25)
    assert s.unknown_fraction == 0.5
    assert s.skip_obstacle_columns and s.frontier_only


@pytest.mark.parametrize("fraction", [0.0, -0.1, 1.0001, 2.0])
def test_settings_refuse_fraction_outside_0_1(fraction):
    with pytest.raises(ValueError, match="unknown_fraction"):
        ClusterGoalSettings(unknown_fraction=fraction)


def test_settings_accept_fraction_one():
    assert ClusterGoalSettings(unknown_fraction=1.0).unknown_fraction == 1.0


@pytest.mark.parametrize("size", [(0.0, 0.25, 0.25), (0.25, -0.1, 0.25), (0.25, 0.25, 0.0)])
def test_settings_refuse_non_positive_cluster_size(size):
    with pytest.raises(ValueError, match="cluster_size_m"):
        ClusterGoalSettings(cluster_size_m=size)


# -- unexplored_clusters -----------------------------------------------------------------------------


def test_fully_unknown_map_has_no_frontier_so_no_goal():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0)
    assert len(unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings())) == 0


def test_fully_unknown_map_without_frontier_rule_gives_every_cluster():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0)  # 20 x 20 x 5 voxels: 4 x 4 x 1 clusters
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings(frontier_only=False))
    expected = {(x, y, 0.125) for x in (0.125, 0.375, 0.625, 0.875) for y in (0.125, 0.375, 0.625, 0.875)}
    assert goals.shape == (16, 3)
    assert _as_set(goals) == expected


def test_free_region_bordering_unknown_gives_goals_only_at_the_frontier():
    vmap = VoxelMap()
    # Free x voxels 0..19 (x < 1.0); the voxel holding the ray's end (x index 20) and beyond stay unknown.
    _free_x_rows(vmap, 1.025, 0.0, 0.5, 0.0, 0.25)
    boundary = _box(0.0, 2.0, 0.0, 0.5)
    states, _ = vmap.states_box((0.0, 0.0, 0.0), (2.0, 0.5, 0.25))
    assert np.all(states[:20] == FREE) and np.all(states[20:] == UNKNOWN)  # the map is what we meant

    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings())
    # Only the clusters x in [1.0, 1.25) hold unknown voxels next to free ones.
    assert _as_set(goals) == {(1.125, 0.125, 0.125), (1.125, 0.375, 0.125)}

    everything = unexplored_clusters(
        vmap, boundary, _none_unreachable(), ClusterGoalSettings(frontier_only=False)
    )
    assert len(everything) == 8  # x clusters at 1.125 .. 1.875, two y clusters each
    assert set(np.round(everything[:, 0], 6)) == {1.125, 1.375, 1.625, 1.875}


def test_known_free_map_has_no_goal():
    vmap = VoxelMap()
    _free_x_rows(vmap, 1.025, 0.0, 0.5, 0.0, 0.25)
    boundary = _box(0.0, 1.0, 0.0, 0.5)  # wholly inside the free region
    settings = ClusterGoalSettings(frontier_only=False)
    assert len(unexplored_clusters(vmap, boundary, _none_unreachable(), settings)) == 0


def test_goals_outside_a_rotated_boundary_are_dropped():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0, pose=Pose2D(0.3, -0.2, YAW_345))
    # Every cluster that touches an inside column counts as unexplored at this fraction, also those whose
    # centre lies outside the rotated area; those must go.
    settings = ClusterGoalSettings(unknown_fraction=0.01, frontier_only=False)
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), settings)
    assert len(goals) > 0
    assert np.all(boundary.contains_xy(goals))
    # The rotated area's bounding box holds 6 x 6 cluster columns; some of them lie outside the area.
    assert len(goals) < 36


def test_voxels_outside_a_rotated_boundary_count_as_known():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0, pose=Pose2D(0.3, -0.2, YAW_345))
    settings = ClusterGoalSettings(unknown_fraction=1.0, frontier_only=False)
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), settings)

    # Brute force: a cluster is all-unknown exactly when all its (existing) columns lie inside the area.
    area = boundary.aabb_local()
    states, origin = vmap.states_box(area.lo, area.hi)
    inside = boundary.column_mask(origin, RES, states.shape[:2])
    nx, ny, nz = states.shape
    assert nz == CLUSTER
    expected = set()
    for i in range(0, nx, CLUSTER):
        for j in range(0, ny, CLUSTER):
            hi_i, hi_j = min(i + CLUSTER, nx), min(j + CLUSTER, ny)
            if inside[i:hi_i, j:hi_j].all():
                centre = origin + 0.5 * np.array([i + hi_i, j + hi_j, nz]) * RES
                expected.add(tuple(round(float(v), 6) for v in centre))
    assert expected  # the area is large enough to hold whole clusters
    assert len(expected) < len(range(0, nx, CLUSTER)) * len(range(0, ny, CLUSTER))
    assert _as_set(goals) == expected


def test_fully_unknown_map_in_a_rotated_boundary_has_no_frontier_so_no_goal():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0, pose=Pose2D(0.0, 0.0, YAW_345))
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings())
    assert len(goals) == 0, goals  # before the fix: 9 goals along the rotated edges


def test_a_known_patch_in_a_rotated_boundary_gives_goals_only_at_its_rim():
    """The fix must keep real frontiers: free space inside a rotated area still makes goals next to it."""
    vmap = VoxelMap()
    free_box(vmap, 0.3, 0.725, 0.4, 0.8, 0.0, 0.25)
    boundary = _box(0.0, 1.0, 0.0, 1.0, pose=Pose2D(0.0, 0.0, YAW_345))
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings())
    assert len(goals) > 0
    assert np.all((goals[:, 0] > 0.0) & (goals[:, 0] < 1.0) & (goals[:, 1] > 0.1) & (goals[:, 1] < 1.1))


def _obstacle_column_map(hit_z: float) -> VoxelMap:
    """A single 5x5x5 cluster at the origin: x voxels 0..3 free; in every x=4 column one voxel at
    ``hit_z`` is occupied and the others are unknown."""
    vmap = VoxelMap()
    _free_x_rows(vmap, 0.225, 0.0, 0.25, 0.0, 0.25)
    for _ in range(2):
        for y in centres(0.0, 0.25):
            vmap.insert_scan(np.array([0.5 * RES, y, hit_z]), np.array([[0.225, y, hit_z]]), np.zeros((0, 3)))
    return vmap


def test_map_for_obstacle_columns_is_as_meant():
    states, _ = _obstacle_column_map(0.225).states_box((0.0, 0.0, 0.0), (0.25, 0.25, 0.25))
    assert states.shape == (5, 5, 5)
    assert np.all(states[:4] == FREE)
    assert np.all(states[4, :, 4] == OCCUPIED) and np.all(states[4, :, :4] == UNKNOWN)


@pytest.mark.parametrize(("skip", "expected"), [(True, 0), (False, 1)])
def test_unknown_voxels_in_an_obstacle_column(skip, expected):
    vmap = _obstacle_column_map(0.225)  # 20 unknown of 125 voxels, next to the free ones
    boundary = _box(0.0, 0.25, 0.0, 0.25)
    settings = ClusterGoalSettings(unknown_fraction=0.1, skip_obstacle_columns=skip)
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), settings)
    assert len(goals) == expected
    if expected:
        np.testing.assert_allclose(goals, [[0.125, 0.125, 0.125]])


def test_a_floor_return_does_not_make_an_obstacle_column():
    vmap = _obstacle_column_map(0.025)  # occupied voxel centres at z = 0.025 < OBSTACLE_COLUMN_MIN_Z_M
    boundary = _box(0.0, 0.25, 0.0, 0.25)
    settings = ClusterGoalSettings(unknown_fraction=0.1, skip_obstacle_columns=True)
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), settings)
    np.testing.assert_allclose(goals, [[0.125, 0.125, 0.125]])


def test_unreachable_goals_are_removed():
    vmap = VoxelMap()
    boundary = _box(0.0, 1.0, 0.0, 1.0)
    settings = ClusterGoalSettings(frontier_only=False)
    unreachable = GoalSet(0.01)
    unreachable.add((0.375, 0.625, 0.125))
    unreachable.add((5.0, 5.0, 0.0))  # matches nothing
    goals = unexplored_clusters(vmap, boundary, unreachable, settings)
    assert len(goals) == 15
    assert (0.375, 0.625, 0.125) not in _as_set(goals)
    assert (0.875, 0.875, 0.125) in _as_set(goals)


def test_a_boundary_holding_no_voxel_centre_gives_no_goal():
    vmap = VoxelMap()
    boundary = _box(0.01, 0.02, 0.01, 0.02, 0.01, 0.02)  # between voxel centres
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings(frontier_only=False))
    assert goals.shape == (0, 3)


def test_goals_of_a_known_patch_lie_on_its_rim():
    """A small room: known free in the middle, unknown all round; goals sit only on the known region's rim."""
    vmap = VoxelMap()
    free_box(vmap, 0.5, 1.025, 0.5, 1.0, 0.0, 0.25)
    boundary = _box(0.0, 1.5, 0.0, 1.5)
    goals = unexplored_clusters(vmap, boundary, _none_unreachable(), ClusterGoalSettings())
    assert len(goals) > 0
    free = vmap.states_at(goals) == FREE
    assert not free.any()  # a goal's centre voxel is never known free here
    # Every goal's cluster touches the free block [0.5, 1.0) x [0.5, 1.0) or its neighbouring voxel layer.
    assert np.all((goals[:, 0] > 0.25) & (goals[:, 0] < 1.25) & (goals[:, 1] > 0.25) & (goals[:, 1] < 1.25))


# -- frontier_voxels ---------------------------------------------------------------------------------


def _col(*values) -> np.ndarray:
    return np.array(values, dtype=np.int8)


def test_frontier_single_voxel():
    assert not frontier_voxels(_col(UNKNOWN).reshape(1, 1, 1)).any()
    assert not frontier_voxels(_col(FREE).reshape(1, 1, 1)).any()


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_frontier_along_each_axis_both_ways(axis):
    shape = [1, 1, 1]
    shape[axis] = 4
    states = _col(UNKNOWN, FREE, UNKNOWN, UNKNOWN).reshape(shape)
    got = frontier_voxels(states).reshape(-1)
    assert got.tolist() == [True, False, True, False]


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_frontier_length_two_both_orders(axis):
    shape = [1, 1, 1]
    shape[axis] = 2
    assert frontier_voxels(_col(FREE, UNKNOWN).reshape(shape)).reshape(-1).tolist() == [False, True]
    assert frontier_voxels(_col(UNKNOWN, FREE).reshape(shape)).reshape(-1).tolist() == [True, False]


def test_frontier_occupied_neighbour_does_not_count():
    assert not frontier_voxels(_col(UNKNOWN, OCCUPIED, UNKNOWN).reshape(3, 1, 1)).any()


def test_frontier_diagonal_neighbour_does_not_count():
    states = np.full((2, 2, 2), OCCUPIED, dtype=np.int8)
    states[0, 0, 0] = FREE
    states[1, 1, 0] = UNKNOWN  # diagonal in the plane
    states[1, 1, 1] = UNKNOWN  # diagonal in space
    states[0, 1, 1] = UNKNOWN  # diagonal in the y-z plane
    assert not frontier_voxels(states).any()
    states[1, 0, 0] = UNKNOWN  # a face neighbour
    assert np.argwhere(frontier_voxels(states)).tolist() == [[1, 0, 0]]


def test_frontier_mask_shape_and_dtype():
    states = np.full((3, 1, 2), UNKNOWN, dtype=np.int8)
    states[1, 0, 1] = FREE
    got = frontier_voxels(states)
    assert got.shape == states.shape and got.dtype == bool
    expected = np.zeros((3, 1, 2), dtype=bool)
    expected[0, 0, 1] = expected[2, 0, 1] = expected[1, 0, 0] = True
    np.testing.assert_array_equal(got, expected)


# -- known_inside_obstacles --------------------------------------------------------------------------


def test_known_inside_obstacles_changes_only_unknown_voxels_of_obstacle_columns():
    res = 0.05  # z centres 0.025, 0.075, 0.125, 0.175 above origin z = 0
    states = np.full((2, 2, 4), UNKNOWN, dtype=np.int8)
    states[0, 0, 2] = OCCUPIED  # 0.125 m: an obstacle column
    states[0, 1, 1] = OCCUPIED  # 0.075 m: a floor return, not an obstacle column
    # (1, 0): all unknown, no obstacle
    states[1, 1, 3] = OCCUPIED  # 0.175 m: obstacle column with free and occupied voxels too
    states[1, 1, 0] = FREE
    before = states.copy()
    got = known_inside_obstacles(states, np.zeros(3), res)
    np.testing.assert_array_equal(states, before)  # input untouched
    assert got[0, 0].tolist() == [FREE, FREE, OCCUPIED, FREE]
    assert got[0, 1].tolist() == before[0, 1].tolist()
    assert got[1, 0].tolist() == before[1, 0].tolist()
    assert got[1, 1].tolist() == [FREE, FREE, FREE, OCCUPIED]
    assert got.dtype == np.int8


def test_known_inside_obstacles_uses_the_origin_height():
    states = np.full((1, 1, 3), UNKNOWN, dtype=np.int8)
    states[0, 0, 0] = OCCUPIED  # centre at origin z + 0.025
    assert known_inside_obstacles(states, np.zeros(3), 0.05)[0, 0].tolist() == [OCCUPIED, UNKNOWN, UNKNOWN]
    raised = known_inside_obstacles(states, np.array([0.0, 0.0, 0.1]), 0.05)
    assert raised[0, 0].tolist() == [OCCUPIED, FREE, FREE]
    # A map that starts below the floor: centres -0.075, -0.025, 0.025, 0.075, 0.125 m; only index 4 counts.
    low = np.full((1, 1, 5), UNKNOWN, dtype=np.int8)
    low[0, 0, 3] = OCCUPIED  # 0.075 m
    below = np.array([0.0, 0.0, -0.1])
    assert known_inside_obstacles(low, below, 0.05)[0, 0].tolist() == low[0, 0].tolist()
    low[0, 0, 4] = OCCUPIED  # 0.125 m
    got = known_inside_obstacles(low, below, 0.05)
    assert got[0, 0].tolist() == [FREE, FREE, FREE, OCCUPIED, OCCUPIED]


def test_known_inside_obstacles_threshold_is_inclusive():
    states = np.full((1, 1, 2), UNKNOWN, dtype=np.int8)
    states[0, 0, 0] = OCCUPIED
    # res 0.2: voxel 0's centre is exactly 0.1 m == OBSTACLE_COLUMN_MIN_Z_M.
    assert OBSTACLE_COLUMN_MIN_Z_M == 0.0 + 0.5 * 0.2
    assert known_inside_obstacles(states, np.zeros(3), 0.2)[0, 0].tolist() == [OCCUPIED, FREE]
    just_below = np.array([0.0, 0.0, -1e-6])
    assert known_inside_obstacles(states, just_below, 0.2)[0, 0].tolist() == [OCCUPIED, UNKNOWN]


# -- goal_states: the two rules in one pass -----------------------------------------------------------------


def _goal_states_by_the_rules(states, inside, origin, settings):
    """goal_states spelled out with the per-voxel rules: frontier of the states with outside columns
    occupied, then outside columns free and the unknown insides of obstacle columns free."""
    frontier = frontier_voxels(np.where(inside[:, :, None], states, np.int8(OCCUPIED)))
    counted = np.where(inside[:, :, None], states, np.int8(FREE))
    if settings.skip_obstacle_columns:
        counted = known_inside_obstacles(counted, origin, RES)
    return counted, (frontier if settings.frontier_only else None)


@pytest.mark.parametrize("seed", range(6))
def test_goal_states_equals_the_rules_applied_one_by_one(seed):
    rng = np.random.default_rng(seed)
    shape = tuple(int(v) for v in rng.integers(1, 12, size=3))
    states = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=shape, p=[0.5, 0.35, 0.15])
    inside = rng.random(shape[:2]) < 0.8
    origin = np.array([0.3, -0.2, rng.uniform(-0.2, 0.1)])
    settings = ClusterGoalSettings(skip_obstacle_columns=bool(seed % 2), frontier_only=seed % 3 != 2)
    states, inside = states[:, ::-1], inside[:, ::-1]  # strided views, as regions of a map are
    got_counted, got_frontier = goal_states(states, inside, origin, RES, settings)
    want_counted, want_frontier = _goal_states_by_the_rules(states, inside, origin, settings)
    assert np.array_equal(got_counted, want_counted)
    assert (got_frontier is None) == (want_frontier is None)
    if want_frontier is not None:
        assert np.array_equal(got_frontier, want_frontier)
