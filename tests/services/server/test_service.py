"""build_server_core: the server's logic from its settings, its coordinator warmed before any robot waits."""

from __future__ import annotations

from services.server import service
from services.server.settings import ServerSettings


def test_the_server_core_warms_its_coordinator(monkeypatch):
    warmed = []
    made = service.make_coordinator

    def make(name, overrides=None):
        coordinator = made(name, overrides)
        coordinator.warm_up = lambda: warmed.append(coordinator.name)
        return coordinator

    monkeypatch.setattr(service, "make_coordinator", make)
    for name in ("routing", "voronoi"):
        core = service.build_server_core(ServerSettings(coordinator=name, input_workers=0))
        assert core.coordinator.name == name
    assert warmed == ["routing", "voronoi"]
