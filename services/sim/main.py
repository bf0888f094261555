"""The sim process: PyBullet physics and sensors behind SimService, paced against wall time at ``rtf``.

It is the fleet's hub (``octofleet up`` has every other process connect to it). Optionally it holds the
clock at zero until the expected robots and services are alive, so that no sim time is lost to start-up."""

from __future__ import annotations

import json
import logging
import threading
import time
from dataclasses import dataclass

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from services.process import StopFlag
from services.sim.service import SimService
from services.sim.settings import SimServiceSettings
from services.worlds import load_world
from shared.bus.base import Bus
from shared.bus.keys import Keys
from sim.pybullet_sim import PyBulletSim, SimSettings

log = logging.getLogger("octofleet.sim")

MAX_LAG_S = 0.25  # wall seconds behind schedule after which pacing gives up catching up


@dataclass(frozen=True)
class SimProcessConfig:
    """What the sim process runs: its settings, its bus, and what to wait for before the clock starts."""

    settings: SimServiceSettings
    bus: ZenohBusSettings
    wait_robots: int = 0
    wait_services: tuple[str, ...] = ()
    wait_timeout_s: float = 120.0


class LockedSimService(SimService):
    """SimService whose join handler (run on a Zenoh thread) never overlaps a physics step."""

    def __init__(self, *args, **kwargs) -> None:
        self.lock = threading.RLock()
        super().__init__(*args, **kwargs)

    def _on_join(self, key: str, payload: bytes) -> bytes | None:
        with self.lock:
            reply = super()._on_join(key, payload)
        if reply is not None:
            log.info("join: %s", {n: i for n, i in self.slots.items()})
        return reply


class Pacer:
    """Holds sim time to ``rtf`` sim seconds per wall second (0: as fast as possible)."""

    def __init__(self, rtf: float, stop: StopFlag) -> None:
        self.rtf = rtf
        self.stop = stop
        self.measured_rtf = 0.0
        self._base: tuple[float, float] | None = None
        self._window: tuple[float, float] = (time.monotonic(), 0.0)

    def after_step(self, sim_s: float) -> None:
        """Sleep until wall time catches up with ``sim_s``."""
        wall = time.monotonic()
        self._measure(wall, sim_s)
        if self.rtf <= 0:
            return
        if self._base is None:
            self._base = (wall, sim_s)
        ahead_s = (sim_s - self._base[1]) / self.rtf - (wall - self._base[0])
        if ahead_s > 0:
            self.stop.wait(ahead_s)
        elif ahead_s < -MAX_LAG_S:
            self._base = (wall, sim_s)

    def _measure(self, wall: float, sim_s: float) -> None:
        w0, s0 = self._window
        if wall - w0 >= 2.0:
            self.measured_rtf = (sim_s - s0) / (wall - w0)
            self._window = (wall, sim_s)


def main(config: SimProcessConfig) -> int:
    """Run the simulation until SIGTERM/SIGINT; return the exit code."""
    stop = StopFlag().install()
    s = config.settings
    world = load_world(s.world)
    backend = PyBulletSim(world, SimSettings(), seed=s.seed)
    try:
        with ZenohBus(config.bus) as bus:
            svc = LockedSimService(s, bus, backend, world)
            pacer = Pacer(s.rtf, stop)
            status = bus.queryable(Keys(s.fleet).sim_status, lambda k, p: _status(svc, pacer))
            try:
                log.info("sim %s: world %s, rtf %s, listening on %s", s.fleet, world.name, s.rtf,
                         ", ".join(config.bus.listen))
                if _wait_for_fleet(bus, config, stop):
                    _run(svc, pacer, stop)
            finally:
                status.undeclare()
                svc.close()
    finally:
        backend.close()
    return 0


def _run(svc: LockedSimService, pacer: Pacer, stop: StopFlag) -> None:
    """Step physics until stopped."""
    next_log_s = 0.0
    while not stop.stopped:
        with svc.lock:
            svc.step()
        pacer.after_step(svc.time_s)
        if svc.time_s >= next_log_s:
            next_log_s = svc.time_s + 30.0
            log.info("sim t=%.1f s, rtf %.2f, robots %s", svc.time_s, pacer.measured_rtf, sorted(svc.slots))


def _wait_for_fleet(bus: Bus, config: SimProcessConfig, stop: StopFlag) -> bool:
    """Hold the clock until the expected robots and services are alive; return False if stopped."""
    if config.wait_robots <= 0 and not config.wait_services:
        return True
    keys = Keys(config.settings.fleet)
    alive: set[str] = set()
    lock = threading.Lock()

    def on_change(key: str, is_alive: bool) -> None:
        with lock:
            (alive.add if is_alive else alive.discard)(key)

    handle = bus.subscribe_liveliness(keys.alive_all, on_change)
    try:
        return _wait_loop(config, keys, alive, lock, stop)
    finally:
        handle.undeclare()


def _wait_loop(config: SimProcessConfig, keys: Keys, alive: set[str], lock: threading.Lock,
               stop: StopFlag) -> bool:
    """Poll the alive set until it is complete, the wait times out, or a stop comes."""
    services = {getattr(keys, f"alive_{name}") for name in config.wait_services}
    deadline = time.monotonic() + config.wait_timeout_s
    while not stop.wait(0.05):
        with lock:
            robots = sum(1 for k in alive if k.startswith(keys.alive_robot("*")[:-1]))
            missing = services - alive
        if robots >= config.wait_robots and not missing:
            log.info("fleet ready: %d robot(s) and %s alive; the clock starts", robots,
                     sorted(config.wait_services))
            return True
        if time.monotonic() > deadline:
            log.warning("waited %.0f s: %d robot(s), missing %s; starting anyway", config.wait_timeout_s,
                        robots, sorted(missing))
            return True
    return False


def _status(svc: LockedSimService, pacer: Pacer) -> bytes:
    """Return the sim's status as JSON: time, pacing, robots and their start slots."""
    body = {
        "sim_s": svc.time_s,
        "rtf_target": pacer.rtf,
        "rtf_measured": round(pacer.measured_rtf, 3),
        "robots": dict(sorted(svc.slots.items())),
        "rejected": svc.shell.rejects.snapshot(),
        "joins_refused": svc.joins_refused,
        "initial_poses": svc.settings.initial_poses,
    }
    return json.dumps(body).encode()
