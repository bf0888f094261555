"""The live router: the page and its assets are served from the package, and /ws pushes snapshots."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator

import pytest

from services.dashboard.fleet_view import FleetView
from shared.bus.memory import InMemoryNetwork
from shared.messages import MetricsMsg, StateMsg

from .conftest import make_client

P = "octofleet/t"
R1_START = (-1.0, -4.0, math.pi / 2)
SNAPSHOTS = 3
ASSETS = ("/static/app.js", "/static/style.css")


@pytest.fixture
def net() -> Iterator[tuple[FleetView, object]]:
    """An in-memory network with the dashboard's view on one endpoint and a 'fleet' endpoint."""
    network = InMemoryNetwork()
    view = FleetView(network.endpoint("dash"), "t", trail_len=5, query_timeout_s=0.05)
    yield view, network.endpoint("fleet")
    view.close()


def test_websocket_pushes_snapshots(net):
    view, bus = net
    state = StateMsg("r1", 1.0, R1_START, (0.5, 0.0, 0.0), 0.2, "server", None, 0)
    bus.put(f"{P}/robot/r1/state", state.encode())
    with make_client(view) as client, client.websocket_connect("/ws") as ws:
        snaps = [ws.receive_json() for _ in range(SNAPSHOTS)]
    assert all(s["type"] == "snapshot" for s in snaps)
    assert snaps[-1]["robots"][0]["name"] == "r1" and snaps[-1]["robots"][0]["trail"] == [[0.5, 0.0]]
    assert set(snaps[-1]) >= {"sim_s", "root", "boundary", "history", "alive", "explored_percent"}


def test_the_snapshot_says_when_the_fleet_was_done(net):
    view, bus = net
    with make_client(view) as client, client.websocket_connect("/ws") as ws:
        first = ws.receive_json()
        body = {"explored_percent": 97.5, "sim_s": 230.0, "fleet_done": True, "done_at_s": 200.0}
        bus.put(f"{P}/evaluator/metrics", MetricsMsg(230.0, json.dumps(body)).encode())
        done = [ws.receive_json() for _ in range(SNAPSHOTS)][-1]
    assert first["fleet_done"] is None and first["done_at_s"] is None  # no metrics yet
    assert done["fleet_done"] is True and done["done_at_s"] == 200.0 and done["sim_s"] == 230.0
    # The page's header shows it: a badge that app.js fills from these two fields.
    with make_client(view) as client:
        assert '<span id="done" class="badge done" hidden>' in client.get("/").text
        script = client.get("/static/app.js").text
    assert "s.fleet_done" in script and "s.done_at_s" in script and '$("done")' in script


def test_websocket_clients_are_dropped_on_disconnect(net):
    view, _ = net
    with make_client(view) as client:
        with client.websocket_connect("/ws") as ws:
            ws.receive_json()
            ws.receive_json()  # the second comes from the pusher, so the socket is registered
            assert len(client.app.state.pusher.clients) == 1
        assert client.app.state.pusher.clients == set()


def test_page_and_its_assets_are_served_locally(net):
    view, _ = net
    with make_client(view) as client:
        page = client.get("/")
        assert page.status_code == 200 and '<canvas id="map"' in page.text
        assert page.headers["cache-control"] == "no-store"
        for asset in ASSETS:
            r = client.get(asset)
            assert r.status_code == 200
            assert "http://" not in r.text and "https://" not in r.text
    assert "http" not in page.text.replace('href="/docs"', "")


@pytest.mark.parametrize("url", ["/static/nope.js", "/index.html", "/static/../app.py"])
def test_missing_page_files_are_404(net, url):
    view, _ = net
    with make_client(view) as client:
        assert client.get(url).status_code == 404


def test_page_needs_no_token(net):
    view, _ = net
    with make_client(view, token=None) as client:
        assert client.get("/").status_code == 200 and client.get(ASSETS[0]).status_code == 200
