"""Every REST route of issue 7: happy path, not found, forbidden (no token, wrong token) and invalid input,
against a FleetView on an in-memory bus fed by the real services."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from PIL import Image

from services.dashboard.fleet_view import FleetView
from shared.bus.base import Sample
from shared.bus.memory import InMemoryBus
from shared.messages import BoundaryMsg, ManualGoalMsg, StateMsg

from .conftest import AUTH, TOKEN, make_client

WRITES = [
    ("post", "/api/robots/r2/goal", {"x": 0.5, "y": -1.0}),
    ("delete", "/api/robots/r2/goal", None),
    ("post", "/api/boundary", {"min": [-1.0, -3.0, 0.0], "max": [6.0, 3.0, 0.5]}),
]
READS = [
    "/api/status",
    "/api/robots",
    "/api/robots/r1",
    "/api/map.png",
    "/api/map.bt",
    "/api/metrics",
]


def _send(client, method: str, url: str, body, headers=None):
    """Send a write with an optional JSON body."""
    kwargs = {"headers": headers or {}}
    if body is not None:
        kwargs["json"] = body
    return client.request(method.upper(), url, **kwargs)


@pytest.fixture
def ops_log(fleet):
    """Record every ops/ message published on the fleet while the test runs."""
    seen: list[Sample] = []
    handle = fleet.bus.subscribe(f"octofleet/{fleet.fleet}/ops/**", seen.append)
    yield seen
    handle.undeclare()


# --- happy paths -------------------------------------------------------------------------------------


def test_status_reports_fleet_server_timings_and_rejects(client):
    body = client.get("/api/status").json()
    assert body["fleet"] == "episode"
    assert body["server_reachable"] is True
    assert body["alive"]["server"] is True and body["alive"]["robots"] == ["r1", "r2"]
    assert body["root"] == "r1" and body["robots"] == ["r1", "r2"]
    assert body["cycle_timing"]["cycles"] > 0
    assert set(body["rejected"]) == {"server", "evaluator", "dashboard"}
    assert set(body["boundary"]) == {"min", "max"}


def test_robots_list_has_name_pose_goal_state_and_measures(client):
    robots = client.get("/api/robots").json()
    assert [r["name"] for r in robots] == ["r1", "r2"]
    for r in robots:
        assert set(r) >= {"name", "pose", "goal", "state", "measures"}
        assert set(r["pose"]) == {"x", "y", "yaw"}
        assert set(r["measures"]) == {"path_length_m", "lateral_stress", "tangential_stress", "collisions"}
        assert r["state"] in ("server", "local", "manual", "idle", "done")


def test_robot_pose_is_in_the_root_frame(client, fleet):
    r2 = client.get("/api/robots/r2?trail=5").json()
    with fleet.lock:
        truth = fleet.ep.server.core.robots["r2"].pose_root
    assert math.hypot(r2["pose"]["x"] - truth.x, r2["pose"]["y"] - truth.y) < 0.1
    assert 1 <= len(r2["trail"]) <= 5


def test_robot_goal_is_in_the_root_frame(client, fleet):
    fleet.step_for(3.0)
    r2 = client.get("/api/robots/r2").json()
    own = fleet.ep.robots[1].system.goal
    if own is None:
        pytest.skip("r2 has no goal at this moment")
    with fleet.lock:
        g = fleet.ep.server.core.robots["r2"].T_root_robot.transform_point(float(own[0]), float(own[1]))
    assert math.hypot(r2["goal"]["x"] - g[0], r2["goal"]["y"] - g[1]) < 1e-6


def test_map_png_is_the_occupancy_picture(client):
    r = client.get("/api/map.png?scale=2")
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    nx, ny = (int(v) for v in r.headers["x-map-cells"].split(","))
    img = Image.open(io.BytesIO(r.content))
    assert img.size == (2 * nx, 2 * ny)
    colours = {c for _, c in img.getcolors(maxcolors=16)}
    assert len(colours) == 3  # unknown, free and occupied cells are all there after 10 s
    assert float(r.headers["x-map-resolution"]) == pytest.approx(0.05)


def test_map_bt_is_an_octomap_file(client):
    r = client.get("/api/map.bt")
    assert r.status_code == 200
    assert r.headers["content-type"] == "application/octet-stream"
    assert r.content.startswith(b"# Octomap OcTree binary file")


def test_metrics_have_fleet_measures_and_explored_against_time(client):
    body = client.get("/api/metrics").json()
    assert body["metrics"]["explored_percent"] > 0
    assert "per_robot" in body["metrics"]
    times = [t for t, _ in body["explored_vs_time"]]
    assert len(times) >= 5 and times == sorted(times)
    later = client.get(f"/api/metrics?since_s={times[-2]}").json()["explored_vs_time"]
    assert len(later) == 2


def test_post_goal_reaches_the_server_as_a_manual_goal(client, fleet, ops_log):
    r = client.post("/api/robots/r2/goal", json={"x": 0.5, "y": -1.5}, headers=AUTH)
    assert r.status_code == 200
    assert r.json() == {"robot": "r2", "goal": {"x": 0.5, "y": -1.5, "z": 0.25}, "published": True}
    assert ManualGoalMsg.decode(ops_log[-1].payload) == ManualGoalMsg("r2", (0.5, -1.5, 0.25))
    fleet.step_for(1.5)
    with fleet.lock:
        assert fleet.ep.server.core.manual_root["r2"].tolist() == [0.5, -1.5, 0.25]
        assert "r2" in fleet.ep.server.last_goals.manual
    assert client.get("/api/robots/r2").json()["manual"] is True


def test_delete_goal_clears_the_manual_goal(client, fleet):
    client.post("/api/robots/r1/goal", json={"x": 1.0, "y": 0.0, "z": 0.1}, headers=AUTH)
    fleet.step_for(0.5)
    assert "r1" in fleet.ep.server.core.manual_root
    r = client.delete("/api/robots/r1/goal", headers=AUTH)
    assert r.status_code == 200 and r.json()["goal"] is None
    fleet.step_for(0.5)
    assert "r1" not in fleet.ep.server.core.manual_root


def test_post_boundary_changes_the_boundary_status_reports(client, fleet, ops_log):
    box = {"min": [-1.0, -3.5, 0.0], "max": [6.0, 2.5, 0.5]}
    r = client.post("/api/boundary", json=box, headers=AUTH)
    assert r.status_code == 200 and r.json() == {**box, "published": True}
    assert BoundaryMsg.decode(ops_log[-1].payload) == BoundaryMsg((-1.0, -3.5, 0.0), (6.0, 2.5, 0.5))
    fleet.step_for(1.5)
    status = client.get("/api/status").json()
    assert status["boundary"] == box
    assert status["boundary_published"]["corners"][0] == pytest.approx([-1.0, -3.5])


def test_openapi_docs_list_every_route(client):
    assert client.get("/docs").status_code == 200
    paths = client.get("/openapi.json").json()["paths"]
    expected = {"/api/status", "/api/robots", "/api/robots/{name}", "/api/map.png", "/api/map.bt"}
    assert set(paths) >= expected | {"/api/metrics", "/api/robots/{name}/goal", "/api/boundary"}
    assert set(paths["/api/robots/{name}/goal"]) == {"post", "delete"}


# --- not found ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("method", "url"),
    [
        ("get", "/api/robots/r9"),
        ("post", "/api/robots/r9/goal"),
        ("delete", "/api/robots/r9/goal"),
    ],
)
def test_unknown_robot_is_404(client, ops_log, method, url):
    body = {"x": 1.0, "y": 1.0} if method == "post" else None
    r = _send(client, method, url, body, AUTH)
    assert r.status_code == 404
    assert r.json()["detail"] == "robot 'r9' is not in the fleet"
    assert ops_log == []


@pytest.mark.parametrize(
    ("method", "url"),
    [
        ("get", "/api/status/now"),
        ("get", "/api/robot"),
        ("get", "/api/map.jpg"),
        ("get", "/api/metrics/fleet"),
        ("post", "/api/boundaries"),
        ("post", "/api/robots/r1/goals"),
    ],
)
def test_unknown_route_is_404_with_a_clear_message(client, method, url):
    r = _send(client, method, url, None, AUTH)
    assert r.status_code == 404
    assert r.json()["detail"] == f"no such route: {method.upper()} {url}"


def test_wrong_method_is_405_with_a_clear_message(client):
    r = client.put("/api/boundary", json={})
    assert r.status_code == 405
    assert r.json()["detail"] == "method PUT is not allowed on /api/boundary"


def _bare_view(reply: bytes | None = None) -> tuple[FleetView, InMemoryBus]:
    """A view on a bus with one robot's state and, when ``reply`` is given, a fake map2d queryable."""
    bus = InMemoryBus(name="dash")
    view = FleetView(bus, "t", query_timeout_s=0.05)
    if reply is not None:
        bus.queryable("octofleet/t/server/map2d", lambda k, p: reply)
    state = StateMsg("r1", 0.0, (0, 0, 0), (0, 0, 0), 0.0, "idle", None, 0)
    bus.put("octofleet/t/robot/r1/state", state.encode())
    return view, bus


