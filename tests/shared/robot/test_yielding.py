"""The Yielder on hand-made maps: who asks this robot to yield, where it makes way, how long it holds."""

from __future__ import annotations

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.robot.map_planner import MapPlanner
from shared.robot.neighbours import NeighbourTable
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.right_of_way import RightOfWaySettings
from shared.robot.safety import SweptArea
from shared.robot.yielding import HoldVerdict, Yielder
from tests.shared.robot.map_builders import BAND_M, RADIUS_M, RES, free_box

ROW = RightOfWaySettings()
ME, OTHER = "r2", "r1"
ME_XY, OTHER_XY = (4.5, 0.5), (3.0, 0.5)  # head-on in a corridor along y = 0.5
TIMEOUT_S = 2.0


def corridor(alcove: bool, length_m: float = 8.0) -> VoxelMap:
    """A known-free corridor 1 m wide along x (y 0..1), with an alcove 1 m deep north at x 5.2..6.2;
    everything else stays unknown, which these tests' planner treats as blocked."""
    vmap = VoxelMap(RES)
    free_box(vmap, 0.0, length_m, 0.0, 1.0)
    if alcove:
        free_box(vmap, 5.2, 6.2, 1.0, 2.0)
    return vmap


def yielder(vmap: VoxelMap) -> tuple[Yielder, NeighbourTable]:
    planner = PlanningModule(PlanningSettings(unknown_is_free=False))
    area = Boundary(Aabb((0.0, 0.0, 0.0), (8.0, 2.0, 0.5)))
    maps = MapPlanner(planner, vmap, ObstacleMemory(RES, *BAND_M), SweptArea(RES, RADIUS_M), area)
    table = NeighbourTable(ME, Pose2D(), TIMEOUT_S)
    return Yielder(ME, ROW, RES, maps, table), table


def waits_on_me(table: NeighbourTable, since_s: float, now_s: float, xy=OTHER_XY, goal=(7.5, 0.5)) -> None:
    """Robot r1 reports at ``since_s`` that it waits on this robot, and again at ``now_s``."""
    for t in (since_s, now_s):
        table.report(OTHER, Pose2D(), Pose2D(xy[0], xy[1], 0.0), t, goal, ME)


# ---- who asks --------------------------------------------------------------------------------------


def test_a_robot_that_waited_long_enough_asks_to_pass():
    y, table = yielder(corridor(alcove=True))
    assert y.asked_by(0.0, "") is None
    waits_on_me(table, 0.0, ROW.yield_after_s - 0.1)
    assert y.asked_by(ROW.yield_after_s - 0.1, "") is None  # not long enough
    waits_on_me(table, 0.0, ROW.yield_after_s)
    name, n = y.asked_by(ROW.yield_after_s, "")
    assert name == OTHER and n.waiting_on == ME


def test_in_a_mutual_wait_the_robot_with_the_right_of_way_is_not_asked():
    y, table = yielder(corridor(alcove=True))
    table.report("r3", Pose2D(), Pose2D(1.0, 0.5, 0.0), 0.0, None, "r4")  # waits on someone else
    waits_on_me(table, 0.0, 2.0)
    assert y.asked_by(2.0, OTHER)[0] == OTHER  # r2 waits on r1 too, but r1 sorts first: r2 yields
    me_first = Yielder("r0", ROW, RES, y.maps, NeighbourTable("r0", Pose2D(), TIMEOUT_S))
    me_first.neighbours.report(OTHER, Pose2D(), Pose2D(*OTHER_XY, 0.0), 0.0, (7.5, 0.5), "r0")
    me_first.neighbours.report(OTHER, Pose2D(), Pose2D(*OTHER_XY, 0.0), 2.0, (7.5, 0.5), "r0")
    assert me_first.asked_by(2.0, OTHER) is None  # r0 waits on r1 too, and r0 sorts first


def test_in_a_mutual_wait_a_robot_without_a_goal_has_the_right_of_way():
    """An idle robot making way out of a dead end meets the robot that wants in: that one backs off."""
    maps = yielder(corridor(alcove=True))[0].maps
    y = Yielder("r0", ROW, RES, maps, NeighbourTable("r0", Pose2D(), TIMEOUT_S))
    for t in (0.0, 2.0):
        y.neighbours.report(OTHER, Pose2D(), Pose2D(*OTHER_XY, 0.0), t, None, "r0")  # r1: no goal
    assert y.asked_by(2.0, OTHER, have_goal=True)[0] == OTHER  # r0 sorts first but has a goal: r0 yields
    assert y.asked_by(2.0, OTHER, have_goal=False) is None  # neither has one: name order, r0 first


# ---- where to ----------------------------------------------------------------------------------------


def test_it_makes_way_into_the_alcove_clear_of_the_other_robots_path():
    y, table = yielder(corridor(alcove=True))
    waits_on_me(table, 0.0, 2.0)
    route = y.begin(2.0, OTHER, table.get(OTHER), Pose2D(*ME_XY, np.pi))
    assert route is not None
    x, yy = route.waypoints[-1]
    assert 5.2 < x < 6.2 and yy >= 0.5 + ROW.clear_of_path_m - RES
    assert y.current.other == OTHER and y.current.since_s == 2.0 and y.current.moved_s == 2.0


def test_it_drives_backwards_to_a_spot_behind_it():
    y, table = yielder(corridor(alcove=True))
    waits_on_me(table, 0.0, 2.0)
    route = y.begin(2.0, OTHER, table.get(OTHER), Pose2D(*ME_XY, np.pi))  # facing the other robot
    assert route.reverse  # the alcove lies behind


