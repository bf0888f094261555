"""Fixtures: a real 2-robot fleet on the in-memory bus with a dashboard endpoint, app clients, an ops/
recorder, and a bare view with hand-made server replies."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.harness import LocalFleet
from services.dashboard.settings import DashboardSettings
from shared.bus.base import Sample
from shared.bus.memory import InMemoryBus
from shared.messages import StateMsg

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
ROBOTS = ["r1", "r2"]
WARM_UP_S = 10.0
BARE_FLEET = "t"
BARE_TIMEOUT_S = 0.05


@pytest.fixture(scope="module")
def fleet() -> Iterator[LocalFleet]:
    """A 2-robot thesis-multi fleet (sim, robots, server, evaluator) at sim time 0."""
    f = LocalFleet(robots=len(ROBOTS))
    yield f
    f.close()


@pytest.fixture(scope="module")
def view(fleet: LocalFleet) -> Iterator[FleetView]:
    """The dashboard's view of ``fleet``, which then runs WARM_UP_S sim seconds."""
    v = FleetView(fleet.bus, fleet.fleet)
    fleet.step_for(WARM_UP_S)
    yield v
    v.close()


def make_client(view: FleetView, token: str | None = TOKEN) -> TestClient:
    """Return a TestClient (use it as a context manager) for an app over ``view``."""
    settings = DashboardSettings(fleet=view.keys.fleet, token=token)
    return TestClient(create_app(settings, view))


@pytest.fixture(scope="module")
def client(view: FleetView) -> Iterator[TestClient]:
    """A client of the dashboard over the live fleet, writes enabled with TOKEN."""
    with make_client(view) as c:
        yield c


@pytest.fixture
def ops_log(fleet: LocalFleet) -> Iterator[list[Sample]]:
    """Record every ops/ message published on the fleet while the test runs."""
    seen: list[Sample] = []
    handle = fleet.bus.subscribe(f"octofleet/{fleet.fleet}/ops/**", seen.append)
    yield seen
    handle.undeclare()


def send(client: TestClient, method: str, url: str, body: object = None, headers: dict | None = None):
    """Send a request with an optional JSON body."""
    kwargs: dict = {"headers": headers or {}}
    if body is not None:
        kwargs["json"] = body
    return client.request(method.upper(), url, **kwargs)


def bare_view(reply: bytes | None = None) -> tuple[FleetView, InMemoryBus]:
    """A view on a bus with one robot's state and, when ``reply`` is given, a fake map2d queryable."""
    bus = InMemoryBus(name="dash")
    view = FleetView(bus, BARE_FLEET, query_timeout_s=BARE_TIMEOUT_S)
    if reply is not None:
        bus.queryable(f"octofleet/{BARE_FLEET}/server/map2d", lambda k, p: reply)
    state = StateMsg("r1", 0.0, (0, 0, 0), (0, 0, 0), 0.0, "idle", None, 0)
    bus.put(f"octofleet/{BARE_FLEET}/robot/r1/state", state.encode())
    return view, bus
