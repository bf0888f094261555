"""PlanningModule on hand-made VoxelMaps: projection, inflation, A*, goal snapping, escape, neighbours."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.body import RobotBody
from shared.boundary import Boundary
from shared.geometry import Aabb
from shared.mapping import OCCUPIED
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanFailure, PlanningModule, PlanningSettings, mark_discs
from shared.robot.obstacle_memory import ObstacleMemory
from tests.shared.robot.map_builders import RES, centres, free_box, wall_x, wall_y

SETTINGS = PlanningSettings()
ROOM = Boundary(Aabb((0.0, -1.5, 0.0), (4.0, 1.5, 0.5)))


def room_with_wall() -> VoxelMap:
    """A known-free 4 x 3 m room with a 1.6 m wall across its middle at x = 2 (a gap at each end)."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    wall_x(vmap, 2.02, -0.8, 0.8, from_x=0.0)
    return vmap


def occupied_xy(vmap: VoxelMap) -> np.ndarray:
    """Return the centres of occupied columns in the planning band."""
    cells, origin = vmap.project_2d(SETTINGS.band_lo_m, SETTINGS.band_hi_m, (-1.0, -2.0), (5.0, 2.0))
    ii, jj = np.nonzero(cells == OCCUPIED)
    return origin + (np.stack([ii, jj], axis=1) + 0.5) * RES


def path_samples(start, waypoints, step: float = 0.01) -> np.ndarray:
    """Return points along the polyline start -> waypoints."""
    pts = [np.asarray(start, dtype=float)] + [np.asarray(w, dtype=float) for w in waypoints]
    out = []
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(2, int(np.linalg.norm(b - a) / step) + 1)
        out.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    return np.concatenate(out)


def min_clearance(samples: np.ndarray, obstacles: np.ndarray) -> float:
    d = np.hypot(samples[:, None, 0] - obstacles[None, :, 0], samples[:, None, 1] - obstacles[None, :, 1])
    return float(d.min())


def test_the_map_projects_the_wall_as_occupied_columns():
    obs = occupied_xy(room_with_wall())
    assert len(obs) == 32  # 1.6 m of wall, one 5 cm column thick
    assert np.allclose(obs[:, 0], 2.025)


def test_path_goes_around_the_wall_with_clearance():
    vmap = room_with_wall()
    start, goal = (1.0, 0.0), (3.0, 0.0)
    r = PlanningModule().plan(vmap, ROOM, start, goal)
    assert r.waypoints is not None, r.reason
    assert r.target == pytest.approx(goal, abs=RES)
    assert r.waypoints[-1] == pytest.approx(r.target)
    samples = path_samples(start, r.waypoints)
    clearance = min_clearance(samples, occupied_xy(vmap))
    assert clearance >= SETTINGS.body.radius_m
    assert clearance >= SETTINGS.body.radius_m + SETTINGS.inflation_margin_m - RES
    # It had to detour past an end of the wall.
    assert np.abs(samples[:, 1]).max() > 0.8 + SETTINGS.body.radius_m
    # Straight runs are pruned: a handful of waypoints, not one per cell.
    assert len(r.waypoints) <= 6


def test_path_in_open_space_is_a_straight_line():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.5))
    assert r.waypoints is not None and len(r.waypoints) == 1
    assert r.waypoints[0] == pytest.approx((3.5, 0.5), abs=RES)
    assert not r.blocked_by_robots


def test_goal_inside_an_obstacle_snaps_to_a_free_cell():
    vmap = room_with_wall()
    pm = PlanningModule()
    goal = (2.02, 0.0)  # on the wall
    r = pm.plan(vmap, ROOM, (1.0, 0.0), goal)
    assert r.waypoints is not None, r.reason
    assert r.target != pytest.approx(goal, abs=RES)
    assert math.dist(r.target, goal) <= SETTINGS.goal_snap_radius_m
    grid = pm.grid(vmap, ROOM, [(1.0, 0.0), goal])
    blocked = pm.blocked(grid, [])
    assert not blocked[grid.world_to_cell(*r.target)]
    assert blocked[grid.world_to_cell(*goal)]


def test_goal_far_inside_an_obstacle_is_reported():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    for _ in range(2):  # a 1.6 x 2 m block, its 0.3 m high top hit by rays from above
        for x in centres(2.0, 3.6):
            for y in centres(-1.0, 1.0):
                vmap.insert_scan(np.array([x, y, 1.0]), np.array([[x, y, 0.3]]), np.zeros((0, 3)))
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (2.8, 0.0))
    assert r.waypoints is None
    assert r.reason == "goal in an obstacle"