def test_in_a_dead_end_it_makes_way_past_the_other_robot():
    """The corridor ends within the other robot's 4 m path horizon: no spot on this side is clear of its way,
    so the spot lies past that robot (which backs off when they meet: see must_yield)."""
    y, table = yielder(corridor(alcove=False, length_m=6.0))
    waits_on_me(table, 0.0, 2.0)
    route = y.begin(2.0, OTHER, table.get(OTHER), Pose2D(*ME_XY, np.pi))
    assert route is not None and y.spots_past == 1
    assert route.waypoints[-1][0] <= OTHER_XY[0] - ROW.clear_of_robot_m + RES


def test_with_no_room_either_side_it_stays_put_but_yields():
    y, table = yielder(corridor(alcove=False, length_m=5.0))
    waits_on_me(table, 0.0, 2.0, xy=(0.6, 0.5))  # its way runs the corridor's whole length
    assert y.begin(2.0, OTHER, table.get(OTHER), Pose2D(*ME_XY, np.pi)) is None
    assert y.current is not None and y.spots_past == 0


def test_the_predicted_path_runs_ahead_of_the_robot_and_along_its_plan():
    y, table = yielder(corridor(alcove=True))
    waits_on_me(table, 0.0, 0.0)
    path = y.predicted_path(table.get(OTHER))
    assert path[:, 0].max() == pytest.approx(OTHER_XY[0] + ROW.path_horizon_m, abs=RES)
    assert np.abs(path[:, 1] - 0.5).max() < 0.3  # along the corridor


# ---- how long ------------------------------------------------------------------------------------------


def begun(alcove=True):
    y, table = yielder(corridor(alcove))
    waits_on_me(table, 0.0, 2.0)
    y.begin(2.0, OTHER, table.get(OTHER), Pose2D(*ME_XY, np.pi))
    return y, table


def test_it_holds_while_driving_to_the_spot():
    y, _ = begun()
    assert y.hold(3.0, Pose2D(*ME_XY), arrived=False) is HoldVerdict.HOLD


def test_it_ends_once_the_other_robot_is_gone_or_has_passed():
    y, table = begun()
    assert y.hold(2.0 + TIMEOUT_S + 0.1, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.END  # gone
    y, table = begun()
    table.report(OTHER, Pose2D(), Pose2D(7.0, 0.5, 0.0), 6.0, None, "")  # past, no longer waiting
    assert y.hold(6.0, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.END
    table.report(OTHER, Pose2D(), Pose2D(6.0, 0.5, 0.0), 6.1, None, "")  # right below the spot
    assert y.hold(6.1, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.HOLD


def test_it_chooses_again_when_the_other_robot_still_waits():
    y, table = begun()
    waits_on_me(table, 0.0, 3.0)
    assert y.hold(3.0, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.HOLD  # the spot was chosen at 2 s
    waits_on_me(table, 0.0, 2.0 + ROW.yield_after_s)
    assert y.hold(2.0 + ROW.yield_after_s, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.RETRY
    y.retry(4.0, Pose2D(5.7, 1.5))
    assert y.current.since_s == 2.0 and y.current.moved_s == 4.0  # the yield keeps its start


def test_it_gives_up_holding_after_hold_max_s_and_on_end():
    y, table = begun()
    waits_on_me(table, 0.0, 2.0 + ROW.hold_max_s)
    assert y.hold(2.0 + ROW.hold_max_s, Pose2D(5.7, 1.5), arrived=False) is HoldVerdict.END
    y.end()
    assert y.current is None
    assert y.hold(20.0, Pose2D(5.7, 1.5), arrived=True) is HoldVerdict.END


def test_a_spot_it_gets_no_nearer_to_is_given_up_and_left_out_of_the_next_choice():
    y, table = begun()
    first = y.current.spot
    stuck = Pose2D(*ME_XY, np.pi)  # its look-ahead holds it where it began
    assert y.hold(2.0 + ROW.spot_stall_s - 0.1, stuck, arrived=False) is HoldVerdict.HOLD
    assert y.hold(2.0 + ROW.spot_stall_s, stuck, arrived=False) is HoldVerdict.RETRY
    assert y.spots_given_up == 1
    waits_on_me(table, 0.0, 2.0 + ROW.spot_stall_s)
    route = y.retry(2.0 + ROW.spot_stall_s, stuck)
    assert route is not None and y.current.since_s == 2.0  # the yield keeps its start
    again = y.current.spot
    assert np.hypot(again[0] - first[0], again[1] - first[1]) > ROW.failed_spot_radius_m
    # Once the memory has passed, the first spot may be chosen again.
    later_s = 2.0 + ROW.spot_stall_s + ROW.failed_spot_memory_s
    waits_on_me(table, later_s - 2.0, later_s)
    y.begin(later_s, OTHER, table.get(OTHER), stuck)
    assert y.current.spot == first


def test_a_robot_on_its_way_to_the_spot_keeps_it():
    y, _ = begun()
    x0, y0 = ME_XY
    sx, sy = y.current.spot
    for k in range(1, 4):  # a tenth of the way every spot_stall_s / 2
        f = 0.1 * k
        pose = Pose2D(x0 + f * (sx - x0), y0 + f * (sy - y0), np.pi)
        assert y.hold(2.0 + k * ROW.spot_stall_s / 2, pose, arrived=False) is HoldVerdict.HOLD