def test_empty_map_is_404():
    import msgpack

    empty = msgpack.packb({"v": 1, "origin": [0.0, 0.0], "res": 0.05, "shape": [0, 0], "cells": b""})
    view, bus = _bare_view(empty)
    with make_client(view) as c:
        r = c.get("/api/map.png")
    assert r.status_code == 404 and r.json()["detail"] == "the merged map is empty"
    bus.close()


@pytest.mark.parametrize("url", ["/api/map.png", "/api/map.bt"])
def test_map_without_a_server_is_503(url):
    view, bus = _bare_view()
    with make_client(view) as c:
        r = c.get(url)
        status = c.get("/api/status").json()
    assert r.status_code == 503 and "did not answer" in r.json()["detail"]
    assert status["server_reachable"] is False and status["robots"] == ["r1"]
    bus.close()


def test_malformed_map_reply_is_counted_and_503():
    view, bus = _bare_view(b"\x93not a map")
    with make_client(view) as c:
        assert c.get("/api/map.png").status_code == 503
        assert c.get("/api/status").json()["rejected"]["dashboard"]
    bus.close()


# --- forbidden ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(("method", "url", "body"), WRITES)
@pytest.mark.parametrize(
    ("headers", "detail"),
    [
        ({}, "missing token: send 'Authorization: Bearer <token>'"),
        ({"Authorization": "Bearer wrong"}, "invalid token"),
        ({"Authorization": f"Bearer {TOKEN}x"}, "invalid token"),
        ({"Authorization": f"Basic {TOKEN}"}, "missing token: send 'Authorization: Bearer <token>'"),
    ],
)
def test_write_without_the_right_token_is_401(client, ops_log, method, url, body, headers, detail):
    r = _send(client, method, url, body, headers)
    assert r.status_code == 401
    assert r.json()["detail"] == detail
    assert r.headers["www-authenticate"] == "Bearer"
    assert ops_log == []


