"""The robot service takes the server's goals message off the bus: its goal, the yaw to face there, and the
way over floor the fleet has seen (GoalsMsg's optional fields); a message for other robots only leaves it
without a server goal."""

from __future__ import annotations

import numpy as np
import pytest

from services.robot.service import RobotService
from services.robot.settings import RobotSettings
from shared.bus.keys import Keys
from shared.bus.memory import InMemoryNetwork
from shared.geometry import Aabb, Pose2D
from shared.messages import GoalsMsg
from shared.robot.robot_system import RobotConfig, RobotSystem
from shared.strategies.tour import Tour

FLEET = "t"
GOAL = (2.0, 1.0, 0.3)
WAY = np.array([[0.0, 0.0], [1.0, 1.0], [1.8, 1.0]], dtype=np.float32)


def _service() -> tuple[RobotService, object]:
    net = InMemoryNetwork()
    cfg = RobotConfig("r1", Pose2D(), Aabb((-3.0, -3.0, 0.0), (3.0, 3.0, 0.5)))
    svc = RobotService(RobotSettings(fleet=FLEET, name="r1"), net.endpoint("r1"), RobotSystem(cfg, Tour()))
    return svc, net.endpoint("server")


def test_a_goal_with_its_yaw_and_way_reaches_the_robot_s_client():
    svc, bus = _service()
    msg = GoalsMsg(1, 1.0, {"r1": GOAL, "r2": None}, goal_yaw_rad={"r1": 0.5}, goal_route={"r1": WAY})
    bus.put(Keys(FLEET).server_goals, msg.encode())
    svc.step(1.0)
    client = svc.system.client
    assert client.server_goal == pytest.approx(GOAL)
    assert client.server_goal_yaw_rad == pytest.approx(0.5)
    assert np.allclose(client.server_goal_route, WAY)
    assert not client.server_goal_route_narrow


def test_a_way_marked_narrow_reaches_the_robot_s_client_marked():
    svc, bus = _service()
    msg = GoalsMsg(1, 1.0, {"r1": GOAL}, goal_route={"r1": WAY}, goal_route_narrow=("r1",))
    bus.put(Keys(FLEET).server_goals, msg.encode())
    svc.step(1.0)
    assert svc.system.client.server_goal_route_narrow


def test_a_goal_without_the_optional_fields_has_no_yaw_nor_way():
    svc, bus = _service()
    bus.put(Keys(FLEET).server_goals, GoalsMsg(1, 1.0, {"r1": GOAL}).encode())
    svc.step(1.0)
    assert svc.system.client.server_goal is not None
    assert svc.system.client.server_goal_yaw_rad is None and svc.system.client.server_goal_route is None


def test_goals_for_other_robots_only_leave_it_without_a_server_goal():
    svc, bus = _service()
    bus.put(Keys(FLEET).server_goals, GoalsMsg(1, 1.0, {"r2": GOAL}, goal_route={"r2": WAY}).encode())
    svc.step(1.0)
    assert svc.system.client.server_goal is None and svc.system.client.server_goal_route is None
