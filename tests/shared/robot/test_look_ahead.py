"""The look-ahead in both directions, on a RobotSystem with no simulator: another robot behind a robot
that backs up stops it, as one ahead stops it driving forward."""

from __future__ import annotations

from shared.geometry import Aabb, Pose2D
from shared.robot.robot_system import Phase, RobotConfig, RobotSystem
from shared.strategies.oens import Oens

DT = 0.05


def backing_robot(other_xy: tuple[float, float] | None) -> list[float]:
    """Return the speeds of a robot at the origin backing toward (-1, 0), with a neighbour at ``other_xy``."""
    r = RobotSystem(RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5))), Oens())
    r.on_odometry(Pose2D())
    r.phase = Phase.BACKOUT
    r.follower.set_path([(-1.0, 0.0)], reverse=True)
    speeds = []
    for k in range(40):
        if other_xy is not None:
            r.on_neighbour("r2", Pose2D(), Pose2D(*other_xy), k * DT)
        speeds.append(r.tick(k * DT, DT)[0])
    return speeds


def test_backing_up_goes_on_when_nothing_is_behind():
    assert min(backing_robot(None)) < -0.05


def test_a_robot_behind_stops_the_backing_robot():
    speeds = backing_robot((-0.6, 0.0))
    assert speeds[-1] == 0.0
    assert min(speeds) > -0.05  # at most a tick or two of motion before the look-ahead sees it


def test_a_robot_ahead_does_not_stop_backing():
    assert min(backing_robot((0.6, 0.0))) < -0.05