@pytest.mark.parametrize("token", [None, ""])
@pytest.mark.parametrize(("method", "url", "body"), WRITES)
def test_writes_are_refused_without_octofleet_token(view, ops_log, token, method, url, body):
    with make_client(view, token=token) as c:
        for headers in ({}, AUTH, {"Authorization": "Bearer "}):
            r = _send(c, method, url, body, headers)
            assert r.status_code == 403
            assert "OCTOFLEET_TOKEN" in r.json()["detail"]
    assert ops_log == []


@pytest.mark.parametrize("url", READS)
def test_reads_need_no_token(view, url):
    with make_client(view, token=None) as c:
        assert c.get(url).status_code == 200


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
    r = client.post(url, content=raw, headers={**AUTH, "Content-Type": "application/json"})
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
    r = client.post(url, content=raw, headers={**AUTH, "Content-Type": "application/json"})
    assert r.status_code in (400, 422)
    if raw:
        assert r.status_code == 400 and r.json()["detail"].startswith("request body is not valid JSON")
    assert ops_log == []


@pytest.mark.parametrize(
    ("url", "status"),
    [
        ("/api/robots?trail=-1", 422),
        ("/api/robots?trail=abc", 422),
        ("/api/robots/r1?trail=99999", 422),
        ("/api/map.png?scale=0", 422),
        ("/api/map.png?scale=17", 422),
        ("/api/metrics?since_s=nan", 422),
        ("/api/metrics?since_s=-1", 422),
        ("/api/status?verbose=1", 400),
        ("/api/map.bt?format=xml", 400),
        ("/api/robots?limit=1", 400),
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


def test_invalid_robot_name_on_writes_is_400(client, ops_log):
    for method in ("post", "delete"):
        body = {"x": 0.0, "y": 0.0} if method == "post" else None
        r = _send(client, method, "/api/robots/Bad.Name/goal", body, AUTH)
        assert r.status_code == 400 and "invalid robot name" in r.json()["detail"]
    assert client.post("/api/boundary?now=1", json=WRITES[2][2], headers=AUTH).status_code == 400
    assert ops_log == []


def test_garbage_never_causes_a_500(client):
    rng = np.random.default_rng(7)
    for _ in range(60):
        raw = bytes(rng.integers(0, 256, int(rng.integers(0, 40)), dtype=np.uint8))
        for url in ("/api/robots/r2/goal", "/api/boundary"):
            r = client.post(url, content=raw, headers={**AUTH, "Content-Type": "application/json"})
            assert r.status_code in (400, 422), (raw, r.text)
