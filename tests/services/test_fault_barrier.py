"""The fault barrier: a fault in a service's logic is logged with its traceback, counted, and recovered
from, so the service goes on (a robot stops, drops its goal and selects again)."""

from __future__ import annotations

import logging

from services.common import FaultBarrier
from shared.geometry import Aabb, Pose2D
from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
from shared.strategies.oens import Oens


def _boom() -> None:
    raise AttributeError("'NoneType' object has no attribute 'goal'")


def test_a_fault_is_counted_logged_once_in_full_and_recovered(caplog):
    barrier, recovered = FaultBarrier("robot-r1"), []
    with caplog.at_level(logging.ERROR, logger="octofleet"):
        assert barrier.run("tick", _boom, recover=lambda: recovered.append(1)) is False
        assert barrier.run("tick", _boom, recover=lambda: recovered.append(1)) is False
    assert barrier.faults == 2 and barrier.by_kind == {"tick: AttributeError": 2}
    assert recovered == [1, 1]
    full = [r for r in caplog.records if r.exc_info]
    assert len(full) == 1 and "fault in tick" in full[0].getMessage()  # the traceback once, then one line
    assert "again (2 so far)" in caplog.records[-1].getMessage()


def test_a_clean_run_counts_nothing():
    barrier = FaultBarrier("server")
    assert barrier.run("cycle", lambda: None) is True
    assert barrier.faults == 0 and barrier.by_kind == {}


def test_recover_stops_the_robot_and_selects_a_goal_again():
    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    r.on_odometry(Pose2D())
    r.phase = Phase.BACKOUT
    r.follower.set_path([(-1.0, 0.0)], reverse=True)
    r.recover()
    assert r.phase is Phase.SELECT and r.pursuit.active is None
    assert r.follower.done  # nothing left to drive
    r.tick(0.0, 0.05)  # and the loop goes on from there
