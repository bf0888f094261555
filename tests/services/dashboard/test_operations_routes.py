"""The operations router (goal and boundary writes) against the real services: what reaches the server,
unknown robots and routes, 401 without the right token, 403 with writes disabled, invalid input."""

from __future__ import annotations

import numpy as np
import pytest

from shared.messages import BoundaryMsg, ManualGoalMsg

from .conftest import AUTH, TOKEN, make_client, send

GOAL = {"x": 0.5, "y": -1.0}
BOX = {"min": [-1.0, -3.0, 0.0], "max": [6.0, 3.0, 0.5]}
WRITES = [
    ("post", "/api/robots/r2/goal", GOAL),
    ("delete", "/api/robots/r2/goal", None),
    ("post", "/api/boundary", BOX),
]
MISSING = "missing token: send 'Authorization: Bearer <token>'"
SERVER_SIM_S = 1.5
GARBAGE_SEED, GARBAGE_BODIES, GARBAGE_MAX_BYTES = 7, 60, 40
JSON = {**AUTH, "Content-Type": "application/json"}


# --- happy paths -------------------------------------------------------------------------------------


def test_post_goal_reaches_the_server_as_a_manual_goal(client, fleet, ops_log):
    r = client.post("/api/robots/r2/goal", json={"x": 0.5, "y": -1.5}, headers=AUTH)
    assert r.status_code == 200
    assert r.json() == {"robot": "r2", "goal": {"x": 0.5, "y": -1.5, "z": 0.25}, "published": True}
    assert ManualGoalMsg.decode(ops_log[-1].payload) == ManualGoalMsg("r2", (0.5, -1.5, 0.25))
    fleet.step_for(SERVER_SIM_S)
    with fleet.lock:
        assert fleet.ep.server.core.manual_root["r2"].tolist() == [0.5, -1.5, 0.25]
        assert "r2" in fleet.ep.server.last_goals.manual
    assert client.get("/api/robots/r2").json()["manual"] is True


def test_delete_goal_clears_the_manual_goal(client, fleet, ops_log):
    client.post("/api/robots/r1/goal", json={"x": 1.0, "y": 0.0, "z": 0.1}, headers=AUTH)
    fleet.step_for(0.5)
    assert "r1" in fleet.ep.server.core.manual_root
    r = client.delete("/api/robots/r1/goal", headers=AUTH)
    assert r.status_code == 200 and r.json() == {"robot": "r1", "goal": None, "published": True}
    assert ManualGoalMsg.decode(ops_log[-1].payload) == ManualGoalMsg("r1", None)
    fleet.step_for(0.5)
    assert "r1" not in fleet.ep.server.core.manual_root


def test_post_boundary_changes_the_boundary_status_reports(client, fleet, ops_log):
    box = {"min": [-1.0, -3.5, 0.0], "max": [6.0, 2.5, 0.5]}
    r = client.post("/api/boundary", json=box, headers=AUTH)
    assert r.status_code == 200 and r.json() == {**box, "published": True}
    assert BoundaryMsg.decode(ops_log[-1].payload) == BoundaryMsg((-1.0, -3.5, 0.0), (6.0, 2.5, 0.5))
    fleet.step_for(SERVER_SIM_S)
    status = client.get("/api/status").json()
    assert status["boundary"] == box
    assert status["boundary_published"]["corners"][0] == pytest.approx([-1.0, -3.5])


# --- not found ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["post", "delete"])
def test_unknown_robot_is_404(client, ops_log, method):
    body = {"x": 1.0, "y": 1.0} if method == "post" else None
    r = send(client, method, "/api/robots/r9/goal", body, AUTH)
    assert r.status_code == 404
    assert r.json()["detail"] == "robot 'r9' is not in the fleet"
    assert ops_log == []


