"""RobotBody: one geometry for the sim, the ground truth, the planner, the robot and the server."""

from __future__ import annotations

import math
from dataclasses import fields

import pytest

from shared.body import DEFAULT_BODY, RobotBody
from shared.geometry import Aabb, Pose2D
from shared.planning.planning_module import PlanningSettings
from shared.robot.robot_system import RobotConfig
from shared.server.server_core import ServerConfig
from sim.pybullet_sim import SimSettings
from sim.truth import TruthSettings

AREA = Aabb((0.0, 0.0, 0.0), (1.0, 1.0, 0.5))


def test_a_turtlebot_sized_body_by_default():
    assert RobotBody() == DEFAULT_BODY
    assert (DEFAULT_BODY.radius_m, DEFAULT_BODY.height_m) == (0.18, 0.45)


def test_the_filter_reaches_past_the_body_by_its_margins():
    b = RobotBody()
    assert b.filter_radius_m() == 0.18 + 0.12  # exactly the same float as the sum of the two
    assert b.filter_height_m() == 0.45 + 0.1
    assert b.memory_filter_radius_m() == 0.18 + 0.35
    wide = RobotBody(radius_m=0.3, filter_radius_margin_m=0.2)
    assert wide.filter_radius_m() == pytest.approx(0.5)


@pytest.mark.parametrize("field", [f.name for f in fields(RobotBody)])
@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf])
def test_bad_geometry_is_refused(field: str, value: float):
    with pytest.raises(ValueError, match=field):
        RobotBody(**{field: value})


def test_every_config_takes_the_same_body():
    body = RobotBody()
    assert PlanningSettings().body == body
    assert RobotConfig("r1", Pose2D(), AREA).body == body
    assert ServerConfig(AREA).body == body
    assert SimSettings().body == body
    assert TruthSettings().body == body


def test_the_truth_settings_follow_a_body():
    s = TruthSettings.of_body(RobotBody(radius_m=0.3, height_m=0.5), headings=4)
    assert (s.robot_radius_m, s.robot_height_m, s.headings) == (0.3, 0.5, 4)
    assert s.body.radius_m == 0.3


def test_the_robot_and_its_planner_share_one_body():
    small = RobotBody(radius_m=0.15)
    cfg = RobotConfig("r1", Pose2D(), AREA, body=small, planning=PlanningSettings(body=small))
    assert cfg.body == cfg.planning.body
    with pytest.raises(ValueError, match="body"):
        RobotConfig("r1", Pose2D(), AREA, body=small)
