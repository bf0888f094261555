"""GoalPursuit on hand-made maps: the multiplexer's goal beats the strategy's, a blocked start backs out,
and goals with no path are given up locally or reported to the server."""

from __future__ import annotations

import numpy as np
import pytest

from shared.boundary import Boundary
from shared.control.pose_fusion import PoseFusion
from shared.exploration.goal_set import GoalSet, ReportReason
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.planning.planning_module import PlanningModule, PlanningSettings, PlanResult
from shared.robot.client_module import ClientModule, GoalSource
from shared.robot.goal_pursuit import GoalPursuit, RobotBoxedInError
from shared.robot.map_planner import MapPlanner
from shared.robot.neighbours import NeighbourTable
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.phase import Phase
from shared.robot.safety import SweptArea
from shared.strategies.base import ExplorationStrategy
from tests.shared.robot.map_builders import BAND_M, RADIUS_M, RES, free_box, wall_x

ROOM = Aabb((0.0, -1.5, 0.0), (4.0, 1.5, 0.5))
BEHIND_THE_WALL = (3.0, 0.0, 0.3)  # the wall spans the whole area: no path leads there
START = Pose2D(0.5, 0.0, 0.0)


class Listed(ExplorationStrategy):
    """Offers fixed candidates and records what it is told."""

    name = "listed"

    def __init__(self, goals) -> None:
        super().__init__()
        self.goals = np.asarray(goals, dtype=float).reshape(-1, 3)
        self.unreachable_told: list[np.ndarray] = []
        self.finished_told: list[np.ndarray] = []

    def candidates(self, ctx):
        return self.goals[[not ctx.unreachable.contains(g) for g in self.goals]]

    def on_unreachable(self, goal, ctx):
        self.unreachable_told.append(goal)
        super().on_unreachable(goal, ctx)

    def on_finished(self, goal, ctx):
        self.finished_told.append(goal)


