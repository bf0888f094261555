"""The dashboard process: a ZenohBus session, a FleetView on it, and uvicorn serving the app."""

from __future__ import annotations

import uvicorn

from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.settings import DashboardSettings
from shared.bus.zenoh_bus import LOOPBACK_LISTEN, ZenohBus, ZenohBusSettings


def main(config: DashboardSettings) -> int:
    """Join the fleet over Zenoh and serve the dashboard until interrupted; return the exit code."""
    bus = ZenohBus(ZenohBusSettings(connect=config.connect, listen=(LOOPBACK_LISTEN,)))
    view = FleetView(bus, config.fleet, config.trail_len, config.query_timeout_s)
    try:
        app = create_app(config, view)
        server = uvicorn.Server(uvicorn.Config(app, host=config.host, port=config.port, log_level="warning"))
        server.run()
    finally:
        view.close()
        bus.close()
    return 0
