"""Viewpoints: sampled where the robot can stand, yawed toward the unknown, gains as the caster counts."""

from __future__ import annotations

import math

import numpy as np

from shared.boundary import Boundary
from shared.exploration.goal_set import GoalSet
from shared.exploration.viewpoints import (
    MIN_VIEWPOINT_GAIN_VOXELS,
    ViewpointFinder,
    ViewpointSettings,
    find_viewpoints,
    stand_grid,
)
from shared.geometry import Aabb
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanningModule
from tests.shared.exploration.scan_world import SENSOR, scan

AREA = Boundary(Aabb((-2.5, -2.5, 0.0), (2.5, 2.5, 0.5)))


def _stand(vmap, boundary, start):
    planner = PlanningModule()
    grid = planner.grid(vmap, boundary, [start])
    return stand_grid(grid, planner.blocked(grid, []), [start])


def _half_seen_room():
    vmap = VoxelMap(0.05)
    for yaw in (-0.5, 0.0, 0.5):  # the robot at x = -1.5 has looked east only
        scan(vmap, -1.5, 0.0, yaw)
    return vmap


def test_viewpoints_stand_on_known_free_cells_and_report_their_cast_gain():
    vmap = _half_seen_room()
    stand = _stand(vmap, AREA, (-1.5, 0.0))
    finder = ViewpointFinder(SENSOR)
    vp = finder.find(vmap, AREA, GoalSet(0.15), stand)
    assert len(vp) > 0
    assert stand.contains(vp.xyz[:, :2]).all()
    assert (vp.gain >= MIN_VIEWPOINT_GAIN_VOXELS).all()
    for k in range(len(vp)):
        x, y, _ = vp.xyz[k]
        assert finder.gain_at(x, y, vp.yaw_rad[k]) == vp.gain[k]
    # the known-free region lies east of the start, the unknown all around it: the best view does not look
    # back over the known-free wedge alone (its gain beats the same pose turned to the east)
    b = int(np.argmax(vp.gain))
    x, y, _ = vp.xyz[b]
    assert vp.gain[b] >= finder.gain_at(x, y, 0.0)
    assert vp.gain[b] > finder.gain_at(x, y, vp.yaw_rad[b] + math.pi)


def test_a_robot_on_an_inflated_cell_still_stands_on_the_open_floor_it_backs_out_to():
    """A close pass leaves the robot's own cell inside the inflated walls: the stand grid counts from the
    cell the planner backs out to, not from nothing (an empty grid read as "explored")."""
    vmap = _half_seen_room()
    planner = PlanningModule()
    grid = planner.grid(vmap, AREA, [(-1.5, 0.0)])
    blocked = planner.blocked(grid, [])
    free = stand_grid(grid, blocked, [(-1.5, 0.0)])
    assert free.mask.any()
    open_ij = np.argwhere(free.mask)
    # a blocked cell within 0.3 m of the standable floor: where a robot ends up after brushing a wall
    near = [(i, j) for i, j in np.argwhere(blocked)
            if np.min(np.hypot(*(open_ij - (i, j)).T)) * grid.resolution_m <= 0.3]
    assert near
    x, y = grid.cell_to_world(*near[0])
    from_blocked = stand_grid(grid, blocked, [(x, y)])
    assert np.array_equal(from_blocked.mask, free.mask)
    assert not stand_grid(grid, blocked, [(x, y)], escape_radius_m=0.0).mask.any()  # no back-out, no floor


def test_cached_finder_equals_a_fresh_search_and_unreachable_poses_are_dropped():
    vmap = _half_seen_room()
    finder = ViewpointFinder(SENSOR)
    stand = _stand(vmap, AREA, (-1.5, 0.0))
    finder.find(vmap, AREA, GoalSet(0.15), stand)
    scan(vmap, -0.5, 0.2, 1.5)
    stand = _stand(vmap, AREA, (-0.5, 0.2))
    a = finder.find(vmap, AREA, GoalSet(0.15), stand)
    assert finder.cast_clusters < len(a.clusters)  # unchanged clusters kept their cast poses
    b = find_viewpoints(vmap, AREA, GoalSet(0.15), stand, SENSOR)
    assert [c.centroid for c in a.clusters] == [c.centroid for c in b.clusters]
    for k in range(len(a)):  # every kept gain is current, though the ranking may be older
        assert finder.gain_at(a.xyz[k, 0], a.xyz[k, 1], a.yaw_rad[k]) == a.gain[k]
    bad = GoalSet(0.15)
    bad.add(b.xyz[int(np.argmax(b.gain))])
    c = find_viewpoints(vmap, AREA, bad, stand, SENSOR)
    assert not any(bad.contains(p) for p in c.xyz)


