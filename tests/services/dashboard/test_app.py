"""The app factory: OpenAPI lists every router's routes, and unexpected errors are a bare 500."""

from __future__ import annotations

from fastapi.testclient import TestClient

from services.dashboard.app import create_app
from services.dashboard.settings import DashboardSettings

from .conftest import bare_view

READ_PATHS = {
    "/api/status",
    "/api/robots",
    "/api/robots/{name}",
    "/api/map.png",
    "/api/map.bt",
    "/api/map/voxels",
    "/api/metrics",
}
WRITE_PATHS = {"/api/robots/{name}/goal", "/api/boundary"}
INTERNAL = "internal error (logged by the dashboard)"


def test_openapi_docs_list_every_route():
    view, bus = bare_view()
    with TestClient(create_app(DashboardSettings(fleet="t"), view)) as c:
        assert c.get("/docs").status_code == 200
        paths = c.get("/openapi.json").json()["paths"]
    assert set(paths) == READ_PATHS | WRITE_PATHS
    assert set(paths["/api/robots/{name}/goal"]) == {"post", "delete"}
    assert all(op["tags"] == ["read"] for p in READ_PATHS for op in paths[p].values())
    for p in WRITE_PATHS:
        for op in paths[p].values():
            assert op["tags"] == ["write"] and {"401", "403"} <= set(op["responses"])
            assert op["security"] == [{"HTTPBearer": []}]
    bus.close()


def test_an_unexpected_error_is_500_without_internals(monkeypatch):
    view, bus = bare_view()

    def broken(trail: int = 0) -> list[dict]:
        raise RuntimeError("secret internals")

    monkeypatch.setattr(view, "robots", broken)
    with TestClient(create_app(DashboardSettings(fleet="t"), view), raise_server_exceptions=False) as c:
        r = c.get("/api/robots")
    assert r.status_code == 500 and r.json() == {"detail": INTERNAL, "status": 500}
    assert "secret" not in r.text
    bus.close()
