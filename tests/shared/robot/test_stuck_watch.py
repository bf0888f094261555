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


def test_turning_in_place_on_the_way_neither_starts_nor_restarts_the_timer():
    """A replan's first tick turns toward the first waypoint, with no corridor to check: the robot is still
    held up, so the goal is given up abandon_s after the hold began; a drive that is free does restart it."""
    w = watch()
    assert held(w, 0.0) is StuckAction.NONE
    for t in (2.0, 4.0, 6.0):
        assert w.update(t, False, False, True, NEVER, turning=True) is StuckAction.NONE
        held(w, t + 0.05, last_plan_s=t)
    assert held(w, ABANDON_S, last_plan_s=6.0) is StuckAction.ABANDON
    w = watch()
    held(w, 0.0)
    w.update(5.0, False, False, True, NEVER)  # drove on, free
    assert held(w, ABANDON_S) is StuckAction.NONE  # held only since 8.0 s
    w = watch()
    assert w.update(0.0, False, False, True, NEVER, turning=True) is StuckAction.NONE
    assert held(w, 1.0) is StuckAction.NONE
    assert held(w, 1.0 + ABANDON_S) is StuckAction.ABANDON  # the turn before did not count as held


def test_the_robot_tells_the_watch_when_it_turns_in_place_on_its_way():
    """RobotSystem passes ``turning`` exactly while following a route and turning in place."""
    from shared.control.waypoint_follower import Mode
    from shared.geometry import Aabb, Pose2D
    from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
    from shared.strategies.oens import Oens

    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    r.on_odometry(Pose2D())
    seen: list[bool] = []
    real = r.stuck_watch.update

    def record(*args, turning=False):
        seen.append(turning)
        return real(*args, turning=turning)

    r.stuck_watch.update = record
    r.phase = Phase.FOLLOW
    r.follower.set_path([(0.0, 1.0)])  # 90 degrees to the left: the follower turns in place first
    r.follower.update(r.pose, DT_S)
    assert r.follower.mode is Mode.ROTATE
    r._watch_stuck(0.0, False)
    r.follower.set_path([(1.0, 0.0)])  # straight ahead: it drives
    r.follower.update(r.pose, DT_S)
    assert r.follower.mode is Mode.FORWARD
    r._watch_stuck(DT_S, False)
    r.phase = Phase.SCAN
    r.follower.rotate_by(1.0)
    r.follower.update(r.pose, DT_S)
    r._watch_stuck(2 * DT_S, False)  # a scan turns too, but it is no route: no block to keep timing
    assert seen == [True, False, False]


def test_replans_that_start_at_the_robot_do_not_restart_the_watch():
    """A robot faces a wall 0.3 m ahead on a known-free strip; its goal lies beyond. Every replan gives a
    route that begins at the robot's own cell (within the follower's tolerance), then the waypoint beyond the
    wall. The look-ahead judges the waypoint it drives toward, so the plan's first tick is no release and the
    goal is given up abandon_s after the hold began (it used to stand until the 60 s progress watch)."""
    import numpy as np

    from shared.geometry import Aabb, Pose2D
    from shared.robot.client_module import GoalSource
    from shared.robot.goal_pursuit import ActiveGoal
    from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
    from shared.strategies.oens import Oens
    from tests.shared.robot.map_builders import free_box, wall_x

    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    free_box(r.map, -1.0, 2.0, -0.5, 0.5)
    wall_x(r.map, 0.3, -0.5, 0.5, from_x=-1.0)
    route = [(0.03, 0.0), (1.5, 0.0)]  # the plan's first point is the robot's own cell

    def replan(now_s: float):
        r.pursuit.last_plan_s = now_s
        r.follower.set_path(route)
        return None

    r.pursuit.step = lambda now_s, following, current=None: replan(now_s)  # the periodic planning step
    r.pursuit.replan_now = replan  # and the stuck watch's retry
    r.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array([1.5, 0.0, 0.0]))
    r.phase = Phase.FOLLOW
    r.follower.set_path(route)
    t = 0.0
    while t < ABANDON_S + 2.0 and r.pursuit.active is not None:
        r.on_odometry(Pose2D())
        r.tick(t, DT_S)
        t += DT_S
    assert r.pursuit.active is None  # given up ...
    assert t <= ABANDON_S + 0.5  # ... abandon_s after the hold began


def test_held_for_counts_from_the_first_held_step_and_a_free_step_resets_it():
    w = StuckWatch(2.0, 8.0, 30.0)
    assert w.held_for_s(0.0) == 0.0
    w.update(1.0, True, True, True, 0.0)
    w.update(2.5, True, True, True, 0.0)
    assert w.held_for_s(3.0) == 2.0
    w.update(3.5, False, False, True, 0.0)
    assert w.held_for_s(4.0) == 0.0