def test_a_fully_seen_area_has_no_viewpoints_and_the_threshold_is_named():
    vmap = VoxelMap(0.05)
    for yaw in (-0.3, 0.0, 0.3):
        scan(vmap, -2.0, 0.0, yaw)
    small = Boundary(Aabb((-0.8, -0.3, 0.05), (-0.4, 0.3, 0.3)))  # in plain view, 1.2 - 1.6 m ahead
    stand = _stand(vmap, small, (-2.0, 0.0))
    assert len(find_viewpoints(vmap, small, GoalSet(0.15), stand, SENSOR)) == 0
    assert ViewpointSettings().min_gain_voxels == MIN_VIEWPOINT_GAIN_VOXELS


def test_giving_up_what_a_viewpoint_should_see_removes_its_gain():
    vmap = _half_seen_room()
    stand = _stand(vmap, AREA, (-1.5, 0.0))
    finder = ViewpointFinder(SENSOR)
    vp = finder.find(vmap, AREA, GoalSet(0.15), stand)
    b = int(np.argmax(vp.gain))
    x, y, _ = vp.xyz[b]
    before = finder.frontier.frontier_count()
    given = finder.give_up_seen(x, y, vp.yaw_rad[b])
    assert given > 0
    again = finder.find(vmap, AREA, GoalSet(0.15), stand)
    assert finder.frontier.frontier_count() == before - given  # those frontier voxels are gone for good
    assert finder.gain_at(x, y, vp.yaw_rad[b]) < vp.gain[b]
    assert again.gain.sum() < vp.gain.sum()


def test_a_refresh_between_finds_still_recasts_the_poses_that_see_the_change():
    vmap = _half_seen_room()
    finder = ViewpointFinder(SENSOR)
    finder.find(vmap, AREA, GoalSet(0.15), _stand(vmap, AREA, (-1.5, 0.0)))
    scan(vmap, -0.5, 0.2, 1.5)
    finder.refresh(vmap, AREA)  # the change is read now (an arrival), before the next round
    stand = _stand(vmap, AREA, (-0.5, 0.2))
    a = finder.find(vmap, AREA, GoalSet(0.15), stand)
    for k in range(len(a)):  # every kept gain is current: the refresh's change was cast again
        assert finder.gain_at(a.xyz[k, 0], a.xyz[k, 1], a.yaw_rad[k]) == a.gain[k]


def test_unsettled_gains_are_upper_bounds_and_settling_makes_them_current():
    """``find(settle=False)`` keeps gains cast on the older map as they were (marked stale): each is at
    least the pose's gain now. ``settle`` casts the named clusters' best poses again until they are
    current, and then they are what a settled ``find`` returns for those clusters."""
    vmap = _half_seen_room()
    finder, full = ViewpointFinder(SENSOR), ViewpointFinder(SENSOR)  # the same history; one settles all
    for f in (finder, full):
        f.find(vmap, AREA, GoalSet(0.15), _stand(vmap, AREA, (-1.5, 0.0)))
    scan(vmap, -0.5, 0.2, 1.5)
    scan(vmap, -0.5, 0.2, -1.5)
    stand = _stand(vmap, AREA, (-0.5, 0.2))
    lazy = finder.find(vmap, AREA, GoalSet(0.15), stand, settle=False)
    assert lazy.fresh is not None and (~lazy.fresh).any()  # the scans left some gains stale
    for k in range(len(lazy)):
        now = finder.gain_at(lazy.xyz[k, 0], lazy.xyz[k, 1], lazy.yaw_rad[k])
        assert now <= lazy.gain[k] if not lazy.fresh[k] else now == lazy.gain[k]
    stale = np.unique(lazy.cluster[~lazy.fresh])
    settled = finder.settle(stale)
    mine = np.isin(settled.cluster, stale)
    assert settled.fresh[mine].all()
    for k in np.flatnonzero(mine):
        assert finder.gain_at(settled.xyz[k, 0], settled.xyz[k, 1], settled.yaw_rad[k]) == settled.gain[k]
    full_vps = full.find(vmap, AREA, GoalSet(0.15), stand)
    assert full_vps.fresh.all()
    for c in stale:
        a, b = settled.cluster == c, full_vps.cluster == c
        assert np.array_equal(settled.gain[a], full_vps.gain[b])
        assert np.allclose(settled.xyz[a], full_vps.xyz[b])
