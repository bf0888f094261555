"""RobotSystem with the server's way to its goal (ActiveGoal.hint): held up on it by another robot, the robot
plans on its own map from then on, as the robot it waits on predicts it."""

from __future__ import annotations

import numpy as np

from shared.geometry import Aabb, Pose2D
from shared.robot.phase import Phase
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.base import ExplorationStrategy
from tests.shared.robot.map_builders import free_box

ROOM = Aabb((-1.0, -1.5, 0.0), (4.0, 1.5, 0.5))
AT = Pose2D(0.5, 0.0, 0.0)
GOAL = (3.0, 0.0, 0.3)
WAY = np.array([(AT.x, AT.y), GOAL[:2]])
DT_S = 0.05


class OneGoal(ExplorationStrategy):
    """Offers one goal ahead."""

    name = "one-goal"

    def candidates(self, ctx):
        return np.array([GOAL])


def _following_the_way(other_xy: tuple[float, float] | None) -> RobotSystem:
    """Return a robot that took the server's goal GOAL with its way over known floor, with another robot
    standing at ``other_xy`` (None: none), after 10 s of it."""
    s = RobotSystem(RobotConfig("r1", Pose2D(), ROOM, scan_at_start=False), OneGoal())
    free_box(s.map, -1.0, 4.0, -1.0, 1.0)
    t, pose = 10.0, AT
    s.fusion.on_odometry(pose)
    s.phase = Phase.SELECT
    for k in range(int(10.0 / DT_S)):
        if k % int(1.0 / DT_S) == 0:  # the server's goals message, once a second
            s.on_goals(t, {"r1": GOAL}, [], False, None, {"r1": WAY})
        if other_xy is not None:
            s.neighbours.report("r2", Pose2D(), Pose2D(*other_xy, np.pi), t)
        v, w = s.tick(t, DT_S)
        c, sn = np.cos(pose.yaw), np.sin(pose.yaw)
        pose = Pose2D(pose.x + v * DT_S * c, pose.y + v * DT_S * sn, pose.yaw + w * DT_S)
        s.fusion.on_odometry(pose)  # it moves as commanded (unicycle)
        t += DT_S
    return s


def test_held_up_on_the_server_s_way_by_a_robot_it_plans_on_its_own_map():
    # Beside the goal: the way passes it by more than the planner's disc, less than the look-ahead's bubble
    # (thesis-multi, 2 robots, seed 4, session 26: the robot waited 34 s on one making way beside its goal).
    s = _following_the_way((2.9, 0.5))
    assert s.waiting_on == "r2" and s.hints_left == 1
    assert s.pursuit.active is not None and s.pursuit.active.hint is None


def test_with_no_robot_in_the_way_it_keeps_the_server_s_way():
    s = _following_the_way(None)
    assert s.hints_left == 0 and s.pursuit.active is not None and s.pursuit.active.hint is not None
    assert s.pose.x > GOAL[0] - 0.2  # it drove along the way to the goal