@pytest.mark.parametrize(
    ("method", "url"),
    [("post", "/api/boundaries"), ("post", "/api/robots/r1/goals"), ("delete", "/api/boundary/x")],
)
def test_unknown_route_is_404_with_a_clear_message(client, ops_log, method, url):
    r = send(client, method, url, None, AUTH)
    assert r.status_code == 404
    assert r.json()["detail"] == f"no such route: {method.upper()} {url}"
    assert ops_log == []


@pytest.mark.parametrize(("method", "url"), [("put", "/api/boundary"), ("put", "/api/robots/r1/goal")])
def test_wrong_method_is_405_with_a_clear_message(client, method, url):
    r = send(client, method, url, {}, AUTH)
    assert r.status_code == 405
    assert r.json()["detail"] == f"method {method.upper()} is not allowed on {url}"


# --- unauthorised and forbidden ----------------------------------------------------------------------


@pytest.mark.parametrize(("method", "url", "body"), WRITES)
@pytest.mark.parametrize(
    ("headers", "detail"),
    [
        ({}, MISSING),
        ({"Authorization": "Bearer wrong"}, "invalid token"),
        ({"Authorization": f"Bearer {TOKEN}x"}, "invalid token"),
        ({"Authorization": f"Basic {TOKEN}"}, MISSING),
        ({"Authorization": TOKEN}, MISSING),
    ],
)
def test_write_without_the_right_token_is_401(client, ops_log, method, url, body, headers, detail):
    r = send(client, method, url, body, headers)
    assert r.status_code == 401
    assert r.json()["detail"] == detail
    assert r.headers["www-authenticate"] == "Bearer"
    assert ops_log == []


@pytest.mark.parametrize("token", [None, ""])
@pytest.mark.parametrize(("method", "url", "body"), WRITES)
def test_writes_are_refused_without_octofleet_token(view, ops_log, token, method, url, body):
    with make_client(view, token=token) as c:
        for headers in ({}, AUTH, {"Authorization": "Bearer "}):
            r = send(c, method, url, body, headers)
            assert r.status_code == 403
            assert "OCTOFLEET_TOKEN" in r.json()["detail"]
    assert ops_log == []


@pytest.mark.parametrize(
    ("url", "raw"),
    [
        ("/api/robots/r9/goal", b'{"x": "no"}'),
        ("/api/robots/Bad.Name/goal", b'{"x": 0, "y": 0}'),
        ("/api/boundary?now=1", b'{"min": [0, 0, 0], "max": [200, 1, 1]}'),
    ],
)
def test_the_token_is_checked_before_the_robot_the_query_and_the_body(client, ops_log, url, raw):
    r = client.post(url, content=raw, headers={"Content-Type": "application/json"})
    assert r.status_code == 401 and r.json()["detail"] == MISSING
    assert ops_log == []


# --- invalid input -----------------------------------------------------------------------------------

