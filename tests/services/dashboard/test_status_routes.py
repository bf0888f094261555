"""The status router (/api/status, /api/metrics) against the real services: happy path, unknown routes,
open reads and invalid input."""

from __future__ import annotations

import json

import pytest

from shared.messages import MetricsMsg

from .conftest import BARE_FLEET, ROBOTS, bare_view, make_client

READS = ["/api/status", "/api/metrics"]


def test_status_reports_fleet_server_timings_and_rejects(client):
    r = client.get("/api/status")
    assert r.status_code == 200
    body = r.json()
    assert body["fleet"] == "episode"
    assert body["server_reachable"] is True
    assert body["alive"]["server"] is True and body["alive"]["robots"] == ROBOTS
    assert body["root"] == "r1" and body["robots"] == ROBOTS
    assert body["cycle_timing"]["cycles"] > 0
    assert set(body["rejected"]) == {"server", "evaluator", "dashboard"}
    assert set(body["boundary"]) == {"min", "max"}
    assert body["sim_s"] > 0 and body["server"]["root"] == "r1"


def test_status_without_a_server_says_unreachable():
    view, bus = bare_view()
    with make_client(view) as c:
        r = c.get("/api/status")
    assert r.status_code == 200
    status = r.json()
    assert status["server_reachable"] is False and status["server"] is None
    assert status["robots"] == ["r1"] and status["cycle_timing"] is None
    bus.close()


def test_status_says_whether_and_since_when_the_fleet_is_done():
    view, bus = bare_view()
    with make_client(view) as c:
        assert {k: c.get("/api/status").json()[k] for k in ("fleet_done", "done_at_s")} == {
            "fleet_done": None, "done_at_s": None}
        body = {"explored_percent": 97.5, "sim_s": 230.0, "fleet_done": True, "done_at_s": 200.0}
        bus.put(f"octofleet/{BARE_FLEET}/evaluator/metrics", MetricsMsg(230.0, json.dumps(body)).encode())
        status = c.get("/api/status").json()
    assert status["fleet_done"] is True and status["done_at_s"] == 200.0
    bus.close()


def test_metrics_have_fleet_measures_and_explored_against_time(client):
    r = client.get("/api/metrics")
    assert r.status_code == 200
    body = r.json()
    assert body["metrics"]["explored_percent"] > 0
    assert "per_robot" in body["metrics"]
    times = [t for t, _ in body["explored_vs_time"]]
    assert len(times) >= 5 and times == sorted(times)
    later = client.get(f"/api/metrics?since_s={times[-2]}").json()["explored_vs_time"]
    assert len(later) == 2


@pytest.mark.parametrize("url", ["/api/status/now", "/api/metrics/fleet", "/api/stats"])
def test_unknown_route_is_404_with_a_clear_message(client, url):
    r = client.get(url)
    assert r.status_code == 404
    assert r.json() == {"detail": f"no such route: GET {url}", "status": 404}


@pytest.mark.parametrize("url", READS)
def test_reads_need_no_token(view, url):
    with make_client(view, token=None) as c:
        assert c.get(url).status_code == 200


@pytest.mark.parametrize("url", READS)
def test_reads_ignore_a_wrong_token(client, url):
    assert client.get(url, headers={"Authorization": "Bearer wrong"}).status_code == 200


@pytest.mark.parametrize(
    ("url", "status"),
    [
        ("/api/metrics?since_s=nan", 422),
        ("/api/metrics?since_s=-1", 422),
        ("/api/metrics?since_s=abc", 422),
        ("/api/status?verbose=1", 400),
        ("/api/metrics?until_s=1", 400),
    ],
)
def test_invalid_read_input_is_rejected(client, url, status):
    r = client.get(url)
    assert r.status_code == status, r.text
    assert r.json()["detail"] and r.json()["status"] == status
