"""No robot stuck for good: a robot that makes no progress for a minute while goals are left (wedged in a
gap between a wall and a box, pushing, backing off 0.2 m after each stall and pushing again) notices it,
gives its goal up, backs out the way it came and says so (``recoveries``, ``last_recovery_s``)."""

from __future__ import annotations

import numpy as np

from shared.control.waypoint_follower import Mode, Route
from shared.geometry import Aabb, Pose2D
from shared.robot.client_module import GoalSource
from shared.robot.goal_pursuit import ActiveGoal
from shared.robot.look_ahead import Verdict
from shared.robot.phase import Phase
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.robot.safety import Corridor
from shared.robot.stuck_watch import ProgressSettings, ProgressWatch
from shared.strategies.oens import Oens

DT = 0.05
WINDOW_S = ProgressSettings().window_s


def test_staying_put_while_working_is_no_progress_after_the_window():
    watch = ProgressWatch()
    hits = [k * DT for k in range(int(70 / DT)) if watch.update(k * DT, 0.1 * np.sin(k * DT), 0.0, True)]
    assert len(hits) == 1 and abs(hits[0] - WINDOW_S) < 2 * DT  # jiggling within 0.2 m is no progress


def test_moving_or_having_nothing_to_do_is_fine():
    moving, idle = ProgressWatch(), ProgressWatch()
    assert not any(moving.update(k * DT, 0.02 * k, 0.0, True) for k in range(int(70 / DT)))
    assert not any(idle.update(k * DT, 0.0, 0.0, False) for k in range(int(70 / DT)))


def test_waiting_now_and_then_neither_counts_nor_restarts_the_window():
    watch = ProgressWatch()
    working = [t < 40.0 or t >= 60.0 for t in (k * DT for k in range(int(100 / DT)))]  # waits 20 s at 40 s
    hits = [k * DT for k, w in enumerate(working) if watch.update(k * DT, 0.0, 0.0, w)]
    assert len(hits) == 1 and abs(hits[0] - (WINDOW_S + 20.0)) < 2 * DT  # 60 s of working time


def test_the_way_back_retraces_the_trail_for_a_metre():
    watch = ProgressWatch()
    for k in range(31):  # drove 3 m along +x
        watch.update(k * 0.5, 0.1 * k, 0.0, True)
    way = watch.way_back(3.0, 0.0)
    assert way[0][0] < 3.0 and abs(way[-1][0] - 2.0) < 0.11 and all(y == 0.0 for _, y in way)
    assert [x for x, _ in way] == sorted((x for x, _ in way), reverse=True)


def test_a_wedged_robot_with_a_goal_backs_out_the_way_it_came_and_says_so():
    """The robot drove 2 m into a gap and is wedged: its pose no longer changes whatever it commands. Its
    stall watch backs it off and drops the goal, again and again; after a minute the progress watch
    gives up on the place: it backs out along its trail, counted once."""
    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-5.0, -5.0, 0.0), (5.0, 5.0, 0.5))), Oens())
    r.pursuit.step = lambda now_s, following, current=None: None  # the goal stays: the step changes nothing
    t = 0.0
    for k in range(21):  # the way in
        r.on_odometry(Pose2D(0.1 * k, 0.0, 0.0))
        r.progress_watch.update(t, 0.1 * k, 0.0, True)
        t += DT
    r.phase = Phase.FOLLOW
    r.pursuit.active = ActiveGoal(GoalSource.LOCAL, np.array([4.0, 0.0, 0.0]))
    r.follower.follow(Route([(4.0, 0.0)]))
    r.look_ahead.check = lambda *a, **k: Verdict(Corridor.CLEAR)  # the gap ahead looks free
    wedged = Pose2D(2.0, 0.0, 0.0)
    while t < WINDOW_S + 2.0 and r.recoveries == 0:
        r.on_odometry(wedged)
        r.tick(t, DT)
        t += DT
    assert r.recoveries == 1 and r.last_recovery_s is not None
    assert r.stalls >= 2  # it had been looping between stalls and back-offs
    assert r.pursuit.active is None and r.phase is Phase.BACKOUT
    wps = r.follower.remaining_waypoints
    assert wps and wps[-1][0] <= 1.05 and all(abs(y) < 1e-9 for _, y in wps)  # back along the way in
    r.on_odometry(wedged)
    r.tick(t, DT)
    assert r.follower.mode is Mode.BACKWARD
