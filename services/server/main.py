"""The server process: ServerCore behind ServerService, stepped on the sim clock."""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass

from services.process import SimClock, StopFlag, run_on_clock
from services.server.service import ServerService, build_server_core
from services.server.settings import ServerSettings
from shared.bus.zenoh_bus import ZenohBus, ZenohBusSettings

log = logging.getLogger("octofleet.server")


@dataclass(frozen=True)
class ServerProcessConfig:
    """What the server process runs: its settings (area already resolved) and its bus."""

    settings: ServerSettings
    bus: ZenohBusSettings


class LockedServerService(ServerService):
    """ServerService whose status queries (run on a Zenoh thread) never overlap a step."""

    def __init__(self, *args, **kwargs) -> None:
        self.lock = threading.RLock()
        super().__init__(*args, **kwargs)

    def step(self, now_s: float) -> None:
        """Step under the lock."""
        with self.lock:
            super().step(now_s)

    def status(self) -> dict:
        """Return the status under the lock."""
        with self.lock:
            return super().status()


def main(config: ServerProcessConfig) -> int:
    """Coordinate the fleet until SIGTERM/SIGINT; return the exit code."""
    stop = StopFlag().install()
    s = config.settings
    with ZenohBus(config.bus) as bus:
        clock = SimClock(bus, s.fleet)
        svc = LockedServerService(s, bus, build_server_core(s))
        log.info("server %s: coordinator %s, area %s..%s", s.fleet, s.coordinator, s.area_min, s.area_max)
        try:
            run_on_clock(clock, stop, svc.step)
        finally:
            svc.close()
            clock.close()
    return 0
