"""The dashboard process: a ZenohBus session, a FleetView on it, and uvicorn serving the app."""

from __future__ import annotations

import signal
import sys

import uvicorn

from services.bus.zenoh_bus import LOOPBACK_LISTEN, ZenohBus, ZenohBusSettings
from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.settings import DashboardSettings


def main(config: DashboardSettings) -> int:
    """Join the fleet over Zenoh and serve the dashboard until interrupted; return the exit code."""
    password = config.zenoh_password.get_secret_value() if config.zenoh_password is not None else None
    bus = ZenohBus(ZenohBusSettings(connect=config.connect, listen=(LOOPBACK_LISTEN,), user=config.zenoh_user,
                                    password=password if config.zenoh_user else None))
    view = FleetView(bus, config.fleet, config.trail_len, config.query_timeout_s)
    # uvicorn shuts down on SIGTERM and then re-raises it to the handler that was there before it; make
    # that handler a clean exit, so the finally below closes the Zenoh session and the exit code is 0.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    try:
        app = create_app(config, view)
        server = uvicorn.Server(uvicorn.Config(app, host=config.host, port=config.port, log_level="warning"))
        server.run()
    finally:
        view.close()
        bus.close()
    return 0
