"""The robots router (/api/robots, /api/robots/{name}) against the real services: poses and goals in the
root frame, unknown robots and routes, open reads and invalid input."""

from __future__ import annotations

import math
from collections.abc import Iterator

import pytest

from shared.messages import ManualGoalMsg

from .conftest import ROBOTS, make_client

GOAL_OFFSET_M = (1.5, 0.5)  # the injected goal, from r2's pose: far enough not to be reached at once
GOAL_Z_M = 0.25
GOAL_WAIT_SIM_S = 5.0
STEP_SIM_S = 0.25
ROUND_TRIP_M = 1e-6
POSE_TOLERANCE_M = 0.1


def _step_until(fleet, predicate, sim_s: float):
    """Step ``fleet`` until ``predicate()`` is truthy (returned); fail after ``sim_s`` sim seconds."""
    end = fleet.sim_s + sim_s
    while fleet.sim_s < end:
        fleet.step_for(STEP_SIM_S)
        value = predicate()
        if value:
            return value
    pytest.fail(f"not true after {sim_s} sim s: {predicate.__doc__}")


@pytest.fixture
def r2_goal(client, fleet) -> Iterator[tuple[float, float, float]]:
    """Give r2 a manual goal (root frame) through the bus, as the dashboard would; cleared afterwards."""
    pose = client.get("/api/robots/r2").json()["pose"]
    goal = (pose["x"] + GOAL_OFFSET_M[0], pose["y"] + GOAL_OFFSET_M[1], GOAL_Z_M)
    key = f"octofleet/{fleet.fleet}/ops/goal/r2"
    fleet.bus.put(key, ManualGoalMsg("r2", goal).encode())

    def r2_follows_it():
        """r2's own state reports the manual goal"""
        r2 = client.get("/api/robots/r2").json()
        return r2["state"] == "manual" and r2["goal"] is not None

    _step_until(fleet, r2_follows_it, GOAL_WAIT_SIM_S)
    yield goal
    fleet.bus.put(key, ManualGoalMsg("r2", None).encode())
    fleet.step_for(STEP_SIM_S)


def test_robots_list_has_name_pose_goal_state_and_measures(client):
    r = client.get("/api/robots")
    assert r.status_code == 200
    robots = r.json()
    assert [r["name"] for r in robots] == ROBOTS
    for r in robots:
        assert set(r) >= {"name", "pose", "goal", "state", "measures"}
        assert set(r["pose"]) == {"x", "y", "yaw"}
        assert set(r["measures"]) == {"path_length_m", "lateral_stress", "tangential_stress", "collisions",
                                      "collisions_robot", "collisions_world"}
        assert r["state"] in ("server", "local", "manual", "idle", "done")
        assert r["alive"] is True and "trail" not in r


def test_robots_list_trail_is_capped(client):
    robots = client.get("/api/robots?trail=3").json()
    assert all(1 <= len(r["trail"]) <= 3 for r in robots)


def test_robot_pose_is_in_the_root_frame(client, fleet):
    r = client.get("/api/robots/r2?trail=5")
    assert r.status_code == 200
    r2 = r.json()
    with fleet.lock:
        truth = fleet.ep.server.core.robots["r2"].pose_root
    assert r2["name"] == "r2"
    assert math.hypot(r2["pose"]["x"] - truth.x, r2["pose"]["y"] - truth.y) < POSE_TOLERANCE_M
    assert 1 <= len(r2["trail"]) <= 5


def test_robot_goal_is_in_the_root_frame(client, fleet, r2_goal):
    r2 = client.get("/api/robots/r2").json()
    own = fleet.ep.robots[1].system.goal
    with fleet.lock:
        g = fleet.ep.server.core.robots["r2"].T_root_robot.transform_point(float(own[0]), float(own[1]))
    assert r2["goal"] is not None and r2["manual"] is True
    assert math.hypot(r2["goal"]["x"] - g[0], r2["goal"]["y"] - g[1]) < ROUND_TRIP_M
    assert math.hypot(r2["goal"]["x"] - r2_goal[0], r2["goal"]["y"] - r2_goal[1]) < ROUND_TRIP_M


def test_unknown_robot_is_404(client, ops_log):
    r = client.get("/api/robots/r9")
    assert r.status_code == 404
    assert r.json() == {"detail": "robot 'r9' is not in the fleet", "status": 404}
    assert ops_log == []


@pytest.mark.parametrize("url", ["/api/robot", "/api/robots/r1/pose", "/api/robots/r1/goal/x"])
def test_unknown_route_is_404_with_a_clear_message(client, url):
    r = client.get(url)
    assert r.status_code == 404
    assert r.json()["detail"] == f"no such route: GET {url}"


def test_get_on_a_write_only_route_is_405(client):
    r = client.get("/api/robots/r1/goal")
    assert r.status_code == 405
    assert r.json()["detail"] == "method GET is not allowed on /api/robots/r1/goal"


@pytest.mark.parametrize("url", ["/api/robots", "/api/robots/r1"])
def test_reads_need_no_token(view, url):
    with make_client(view, token=None) as c:
        assert c.get(url).status_code == 200


@pytest.mark.parametrize(
    ("url", "status"),
    [
        ("/api/robots?trail=-1", 422),
        ("/api/robots?trail=abc", 422),
        ("/api/robots/r1?trail=99999", 422),
        ("/api/robots?limit=1", 400),
        ("/api/robots/r1?verbose=1", 400),
        ("/api/robots/R1", 400),
        ("/api/robots/r1%2Fx", 404),
        ("/api/robots/-r1", 400),
        ("/api/robots/" + "r" * 40, 400),
    ],
)
def test_invalid_read_input_is_rejected(client, url, status):
    r = client.get(url)
    assert r.status_code == status, r.text
    assert r.json()["detail"]
