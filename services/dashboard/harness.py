"""An in-process fleet for the dashboard's tests and bench: an episode's real services on one in-memory
network, stepped by the sim clock (as fast as possible or paced to wall time), plus a dashboard endpoint
and, optionally, uvicorn serving the dashboard in a thread."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import uvicorn

from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.settings import DashboardSettings
from services.runner.episode import FLEET, Episode, EpisodeConfig, build_episode
from services.worlds import load_world
from shared.bus.base import Bus, Handle, Sample
from shared.bus.memory import InMemoryBus


class LockedBus(Bus):
    """An in-memory endpoint whose gets run the answering queryables under the fleet's step lock."""

    def __init__(self, inner: InMemoryBus, lock: threading.RLock) -> None:
        self.inner = inner
        self.lock = lock

    def put(self, key: str, payload: bytes) -> None:
        """Publish through the inner endpoint."""
        self.inner.put(key, payload)

    def subscribe(self, key_expr: str, callback: Callable[[Sample], None]) -> Handle:
        """Subscribe through the inner endpoint."""
        return self.inner.subscribe(key_expr, callback)

    def queryable(self, key_expr: str, handler: Callable[[str, bytes], bytes | None]) -> Handle:
        """Declare a queryable through the inner endpoint."""
        return self.inner.queryable(key_expr, handler)

    def get(self, key_expr: str, payload: bytes = b"", timeout_s: float = 1.0) -> list[Sample]:
        """Query while no service is stepping (the in-memory bus answers inline, on this thread)."""
        with self.lock:
            return self.inner.get(key_expr, payload, timeout_s)

    def declare_liveliness(self, key: str) -> Handle:
        """Declare a token through the inner endpoint."""
        return self.inner.declare_liveliness(key)

    def subscribe_liveliness(self, key_expr: str, callback: Callable[[str, bool], None]) -> Handle:
        """Subscribe to liveliness through the inner endpoint."""
        return self.inner.subscribe_liveliness(key_expr, callback)

    def close(self) -> None:
        """Close the inner endpoint."""
        self.inner.close()


class LocalFleet:
    """An episode (sim, robots, server, evaluator) with a dashboard bus endpoint on the same network."""

    def __init__(self, robots: int = 2, world: str = "thesis-multi", strategy: str = "oens", seed: int = 0):
        self.ep: Episode = build_episode(EpisodeConfig(load_world(world), robots, strategy, seed))
        self.lock = threading.RLock()
        network = self.ep.robots[0].shell.bus.network
        self.bus = LockedBus(network.endpoint("dashboard"), self.lock)
        self.fleet = FLEET
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.errors: list[BaseException] = []

    @property
    def sim_s(self) -> float:
        """Return the sim time."""
        return self.ep.sim.time_s

    def step(self) -> None:
        """Advance the sim one step and step every service, under the lock."""
        with self.lock:
            self.ep.sim.step()
            now = self.ep.sim.time_s
            for svc in self.ep.services():
                svc.step(now)

    def step_for(self, sim_s: float) -> None:
        """Step until ``sim_s`` more sim seconds have passed."""
        end = self.sim_s + sim_s
        while self.sim_s < end:
            self.step()

    def start(self, rtf: float = 1.0) -> None:
        """Step in a background thread, paced to ``rtf`` sim seconds per wall second."""
        self._thread = threading.Thread(target=self._run, args=(rtf,), name="fleet-steps", daemon=True)
        self._thread.start()

    def _run(self, rtf: float) -> None:
        t0, s0 = time.monotonic(), self.sim_s
        try:
            while not self._stop.is_set():
                self.step()
                ahead = (self.sim_s - s0) / rtf - (time.monotonic() - t0)
                if ahead > 0:
                    self._stop.wait(ahead)
        except BaseException as exc:  # surfaced by the tests through ``errors``
            self.errors.append(exc)

    def stop(self) -> None:
        """Stop the background stepping."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=30)

    def close(self) -> None:
        """Stop stepping and close every service and the dashboard endpoint."""
        self.stop()
        with self.lock:
            self.bus.close()
            for svc in self.ep.services():
                svc.close()
            self.ep.sim.close()
            self.ep.sim.backend.close()


class DashboardThread:
    """uvicorn serving the dashboard app in a thread, on 127.0.0.1:``port``."""

    def __init__(self, settings: DashboardSettings, view: FleetView) -> None:
        config = uvicorn.Config(
            create_app(settings, view), host=settings.host, port=settings.port, log_level="warning"
        )
        self.server = uvicorn.Server(config)
        self.url = f"http://{settings.host}:{settings.port}"
        self._thread = threading.Thread(target=self.server.run, name="dashboard", daemon=True)

    def start(self, timeout_s: float = 20.0) -> DashboardThread:
        """Start serving and wait until uvicorn is up."""
        self._thread.start()
        deadline = time.monotonic() + timeout_s
        while not self.server.started:
            if time.monotonic() > deadline or not self._thread.is_alive():
                raise RuntimeError("the dashboard did not start")
            time.sleep(0.05)
        return self

    def stop(self) -> None:
        """Ask uvicorn to exit and wait for it."""
        self.server.should_exit = True
        self._thread.join(timeout=10)
