"""The server process: ServerCore behind ServerService, stepped on the sim clock."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from services.process import SimClock, StopFlag, run_on_clock, step_locked
from services.server.service import ServerService, build_server_core, strategy_server_parts
from services.server.settings import ServerSettings
from shared.strategies.base import STRATEGIES

log = logging.getLogger("octofleet.server")


@dataclass(frozen=True)
class ServerProcessConfig:
    """What the server process runs: its settings (area already resolved) and its bus."""

    settings: ServerSettings
    bus: ZenohBusSettings


# Queryables answer from Zenoh threads: status() must never overlap a step.
LockedServerService = step_locked(ServerService, "status")


def server_parts(s: ServerSettings) -> tuple:
    """Return what the server takes from the robots' strategy (none without ``s.strategy``)."""
    if s.strategy is None:
        return ()
    return strategy_server_parts(STRATEGIES.settings(s.strategy, s.strategy_settings))


def main(config: ServerProcessConfig) -> int:
    """Coordinate the fleet until SIGTERM/SIGINT; return the exit code."""
    stop = StopFlag().install()
    s = config.settings
    with ZenohBus(config.bus) as bus:
        clock = SimClock(bus, s.fleet)
        svc = LockedServerService(s, bus, build_server_core(s, *server_parts(s)))
        log.info("server %s: coordinator %s, area %s..%s", s.fleet, s.coordinator, s.area_min, s.area_max)
        try:
            run_on_clock(clock, stop, svc.step)
        finally:
            svc.close()
            clock.close()
    return 0
