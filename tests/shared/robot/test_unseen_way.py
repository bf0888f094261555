"""RobotSystem when the way ahead stays unknown after a peek: a strategy that opts in
(``drops_unseen_way_at_once``, e.g. tour) gives the goal up at once; the others hold until the stuck watch
acts."""

from __future__ import annotations

import numpy as np
import pytest

from shared.control.waypoint_follower import Route, WaypointFollower
from shared.geometry import Aabb, Pose2D
from shared.robot.client_module import GoalSource
from shared.robot.goal_pursuit import ActiveGoal
from shared.robot.phase import Phase
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.base import ExplorationStrategy
from tests.shared.robot.map_builders import free_box

ROOM = Aabb((-1.0, -1.5, 0.0), (4.0, 1.5, 0.5))
AT = Pose2D(0.9, 0.0, 0.0)
GOAL = (3.0, 0.0, 0.3)
NOW_S = 10.0
DT_S = 0.05  # one control period


class OneGoal(ExplorationStrategy):
    """Offers one goal ahead, through the unknown."""

    name = "one-goal"

    def candidates(self, ctx):
        goals = np.array([GOAL])
        return goals[[not ctx.unreachable.contains(g) for g in goals]]


class OneGoalDropping(OneGoal):
    name = "one-goal-dropping"
    drops_unseen_way_at_once = True


def _following_into_the_unknown(strategy: ExplorationStrategy) -> RobotSystem:
    """Return a robot at AT that follows a route toward GOAL, the floor known free behind it (x < AT.x) and
    unknown ahead, just after it backed up to look (a peek from here)."""
    s = RobotSystem(RobotConfig("r1", Pose2D(), ROOM, scan_at_start=False), strategy)
    free_box(s.map, -1.0, AT.x, -1.0, 1.0)
    s.fusion.on_odometry(AT)
    s.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array(GOAL), target=GOAL[:2])
    s.follower.follow(Route([GOAL[:2]]))
    s.phase = Phase.FOLLOW
    s.pursuit.last_plan_s = NOW_S  # no planning round due in this tick
    assert s.peek.move(NOW_S - 1.0, AT) is not None  # the peek from here, a second ago
    s.tick(NOW_S - DT_S, DT_S)  # the follower sets off (its look-ahead acts once it has a direction)
    return s


def test_an_opted_in_robot_gives_the_goal_up_at_once():
    s = _following_into_the_unknown(OneGoalDropping())
    v, _w = s.tick(NOW_S, DT_S)
    assert v == pytest.approx(0.0)
    assert s.unseen_drops == 1 and s.pursuit.active is None and s.phase is Phase.SELECT
    assert s.unreachable.contains(np.array(GOAL))  # given up for good: it is not chosen again


def test_other_robots_hold_the_goal_and_wait_for_the_stuck_watch():
    s = _following_into_the_unknown(OneGoal())
    v, _w = s.tick(NOW_S, DT_S)
    assert v == pytest.approx(0.0)
    assert s.unseen_drops == 0 and s.pursuit.active is not None and s.phase is Phase.FOLLOW


def _setting_off_with_nothing_known(at: Pose2D) -> RobotSystem:
    """Return a robot at ``at`` (its own frame: the start is the origin) that sets off toward GOAL on a map
    with nothing known, so that no peek is possible."""
    s = RobotSystem(RobotConfig("r1", Pose2D(), ROOM, scan_at_start=False), OneGoal())
    s.fusion.on_odometry(at)
    s.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array(GOAL), target=GOAL[:2])
    s.follower.follow(Route([GOAL[:2]]))
    s.phase = Phase.FOLLOW
    s.pursuit.last_plan_s = NOW_S
    s.tick(NOW_S - DT_S, DT_S)
    assert s.peek.move(NOW_S, at) is None  # no known-free way to look from
    return s


def test_with_no_way_to_look_from_it_goes_on_only_in_the_dead_zone_round_its_start():
    at_start = _setting_off_with_nothing_known(Pose2D(0.2, 0.0, 0.0))
    assert at_start.tick(NOW_S, DT_S)[0] > 0.0  # nothing near the start could have been seen yet
    away = _setting_off_with_nothing_known(Pose2D(1.5, 0.0, 0.0))
    for k in range(3):
        assert away.tick(NOW_S + k * DT_S, DT_S)[0] == pytest.approx(0.0)  # it waits: the stuck watch acts
    assert away.phase is Phase.FOLLOW and away.pursuit.active is not None


def test_after_a_peek_it_goes_on_in_the_dead_zone_round_its_start():
    """library-unseen, 2 robots, seed 3: a robot that had peeked beside its start could not move the 0.15 m
    that a second peek needs, and stood there for 190 s."""
    s = _setting_off_with_nothing_known(Pose2D(0.25, 0.1, 0.0))
    s.peek._last = (NOW_S - 1.0, 0.25, 0.1)  # it peeked from here a second ago
    assert not s.peek.may_peek(NOW_S, s.pose)
    assert s.tick(NOW_S, DT_S)[0] > 0.0
    away = _following_into_the_unknown(OneGoal())  # the same outside the dead zone: it waits
    assert away.tick(NOW_S, DT_S)[0] == pytest.approx(0.0)


def test_on_a_way_the_fleet_has_seen_it_drives_on_where_its_own_map_knows_nothing():
    """campus, 8 robots, seed 3 (session 25): a robot dropped goal after goal whose way crossed floor only
    the others had seen. The server's way (ActiveGoal.hint) is planned over floor the merged map knows."""
    s = _following_into_the_unknown(OneGoalDropping())
    s.pursuit.active.hint = np.array([(AT.x, AT.y), GOAL[:2]])
    assert s.tick(NOW_S, DT_S)[0] > 0.0
    assert s.unseen_drops == 0 and s.pursuit.active is not None and s.phase is Phase.FOLLOW


def test_a_way_the_fleet_has_seen_elsewhere_does_not_clear_the_floor_ahead():
    s = _following_into_the_unknown(OneGoalDropping())
    s.pursuit.active.hint = np.array([(AT.x, AT.y + 1.0), (GOAL[0], GOAL[1] + 1.0)])  # 1 m to the side
    assert s.tick(NOW_S, DT_S)[0] == pytest.approx(0.0)
    assert s.unseen_drops == 1


def test_at_an_angle_to_its_way_it_first_turns_to_face_it_then_gives_the_goal_up():
    """Its heading's corridor reaches floor beside the way: it turns in place to face the way squarely
    first (campus, 8 robots, seed 5, session 26), and only then gives the goal up."""
    s = _following_into_the_unknown(OneGoalDropping())
    s.fusion.on_odometry(Pose2D(AT.x, AT.y, 0.3))
    v, w = s.tick(NOW_S, DT_S)
    assert v == pytest.approx(0.0) and s.aligned_for_unseen_way == 1 and s.unseen_drops == 0
    assert s.pursuit.active is not None
    yaw, t = 0.3, NOW_S
    while s.unseen_drops == 0 and t < NOW_S + 3.0:  # turn as commanded, in place, until it gives up
        t += DT_S
        yaw += w * DT_S
        s.fusion.on_odometry(Pose2D(AT.x, AT.y, yaw))
        v, w = s.tick(t, DT_S)
        # At most one control period's creep as the turn ends (the look-ahead acts from the next tick, as
        # after any turn in place), never driving on.
        assert v <= WaypointFollower.MIN_SPEED_MPS
    assert s.unseen_drops == 1 and abs(yaw) < 0.1 and s.aligned_for_unseen_way == 1