def room(wall: bool = True) -> VoxelMap:
    """A known-free 4 x 3 m room, with a wall from y -1.5 to 1.5 at x = 2 when ``wall``."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 4.5, -1.5, 1.5)
    if wall:
        wall_x(vmap, 2.02, -1.5, 1.5, from_x=0.0)
    return vmap


def pursuit(vmap: VoxelMap, strategy: ExplorationStrategy, at: Pose2D = START, planner=None) -> GoalPursuit:
    """Return a pursuit for robot r1 at ``at`` over ``vmap`` in ROOM, with no server heard yet."""
    memory, swept = ObstacleMemory(RES, *BAND_M), SweptArea(RES, RADIUS_M)
    maps = MapPlanner(planner or PlanningModule(), vmap, memory, swept, Boundary(ROOM))
    fusion = PoseFusion()
    fusion.on_odometry(at)
    client = ClientModule("r1", Pose2D(), server_timeout_s=5.0)
    neighbours = NeighbourTable("r1", Pose2D(), 2.0)
    rng = np.random.default_rng(0)
    return GoalPursuit(strategy, client, maps, fusion, neighbours, GoalSet(0.15), rng, 6, 0.15)


def test_the_strategys_first_reachable_goal_is_followed():
    s = Listed([BEHIND_THE_WALL, (1.5, 1.0, 0.3)])
    p = pursuit(room(), s)
    phase, route = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW and not route.reverse
    assert route.waypoints[-1] == pytest.approx((1.5, 1.0), abs=RES)
    assert p.active.source is GoalSource.LOCAL and p.active.target == pytest.approx((1.5, 1.0), abs=RES)
    assert len(s.unreachable_told) == 1 and s.unreachable_told[0][0] == BEHIND_THE_WALL[0]
    assert p.last_plan_s == 0.0


def test_when_no_candidate_is_left_the_robot_is_done():
    p = pursuit(room(), Listed([BEHIND_THE_WALL]))
    assert p.step(0.0, following=False) == (Phase.DONE, None)
    assert p.active is None


def test_a_server_goal_beats_the_strategys_and_is_reported_when_unreachable():
    s = Listed([(1.5, 1.0, 0.3)])
    p = pursuit(room(), s)
    p.client.on_goals(0.0, {"r1": BEHIND_THE_WALL}, [], False)
    assert p.step(0.0, following=False) == (Phase.WAIT, None)
    (reported,) = p.take_unreachable_reports()
    assert reported.goal[0] == BEHIND_THE_WALL[0] and reported.reason is ReportReason.UNREACHABLE
    assert s.unreachable_told == []  # the strategy's own goals are untouched
    assert p.take_unreachable_reports() == []


def test_a_reached_server_goal_is_never_taken_again():
    p = pursuit(room(), Listed([]))
    p.client.on_goals(0.0, {"r1": (1.5, 1.0, 0.3)}, [], False)
    phase, _ = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW and p.active.source is GoalSource.SERVER
    p.finish()
    assert p.active is None and p.finished_goals == 1
    (reported,) = p.take_unreachable_reports()
    assert reported.reason is ReportReason.REACHED  # offered no more, but not given up
    assert p.client.multiplex(0.5) == (GoalSource.LOCAL, None)


def test_a_live_server_without_a_goal_for_this_robot_means_wait():
    p = pursuit(room(), Listed([(1.5, 1.0, 0.3)]))
    p.client.on_goals(0.0, {}, [], False)
    assert p.step(0.0, following=False) == (Phase.WAIT, None)
    p.client.on_goals(1.0, {}, [], True)
    assert p.step(1.0, following=False) == (Phase.DONE, None)


def test_a_blocked_start_backs_out_first():
    p = pursuit(room(), Listed([(1.0, 1.0, 0.3)]), at=Pose2D(1.85, 0.0, 0.0))  # 0.17 m from the wall
    phase, route = p.step(0.0, following=False)
    assert phase is Phase.BACKOUT
    assert route.reverse  # the free cell lies behind the robot, which faces the wall
    (x, y), = route.waypoints
    assert x < 1.85 and np.hypot(x - 1.85, y) >= 0.15 - 1e-9  # at least min_escape_m away


def test_a_boxed_in_start_raises_and_keeps_the_goal():
    """All unknown, and unknown is blocked: no free cell anywhere near the start."""
    blind = PlanningModule(PlanningSettings(unknown_is_free=False))
    p = pursuit(VoxelMap(RES), Listed([(3.0, 0.0, 0.3)]), planner=blind)
    with pytest.raises(RobotBoxedInError):
        p.step(0.0, following=False)
    assert p.active is not None  # no fault of the goal: it is neither given up nor dropped


def room_with_gap(gap_m: float = 0.5) -> VoxelMap:
    """The room, its wall at x = 2 open in one gap of ``gap_m`` round y = 0 (the full margin closes 0.5 m)."""
    vmap = room(wall=False)
    wall_x(vmap, 2.02, -1.5, -gap_m / 2, from_x=0.0)
    wall_x(vmap, 2.02, gap_m / 2, 1.5, from_x=0.0)
    return vmap


def test_a_goal_behind_a_narrow_gap_is_followed_with_the_narrow_margin():
    s = Listed([(3.0, 0.0, 0.3)])
    p = pursuit(room_with_gap(), s)
    phase, route = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW, s.unreachable_told
    assert p.active.narrow and p.narrow_routes == 1
    assert route.waypoints[-1] == pytest.approx((3.0, 0.0), abs=RES)
    off = PlanningModule(PlanningSettings(narrow_margin_m=None))
    assert pursuit(room_with_gap(), Listed([(3.0, 0.0, 0.3)]), planner=off).step(0.0, False)[0] is Phase.DONE


def test_the_strategy_may_ask_for_the_planner_grid_at_the_narrow_margin():
    p = pursuit(room_with_gap(), Listed([]))
    plan_grid = p.context(0.0).plan_grid
    full, narrow = plan_grid()[1], plan_grid(True)[1]
    assert (full >= narrow).all() and full.sum() > narrow.sum()  # the narrow mask blocks less, no more


def test_a_server_goal_s_way_marked_narrow_is_kept_with_the_active_goal():
    p = pursuit(room(), Listed([]))
    way = np.array([[0.5, 0.0], [1.5, 1.0]])
    p.client.on_goals(0.0, {"r1": (1.5, 1.0, 0.3)}, [], False, None, {"r1": way}, ("r1",))
    p.step(0.0, following=False)
    assert p.active is not None and p.active.hint_narrow and p.active.hint is not None


def test_a_robot_held_in_the_narrow_gap_gives_the_goal_up_instead_of_backing_out():
    s = Listed([(3.0, 0.0, 0.3)])
    p = pursuit(room_with_gap(), s)
    p.step(0.0, following=False)
    p.fusion.on_odometry(Pose2D(2.0, 0.0, 0.0))  # in the gap, where the full margin blocks its cell
    assert p.replan_now(1.0) == (Phase.SELECT, None)  # the stuck watch's retry: no route kept
    assert p.active is None and len(s.unreachable_told) == 1
    wide = pursuit(room_with_gap(), Listed([(1.0, 1.0, 0.3)]), at=Pose2D(2.0, 0.0, 0.0))
    assert wide.step(2.0, following=False)[0] is Phase.BACKOUT  # a goal that needed no narrow route


def test_abandon_gives_the_goal_up():
    s = Listed([(1.5, 1.0, 0.3)])
    p = pursuit(room(), s)
    p.step(0.0, following=False)
    p.abandon(1.0)
    assert p.active is None and len(s.unreachable_told) == 1
    p.abandon(2.0)  # nothing left to give up
    assert len(s.unreachable_told) == 1


def test_a_periodic_replan_offers_the_route_being_followed_and_the_stuck_watchs_does_not():
    p = pursuit(room(wall=False), Listed([]))
    p.client.on_goals(0.0, {"r1": (3.0, 1.0, 0.3)}, [], False)
    _, route = p.step(0.0, following=False)
    offered = []
    real_plan = p.maps.plan

    # the planner keeps whatever it is offered
    def plan(start, goal, others, current=None, hint=None, hint_narrow=False):
        offered.append(current)
        r = real_plan(start, goal, others)
        return PlanResult(current, target=r.target, kept=True) if current else r

    p.maps.plan = plan
    assert p.step(1.0, following=True, current=route.waypoints) == (Phase.FOLLOW, None)  # it goes on
    assert offered == [route.waypoints] and p.routes_kept == 1
    phase, fresh = p.replan_now(2.0)  # held up: the stuck watch wants a fresh route
    assert offered[-1] is None and phase is Phase.FOLLOW and fresh is not None and p.routes_kept == 1
    p.step(3.0, following=False, current=route.waypoints)  # not following: nothing to keep
    assert offered[-1] is None


def test_a_server_goal_given_to_another_robot_is_kept_no_longer():
    p = pursuit(room(), Listed([(1.5, 1.0, 0.3)]))
    p.client.on_goals(0.0, {"r1": (1.5, -1.0, 0.3)}, [], False)
    phase, _ = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW and p.active.source is GoalSource.SERVER
    p.client.on_goals(1.0, {"r2": (1.5, -1.0, 0.3)}, [], False)  # the server gave it to r2
    assert p.step(1.0, following=True) == (Phase.WAIT, None)
    assert p.active is None  # it reports no goal while it waits
    assert p.take_unreachable_reports() == []  # and none is reported unreachable


def test_a_server_goal_given_up_while_held_up_is_reported_as_other():
    """abandon (held up or stalled) reports the server goal under "other", not as unreachable."""
    p = pursuit(room(), Listed([]))
    p.client.on_goals(0.0, {"r1": (1.5, 1.0, 0.3)}, [], False)
    phase, _ = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW
    p.abandon(1.0)
    (reported,) = p.take_unreachable_reports()
    assert reported.reason is ReportReason.OTHER and p.active is None
    assert p.unreachable.default_reason.value == ReportReason.UNREACHABLE.value  # the default is back


def test_a_server_goal_s_way_is_followed_where_this_robot_s_map_allows_it():
    p = pursuit(room(wall=False), Listed([]))
    way = np.array([[0.5, 0.0], [1.5, 1.0], [3.0, 0.0]])  # the server's way around what it knows
    p.client.on_goals(0.0, {"r1": (3.0, 0.0, 0.3)}, [], False, None, {"r1": way})
    phase, route = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW and p.hinted_routes == 1
    assert route.waypoints[0] == pytest.approx((1.5, 1.0))
    p.client.on_goals(1.0, {"r1": (3.0, 0.0, 0.3)}, [], False)  # the same goal, its way not sent again
    phase, route = p.step(1.0, following=True, current=route.waypoints)
    assert p.hinted_routes == 2  # the goal's way stays with it


def test_a_server_way_through_a_wall_this_robot_has_seen_is_not_followed():
    p = pursuit(room(), Listed([]))
    through = np.array([[0.5, 0.0], [3.0, 0.5], [1.5, 1.0]])  # crosses the wall at x = 2 twice
    p.client.on_goals(0.0, {"r1": (1.5, 1.0, 0.3)}, [], False, None, {"r1": through})
    phase, route = p.step(0.0, following=False)
    assert phase is Phase.FOLLOW and p.hinted_routes == 0  # its own plan, on this side of the wall
    assert all(x < 2.0 for x, _ in route.waypoints)
