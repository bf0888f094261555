"""Fixtures: a real 2-robot fleet on the in-memory bus with a dashboard endpoint, and app clients."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.harness import LocalFleet
from services.dashboard.settings import DashboardSettings

TOKEN = "s3cret-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def fleet() -> Iterator[LocalFleet]:
    """A 2-robot thesis-multi fleet (sim, robots, server, evaluator) at sim time 0."""
    f = LocalFleet(robots=2)
    yield f
    f.close()


@pytest.fixture(scope="module")
def view(fleet: LocalFleet) -> Iterator[FleetView]:
    """The dashboard's view of ``fleet``, which then runs 10 sim seconds."""
    v = FleetView(fleet.bus, fleet.fleet)
    fleet.step_for(10.0)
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
