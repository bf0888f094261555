"""Fixtures: a pair of bus endpoints, in memory or over real Zenoh sessions on loopback."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import pytest

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.bus.base import Bus
from shared.bus.memory import InMemoryNetwork

WAIT_S = 5.0
_sync_ids = itertools.count()


def wait_until(predicate: Callable[[], bool], timeout_s: float = WAIT_S, poll_s: float = 0.005) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; return its last value."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(poll_s)
    return bool(predicate())


@dataclass
class BusPair:
    """Two endpoints on one network and the barrier that makes earlier declarations take effect."""

    kind: str
    a: Bus
    b: Bus

    def settle(self) -> None:
        """Barrier: every declaration made so far on either side is known to the other."""
        for declarer, observer in ((self.a, self.b), (self.b, self.a)):
            key = f"test/sync/{next(_sync_ids)}"
            seen = threading.Event()
            sub = observer.subscribe_liveliness(key, lambda _k, alive, ev=seen: alive and ev.set())
            token = declarer.declare_liveliness(key)
            assert seen.wait(WAIT_S), "bus endpoints did not connect"
            token.undeclare()
            sub.undeclare()


def open_zenoh_pair() -> tuple[ZenohBus, ZenohBus]:
    """Open two Zenoh sessions in this process, b connected to a over loopback."""
    endpoint = fleet_endpoint(free_tcp_port())
    a = ZenohBus(ZenohBusSettings(listen=[endpoint]))
    try:
        b = ZenohBus(ZenohBusSettings(connect=[endpoint]))
    except Exception:
        a.close()
        raise
    return a, b


@pytest.fixture(params=["memory", "zenoh"])
def pair(request) -> Iterator[BusPair]:
    """The same behavioural suite runs over both implementations."""
    if request.param == "memory":
        net = InMemoryNetwork()
        a, b = net.endpoint("a"), net.endpoint("b")
    else:
        a, b = open_zenoh_pair()
    p = BusPair(request.param, a, b)
    try:
        p.settle()
        yield p
    finally:
        a.close()
        b.close()
