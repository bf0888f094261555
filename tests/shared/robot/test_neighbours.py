"""The neighbour table: reports kept in this robot's frame, since when they wait on it, and liveness."""

from __future__ import annotations

import math

import pytest

from shared.geometry import Pose2D
from shared.robot.neighbours import NeighbourTable

TIMEOUT_S = 2.0


def test_a_report_is_kept_in_this_robots_frame():
    table = NeighbourTable("r1", Pose2D(1.0, 0.0, math.pi / 2), TIMEOUT_S)
    table.report("r2", Pose2D(1.0, 2.0, 0.0), Pose2D(0.5, 0.0, 0.0), 0.0, (1.0, 0.0, 0.3))
    n = table.get("r2")
    # r2's start is 2 m ahead of r1's (r1 faces +y in the fleet frame): 0.5 m along its +x is r1's -y.
    assert n.xy == pytest.approx((2.0, -0.5))
    assert n.yaw == pytest.approx(-math.pi / 2)
    assert n.goal_xy == pytest.approx((2.0, -1.0))


def test_its_own_report_is_ignored():
    table = NeighbourTable("r1", Pose2D(), TIMEOUT_S)
    table.report("r1", Pose2D(), Pose2D(), 0.0)
    assert table.get("r1") is None


def test_the_wait_on_this_robot_keeps_its_start_until_it_stops():
    table = NeighbourTable("r1", Pose2D(), TIMEOUT_S)
    table.report("r2", Pose2D(), Pose2D(), 1.0, waiting_on="r1")
    table.report("r2", Pose2D(), Pose2D(), 2.0, waiting_on="r1")
    assert table.get("r2").waiting_since_s == 1.0
    table.report("r2", Pose2D(), Pose2D(), 3.0, waiting_on="r3")
    assert table.get("r2").waiting_since_s is None


def test_live_robots_are_those_heard_within_the_timeout_by_name():
    table = NeighbourTable("r1", Pose2D(), TIMEOUT_S)
    table.report("r3", Pose2D(), Pose2D(3.0, 0.0, 0.0), 1.0)
    table.report("r2", Pose2D(), Pose2D(2.0, 0.0, 0.0), 0.0)
    assert [name for name, _ in table.live(2.0)] == ["r2", "r3"]
    assert table.xy(2.5) == [(3.0, 0.0)]
    assert table.is_gone(table.get("r2"), 2.5) and not table.is_gone(table.get("r3"), 2.5)
    assert table.is_gone(None, 0.0)
    table.forget("r3")
    assert table.live(2.0) == [("r2", table.get("r2"))]