GOAL_422 = [
    {},
    {"x": 1.0},
    {"y": 1.0},
    {"x": 1.0, "y": 2.0, "w": 3.0},
    {"x": "1.0", "y": 2.0},
    {"x": True, "y": 2.0},
    {"x": None, "y": 2.0},
    {"x": [1.0], "y": 2.0},
    {"x": 1e6, "y": 0.0},
    {"x": 0.0, "y": 0.0, "z": -2000.0},
    [1.0, 2.0],
    "goal",
]
BOUNDARY_422 = [
    {},
    {"min": [0.0, 0.0, 0.0]},
    {"min": [0.0, 0.0], "max": [1.0, 1.0, 1.0]},
    {"min": [0.0, 0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0]},
    {"min": [0.0, 0.0, "0"], "max": [1.0, 1.0, 1.0]},
    {"min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0], "frame_pose": [0, 0, 0]},
    {"min": {"x": 0}, "max": [1.0, 1.0, 1.0]},
    {"lo": [0.0, 0.0, 0.0], "hi": [1.0, 1.0, 1.0]},
]
RAW_NON_FINITE = [
    ("/api/robots/r2/goal", b'{"x": NaN, "y": 0}'),
    ("/api/robots/r2/goal", b'{"x": 0, "y": Infinity}'),
    ("/api/robots/r2/goal", b'{"x": 0, "y": 1, "z": -Infinity}'),
    ("/api/robots/r2/goal", b'{"x": 1e999, "y": 0}'),
    ("/api/boundary", b'{"min": [NaN, 0, 0], "max": [1, 1, 1]}'),
    ("/api/boundary", b'{"min": [0, 0, 0], "max": [1, Infinity, 1]}'),
]


@pytest.mark.parametrize("body", GOAL_422)
def test_invalid_goal_body_is_422(client, ops_log, body):
    r = client.post("/api/robots/r2/goal", json=body, headers=AUTH)
    assert r.status_code == 422
    assert r.json()["detail"].startswith("invalid request: ")
    assert r.json()["errors"]
    assert ops_log == []


@pytest.mark.parametrize("body", BOUNDARY_422)
def test_invalid_boundary_body_is_422(client, ops_log, body):
    r = client.post("/api/boundary", json=body, headers=AUTH)
    assert r.status_code == 422 and r.json()["detail"].startswith("invalid request: ")
    assert ops_log == []


@pytest.mark.parametrize(("url", "raw"), RAW_NON_FINITE)
def test_nan_and_inf_are_422(client, ops_log, url, raw):
    r = client.post(url, content=raw, headers=JSON)
    assert r.status_code == 422
    assert "finite" in r.json()["detail"]
    assert ops_log == []


@pytest.mark.parametrize(
    ("body", "detail"),
    [
        (
            {"min": [0.0, 0.0, 0.0], "max": [3.0, -1.0, 0.5]},
            "boundary: max must exceed min on every axis (y: -1.0 <= 0.0)",
        ),
        (
            {"min": [0.0, 0.0, 0.5], "max": [3.0, 1.0, 0.5]},
            "boundary: max must exceed min on every axis (z: 0.5 <= 0.5)",
        ),
        (
            {"min": [-60.0, 0.0, 0.0], "max": [60.0, 1.0, 0.5]},
            "boundary: each side at most 100 m (x: 120)",
        ),
    ],
)
def test_empty_or_oversized_boundary_is_400(client, ops_log, body, detail):
    r = client.post("/api/boundary", json=body, headers=AUTH)
    assert r.status_code == 400 and r.json()["detail"] == detail
    assert ops_log == []


@pytest.mark.parametrize("url", ["/api/robots/r2/goal", "/api/boundary"])
@pytest.mark.parametrize("raw", [b"", b"{", b"not json", b'{"x": 1,}', b"\xff\xfe"])
def test_body_that_is_not_json_is_400(client, ops_log, url, raw):
    r = client.post(url, content=raw, headers=JSON)
    assert r.status_code in (400, 422)
    if raw:
        assert r.status_code == 400 and r.json()["detail"].startswith("request body is not valid JSON")
    assert ops_log == []


def test_invalid_robot_name_on_writes_is_400(client, ops_log):
    for method in ("post", "delete"):
        body = {"x": 0.0, "y": 0.0} if method == "post" else None
        r = send(client, method, "/api/robots/Bad.Name/goal", body, AUTH)
        assert r.status_code == 400 and "invalid robot name" in r.json()["detail"]
    assert client.post("/api/boundary?now=1", json=BOX, headers=AUTH).status_code == 400
    assert ops_log == []


def test_garbage_never_causes_a_500(client):
    rng = np.random.default_rng(GARBAGE_SEED)
    for _ in range(GARBAGE_BODIES):
        raw = bytes(rng.integers(0, 256, int(rng.integers(0, GARBAGE_MAX_BYTES)), dtype=np.uint8))
        for url in ("/api/robots/r2/goal", "/api/boundary"):
            r = client.post(url, content=raw, headers=JSON)
            assert r.status_code in (400, 422), (raw, r.text)
