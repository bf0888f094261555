"""The narrow-passage retry: a gap that the full inflation margin closes is planned with the narrow one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.geometry import Aabb
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanFailure, PlanningModule, PlanningSettings
from tests.shared.planning.test_planning_module import min_clearance, occupied_xy, path_samples
from tests.shared.robot.map_builders import RES, free_box, wall_x, wall_y

SETTINGS = PlanningSettings()
OFF = dataclasses.replace(SETTINGS, narrow_margin_m=None)
ROOM = Boundary(Aabb((0.0, -1.5, 0.0), (4.0, 1.5, 0.5)))
WEST, EAST = (1.0, 0.0), (3.0, 0.0)  # either side of the wall at x = 2


def wall_with_gap(gap_m: float) -> VoxelMap:
    """A known-free 4 x 3 m room cut at x = 2 by a wall with one gap of ``gap_m`` centred on y = 0."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    wall_x(vmap, 2.02, -2.0, -gap_m / 2, from_x=0.0)
    wall_x(vmap, 2.02, gap_m / 2, 2.0, from_x=0.0)
    return vmap


def narrow_corridor(width_m: float, x0: float, x1: float) -> VoxelMap:
    """A known-free room with a corridor ``width_m`` wide along y = 0 from x0 to x1, through solid blocks
    that reach 1 m beyond its sides (no free floor behind a thin wall to escape to)."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    for off in np.arange(width_m / 2 + 0.01, width_m / 2 + 1.0, RES):
        wall_y(vmap, off, x0, x1, from_y=off)  # a ray that starts in its own voxel clears no other layer
        wall_y(vmap, -off, x0, x1, from_y=-off)
    return vmap


def min_clearance_m(start, waypoints, obstacles: np.ndarray) -> float:
    """Return the least distance from the polyline start -> waypoints to an occupied column's centre."""
    return min_clearance(path_samples(start, waypoints), obstacles)


def test_a_gap_the_full_margin_closes_is_planned_through_with_the_narrow_one():
    vmap = wall_with_gap(0.5)
    assert PlanningModule(OFF).plan(vmap, ROOM, WEST, EAST).failure is PlanFailure.NO_PATH
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, WEST, EAST)
    assert r.waypoints is not None, r.reason
    assert r.narrow
    clearance = min_clearance_m(WEST, r.waypoints, occupied_xy(vmap))
    assert clearance >= SETTINGS.body.radius_m + SETTINGS.narrow_margin_m - RES / 2
    assert clearance < SETTINGS.body.radius_m + SETTINGS.inflation_margin_m  # it did go through the gap


def test_a_gap_narrower_than_the_body_and_the_narrow_margin_stays_closed():
    r = PlanningModule(SETTINGS).plan(wall_with_gap(0.4), ROOM, WEST, EAST)
    assert r.failure is PlanFailure.NO_PATH
    assert not r.narrow


def test_a_wide_way_is_planned_with_the_full_margin():
    vmap = wall_with_gap(1.0)
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, WEST, EAST)
    assert r.waypoints is not None and not r.narrow
    clearance = min_clearance_m(WEST, r.waypoints, occupied_xy(vmap))
    assert clearance >= SETTINGS.body.radius_m + SETTINGS.inflation_margin_m - RES


def test_the_route_through_the_gap_is_kept_while_the_robot_drives_through_it():
    vmap = wall_with_gap(0.5)
    in_the_gap = (2.0, 0.0)
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, in_the_gap, EAST, current=[EAST])
    assert r.kept and r.narrow
    assert r.waypoints == [EAST]
    assert PlanningModule(OFF).plan(vmap, ROOM, in_the_gap, EAST, current=[EAST]).start_blocked


def test_a_robot_stopped_in_the_gap_with_free_floor_near_backs_out_as_before():
    r = PlanningModule(SETTINGS).plan(wall_with_gap(0.5), ROOM, (2.0, 0.0), EAST)
    assert r.failure is PlanFailure.START_BLOCKED
    assert r.escape is not None and not r.narrow


def test_a_route_a_new_obstacle_closes_is_not_kept_in_the_gap():
    vmap = wall_with_gap(0.5)
    wall_x(vmap, 2.62, -0.5, 0.5, from_x=2.1)  # something new across the way out of the gap
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, (2.0, 0.0), EAST, current=[EAST])
    assert not r.kept


def test_a_robot_boxed_in_a_long_narrow_corridor_plans_out_with_the_narrow_margin():
    vmap = narrow_corridor(0.5, 1.0, 3.0)
    middle = (2.0, 0.0)  # over 0.6 m (the escape radius) from either mouth
    assert PlanningModule(OFF).plan(vmap, ROOM, middle, (3.6, 0.0)).failure is PlanFailure.START_BOXED_IN
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, middle, (3.6, 0.0))
    assert r.waypoints is not None and r.narrow, r.reason
    assert r.target[0] == pytest.approx(3.6, abs=RES)


def test_a_goal_inside_an_obstacle_is_not_retried():
    vmap = wall_with_gap(0.5)
    beside_the_wall = (2.275, -0.8)  # 0.25 m from the wall's cells: in the full margin, not the narrow
    no_snap = dataclasses.replace(SETTINGS, goal_snap_radius_m=0.0)
    r = PlanningModule(no_snap).plan(vmap, ROOM, EAST, beside_the_wall)
    assert r.failure is PlanFailure.GOAL_IN_OBSTACLE
    assert not r.narrow


def test_the_narrow_margin_is_validated_and_off_when_not_narrower():
    for bad in (-0.01, math.nan, math.inf):
        with pytest.raises(ValueError):
            PlanningSettings(narrow_margin_m=bad)
    same = dataclasses.replace(SETTINGS, narrow_margin_m=SETTINGS.inflation_margin_m)
    assert not same.narrows and SETTINGS.narrows and not OFF.narrows
    assert PlanningModule(same).plan(wall_with_gap(0.5), ROOM, WEST, EAST).failure is PlanFailure.NO_PATH


def test_a_server_way_planned_at_the_narrow_margin_is_followed_through_a_gap_only_that_margin_opens():
    """The wall's upper end is unseen, so the full margin plans round it through unknown floor; the server's
    way over seen floor goes through the 0.5 m gap. Planned by the server at the narrow margin, it is taken,
    marked narrow; any other way is checked at the full margin and refused."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 0.6)  # the floor north of y = 0.6 stays unknown
    wall_x(vmap, 2.02, -2.0, -0.25, from_x=0.0)
    wall_x(vmap, 2.02, 0.25, 0.6, from_x=0.0)
    through = np.array([WEST, (2.0, 0.0), EAST])
    own = PlanningModule(SETTINGS).plan(vmap, ROOM, WEST, EAST)
    assert own.waypoints is not None and not own.narrow and max(y for _, y in own.waypoints) > 0.6
    r = PlanningModule(SETTINGS).plan(vmap, ROOM, WEST, EAST, hint=through, hint_narrow=True)
    assert r.hinted and r.narrow and r.waypoints[-1] == r.target
    assert not PlanningModule(SETTINGS).plan(vmap, ROOM, WEST, EAST, hint=through).hinted  # a full-margin way
    off = PlanningModule(OFF).plan(vmap, ROOM, WEST, EAST, hint=through, hint_narrow=True)
    assert not off.hinted  # no narrow margin
    gap_04 = wall_with_gap(0.4)
    closed = PlanningModule(SETTINGS).plan(gap_04, ROOM, WEST, EAST, hint=through, hint_narrow=True)
    assert not closed.hinted  # narrower than the body and the narrow margin