def test_start_blocked_returns_an_escape_point():
    vmap = room_with_wall()
    pm = PlanningModule()
    start = (1.85, 0.0)  # 0.17 m from the wall: inside the inflated zone
    r = pm.plan(vmap, ROOM, start, (0.5, 0.0))
    assert r.waypoints is None
    assert r.reason == "start blocked"
    assert r.failure is PlanFailure.START_BLOCKED and r.start_blocked
    assert r.escape is not None
    grid = pm.grid(vmap, ROOM, [start, (0.5, 0.0)])
    blocked = pm.blocked(grid, [])
    assert blocked[grid.world_to_cell(*start)]
    assert not blocked[grid.world_to_cell(*r.escape)]
    assert math.dist(r.escape, start) <= SETTINGS.escape_radius_m
    assert r.escape[0] < start[0]  # away from the wall


def test_start_boxed_in_has_no_escape():
    vmap = VoxelMap(RES)  # all unknown, and unknown is blocked
    pm = PlanningModule(PlanningSettings(unknown_is_free=False))
    r = pm.plan(vmap, ROOM, (1.0, 0.0), (3.0, 0.0))
    assert r.waypoints is None and r.escape is None
    assert r.reason.startswith("start blocked")
    assert r.failure is PlanFailure.START_BOXED_IN and r.start_blocked


def test_unknown_cells_free_or_blocked_by_setting():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 1.5, -1.5, 1.5)  # known free up to x = 1.5, unknown beyond
    start, goal = (0.5, 0.0), (3.5, 0.0)
    free = PlanningModule(PlanningSettings(unknown_is_free=True)).plan(vmap, ROOM, start, goal)
    assert free.waypoints is not None
    assert free.target == pytest.approx(goal, abs=RES)
    blocked = PlanningModule(PlanningSettings(unknown_is_free=False)).plan(vmap, ROOM, start, goal)
    assert blocked.waypoints is None
    assert blocked.reason in ("goal in an obstacle", "no path")
    # A goal within the known part is still reachable with unknown blocked.
    near = PlanningModule(PlanningSettings(unknown_is_free=False)).plan(vmap, ROOM, start, (1.0, 0.5))
    assert near.waypoints is not None


def test_unknown_outside_the_boundary_is_no_shortcut():
    """A gap in what is seen of a wall on the boundary must not open a way round through unseen space."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.0, -1.5, 1.5)
    wall_x(vmap, 2.02, -1.5, 1.5, from_x=0.0)  # across the whole room, but not beyond its edges
    start, goal = (1.0, 0.0), (3.0, 0.0)
    r = PlanningModule().plan(vmap, ROOM, start, goal)
    assert r.waypoints is None and r.reason == "no path"
    wide = Boundary(Aabb((0.0, -2.5, 0.0), (4.0, 2.5, 0.5)))  # the unknown beyond the wall's ends is inside
    around = PlanningModule().plan(vmap, wide, start, goal)
    assert around.waypoints is not None
    assert np.abs(path_samples(start, around.waypoints)[:, 1]).max() > 1.5


def test_remembered_obstacle_is_planned_around():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    mem = ObstacleMemory(RES, SETTINGS.band_lo_m, SETTINGS.band_hi_m, min_hits=1)
    mem.add_hits(np.array([[2.0 + 0.01, y, 0.3] for y in centres(-0.8, 0.8)]))
    start = (1.0, 0.0)
    straight = PlanningModule().plan(vmap, ROOM, start, (3.0, 0.0))
    assert len(straight.waypoints) == 1
    r = PlanningModule().plan(vmap, ROOM, start, (3.0, 0.0), memory=mem)
    assert r.waypoints is not None and len(r.waypoints) >= 2
    assert np.abs(path_samples(start, r.waypoints)[:, 1]).max() > 0.8


def test_no_path_when_the_goal_is_walled_off():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    wall_x(vmap, 2.02, -2.0, 2.0, from_x=0.0)  # wall right across the room and beyond its margin
    r = PlanningModule().plan(vmap, ROOM, (1.0, 0.0), (3.0, 0.0))
    assert r.waypoints is None
    assert r.reason == "no path"


def corridor_map() -> VoxelMap:
    """A 0.8 m wide corridor along x (walls at y = +-0.4), in the open room otherwise free."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    wall_y(vmap, 0.42, -0.5, 4.5, from_y=0.0)
    wall_y(vmap, -0.42, -0.5, 4.5, from_y=0.0)
    return vmap


def test_a_neighbour_in_open_space_forces_a_detour():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    start, goal, other = (0.5, 0.0), (3.5, 0.0), (2.0, 0.0)
    r = PlanningModule().plan(vmap, ROOM, start, goal, neighbours=[other])
    assert r.waypoints is not None
    assert not r.blocked_by_robots
    samples = path_samples(start, r.waypoints)
    gap = float(np.hypot(samples[:, 0] - other[0], samples[:, 1] - other[1]).min())
    assert gap >= SETTINGS.neighbour_radius_m + SETTINGS.body.radius_m - RES


