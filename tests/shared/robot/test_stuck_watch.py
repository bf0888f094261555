"""The stuck watch: replan while held up, give the goal up at last, wait longer for a robot in the way."""

from __future__ import annotations

import math

from shared.robot.stuck_watch import StuckAction, StuckWatch

REPLAN_S, ABANDON_S, ROBOT_WAIT_S = 2.0, 8.0, 30.0
NEVER = -math.inf  # no planning step yet


def watch() -> StuckWatch:
    return StuckWatch(REPLAN_S, ABANDON_S, ROBOT_WAIT_S)


def held(w: StuckWatch, now_s: float, by_robot=False, has_goal=True, last_plan_s=NEVER) -> StuckAction:
    return w.update(now_s, True, by_robot, has_goal, last_plan_s)


def test_free_to_drive_is_no_action_and_resets_the_timer():
    w = watch()
    assert held(w, 0.0) is StuckAction.NONE
    assert w.update(1.9, False, False, True, NEVER) is StuckAction.NONE
    assert held(w, 3.0) is StuckAction.NONE  # held again only since 3.0 s


def test_held_up_it_replans_then_abandons_the_goal():
    w = watch()
    assert held(w, 0.0) is StuckAction.NONE
    assert held(w, 1.9) is StuckAction.NONE
    assert held(w, 2.0) is StuckAction.REPLAN
    assert held(w, 7.9) is StuckAction.REPLAN
    assert held(w, 8.0) is StuckAction.ABANDON
    assert held(w, 8.1) is StuckAction.NONE  # the timer starts afresh


def test_replans_are_spaced_by_replan_s_of_planning():
    w = watch()
    held(w, 0.0)
    assert held(w, 3.0, last_plan_s=1.5) is StuckAction.NONE
    assert held(w, 3.5, last_plan_s=1.5) is StuckAction.REPLAN


def test_a_robot_in_the_way_is_waited_on_longer():
    w = watch()
    held(w, 0.0, by_robot=True)
    assert held(w, ABANDON_S, by_robot=True, last_plan_s=ABANDON_S) is StuckAction.NONE
    assert held(w, ROBOT_WAIT_S, by_robot=True) is StuckAction.ABANDON


def test_without_a_goal_there_is_nothing_to_abandon():
    w = watch()
    held(w, 0.0, has_goal=False)
    assert held(w, 100.0, has_goal=False, last_plan_s=100.0) is StuckAction.NONE


# ---- on a RobotSystem with no goal ------------------------------------------------------------------

DT_S = 0.05


def test_held_up_backing_off_with_no_goal_selects_anew_instead_of_crashing():
    """A robot backing off with no goal (as after a stall gives its goal up), held by another robot behind
    it past the replan time: the stuck watch's replan has nothing to plan to. It used to raise
    AttributeError ('NoneType' object has no attribute 'goal') from the planner; now it stops and selects."""
    from shared.geometry import Aabb, Pose2D
    from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
    from shared.strategies.oens import Oens

    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    r.on_odometry(Pose2D())
    r.phase = Phase.BACKOUT
    r.follower.set_path([(-1.0, 0.0)], reverse=True)
    assert r.pursuit.active is None
    phases = []
    for k in range(int((REPLAN_S + 1.0) / DT_S)):
        r.on_neighbour("r2", Pose2D(), Pose2D(-0.6, 0.0), k * DT_S)  # stays right behind
        r.tick(k * DT_S, DT_S)
        phases.append(r.phase)
    assert phases[0] is Phase.BACKOUT
    assert Phase.BACKOUT not in phases[-5:]  # it gave the blocked back-off up