def test_a_path_blocked_only_by_a_robot_is_still_returned_and_flagged():
    vmap = corridor_map()
    pm = PlanningModule(PlanningSettings(inflation_margin_m=0.05))
    start, goal = (0.3, 0.0), (3.7, 0.0)
    alone = pm.plan(vmap, ROOM, start, goal)
    assert alone.waypoints is not None, alone.reason
    assert not alone.blocked_by_robots
    r = pm.plan(vmap, ROOM, start, goal, neighbours=[(2.0, 0.0)])
    assert r.waypoints is not None
    assert r.blocked_by_robots
    assert r.target == pytest.approx(alone.target)


def test_mark_discs_marks_cells_within_the_radius_only():
    pm = PlanningModule()
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    grid = pm.grid(vmap, ROOM, [])
    mask = np.zeros(grid.shape, dtype=bool)
    mark_discs(mask, grid, [(2.0, 0.0), (100.0, 100.0)], 0.3)
    ii, jj = np.nonzero(mask)
    centres = np.asarray(grid.origin_xy) + (np.stack([ii, jj], axis=1) + 0.5) * RES
    d = np.hypot(centres[:, 0] - 2.0, centres[:, 1])
    assert d.max() <= 0.3 + RES
    assert mask.sum() == pytest.approx(math.pi * 0.3**2 / RES**2, rel=0.15)


def test_settings_are_validated():
    with pytest.raises(ValueError):
        PlanningSettings(body=RobotBody(radius_m=0.0))
    with pytest.raises(ValueError):
        PlanningSettings(band_lo_m=0.5, band_hi_m=0.4)


# --- route hysteresis: a periodic replan keeps the route being followed while it is still good -----------

AT_THE_WALLS_END = (2.2, 0.8)  # a robot standing by the wall's upper end, beside the upper way round


def side_of(waypoints) -> float:
    """Return +1 for a route past the wall's upper end, -1 for one past its lower end."""
    return float(np.sign(np.mean([w[1] for w in waypoints])))


def test_a_route_a_neighbour_only_grazes_is_kept():
    vmap = room_with_wall()
    pm = PlanningModule(PlanningSettings(route_keep_slack_m=0.25))  # clear of the cells' rounding either way
    start, goal = (1.0, 0.0), (3.0, 0.0)
    current = pm.plan(vmap, ROOM, start, goal).waypoints
    fresh = pm.plan(vmap, ROOM, start, goal, [AT_THE_WALLS_END])
    assert side_of(fresh.waypoints) == -side_of(current)  # the full disc closes the upper way
    kept = pm.plan(vmap, ROOM, start, goal, [AT_THE_WALLS_END], current=current)
    assert kept.kept
    assert kept.waypoints == current
    assert kept.target == pytest.approx(fresh.target)
    assert not PlanningModule(PlanningSettings(route_keep_slack_m=0.0)).plan(
        vmap, ROOM, start, goal, [AT_THE_WALLS_END], current=current
    ).kept  # no slack: the full disc decides


def test_a_route_through_a_neighbour_is_replaced():
    vmap, pm = room_with_wall(), PlanningModule()
    start, goal = (1.0, 0.0), (3.0, 0.0)
    current = pm.plan(vmap, ROOM, start, goal).waypoints
    r = pm.plan(vmap, ROOM, start, goal, [current[1]], current=current)  # a robot on the route's first bend
    assert not r.kept
    assert side_of(r.waypoints) == -side_of(current)


def test_a_route_into_a_new_obstacle_is_replaced():
    vmap, pm = room_with_wall(), PlanningModule()
    start, goal = (1.0, 0.0), (3.0, 0.0)
    current = pm.plan(vmap, ROOM, start, goal).waypoints
    wall_x(vmap, 2.02, 0.8, 1.5, from_x=0.0)  # the upper gap is seen closed
    r = pm.plan(vmap, ROOM, start, goal, current=current)
    assert not r.kept
    assert side_of(r.waypoints) == -side_of(current)


def test_a_route_no_disc_closes_is_replaced_by_the_new_plan():
    """Without robots in the way the replan behaves as without the hysteresis: the new plan is taken."""
    vmap, pm = room_with_wall(), PlanningModule()
    start, goal = (1.0, 0.0), (3.0, 0.0)
    fresh = pm.plan(vmap, ROOM, start, goal)
    other_side = [(x, -y) for x, y in fresh.waypoints]  # as long, and clear
    r = pm.plan(vmap, ROOM, start, goal, current=other_side)
    assert not r.kept and r.waypoints == fresh.waypoints
    far = [(3.5, 3.5)]  # a robot nowhere near either way
    assert not pm.plan(vmap, ROOM, start, goal, far, current=other_side).kept


def test_a_grazed_route_is_replaced_when_the_new_one_is_shorter():
    vmap = room_with_wall()
    pm = PlanningModule(PlanningSettings(route_keep_slack_m=0.25))
    start, goal = (1.0, 0.0), (3.0, 0.0)
    grazed = pm.plan(vmap, ROOM, start, goal).waypoints
    longer = [(0.2, 1.2), *grazed]  # the same way past the robot, after a detour
    assert pm.plan(vmap, ROOM, start, goal, [AT_THE_WALLS_END], current=grazed).kept
    assert not pm.plan(vmap, ROOM, start, goal, [AT_THE_WALLS_END], current=longer).kept


# --- the server's route hint ---------------------------------------------------------------------------

HINT_AROUND = np.array([[0.5, 0.0], [2.0, 1.0], [3.5, 0.0]])  # a detour the open room does not need


def test_a_clear_hint_is_followed_from_its_segment_nearest_the_robot():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    own = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0))
    assert len(own.waypoints) == 1 and not own.hinted  # the map alone: straight
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0), hint=HINT_AROUND)
    assert r.hinted and r.waypoints == [(2.0, 1.0), own.target]
    later = PlanningModule().plan(vmap, ROOM, (2.3, 0.75), (3.5, 0.0), hint=HINT_AROUND)
    assert later.hinted and later.waypoints == [later.target]  # past the middle point: its last leg


def test_a_hint_that_ends_short_of_the_goal_is_followed_then_the_last_leg_is_this_map_s():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    short = np.array([[0.5, 0.0], [2.0, 1.0], [2.8, 0.5]])  # over known floor: 0.8 m short
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0), hint=short)
    assert r.hinted and r.waypoints[:2] == [(2.0, 1.0), (2.8, 0.5)] and r.waypoints[-1] == r.target
    near = np.array([[0.5, 0.0], [2.0, 1.0], [r.target[0] - 0.05, r.target[1]]])  # within a grid's rounding
    assert PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0), hint=near).waypoints == [(2.0, 1.0),
                                                                                             r.target]


def test_a_hint_that_ends_past_the_goal_is_cut_at_its_point_nearest_the_goal():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    # The server snapped the way's end 0.6 m past the goal: the robot must not drive there and back.
    past = np.array([[0.5, 0.0], [2.0, 1.0], [3.4, 0.1], [3.5, -0.5]])
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0), hint=past)
    assert r.hinted and r.waypoints == [(2.0, 1.0), (3.4, 0.1), r.target]  # not on to (3.5, -0.5)


def test_a_hint_through_what_this_map_knows_is_a_wall_or_a_robot_is_not_followed():
    vmap = room_with_wall()
    through = np.array([[1.0, 0.0], [2.0, 0.0], [3.0, 0.0]])  # the wall at x = 2 is in the way
    r = PlanningModule().plan(vmap, ROOM, (1.0, 0.0), (3.0, 0.0), hint=through)
    assert r.waypoints is not None and not r.hinted
    open_room = VoxelMap(RES)
    free_box(open_room, -0.5, 4.5, -1.5, 1.5)
    r = PlanningModule().plan(open_room, ROOM, (0.5, 0.0), (3.5, 0.0), [(2.0, 1.0)], hint=HINT_AROUND)
    assert r.waypoints is not None and not r.hinted  # another robot stands on the hint's corner


@pytest.mark.parametrize("hint", [np.zeros((1, 2)), np.array([[0.5, 0.0], [np.nan, 1.0]]), np.zeros((0, 2))])
def test_a_hint_of_no_use_leaves_the_map_s_plan(hint):
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    r = PlanningModule().plan(vmap, ROOM, (0.5, 0.0), (3.5, 0.0), hint=hint)
    assert r.waypoints is not None and not r.hinted


def test_the_nearest_segment_end_of_a_polyline():
    from shared.planning.planning_module import nearest_segment_end

    pts = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    assert nearest_segment_end(pts, (-1.0, -0.5)) == 1  # before the start: the first segment
    assert nearest_segment_end(pts, (1.0, 0.1)) == 1
    assert nearest_segment_end(pts, (2.2, 1.0)) == 2
    assert nearest_segment_end(pts, (0.2, 2.5)) == 3
    # By a vertex, just past it or not yet quite there, the robot goes on along the next segment ...
    assert nearest_segment_end(pts, (2.05, 0.1)) == 2 and nearest_segment_end(pts, (1.9, -0.05)) == 2
    assert nearest_segment_end(pts, (1.9, -0.05), slack_m=0.0) == 1  # (the nearest alone turned it back)
    # ... but not on one of a later leg that passes nearer than the slack (a way that doubles back).
    back = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.5], [0.0, 0.5]])
    assert nearest_segment_end(back, (1.0, 0.05)) == 1
    assert nearest_segment_end(pts, (-0.5, 2.1)) == 4  # past the last point: nothing of it is ahead
