"""Bus latency benchmark: put → callback between two sessions, and round trips to another process.

Run ``python -m services.bench.bus_bench`` for the figures on this machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import textwrap
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.bus.base import Bus, Sample
from shared.bus.memory import InMemoryNetwork

_REPO_ROOT = Path(__file__).resolve().parents[2]
_ECHO_CHILD = textwrap.dedent(
    """
    import sys, threading
    from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
    bus = ZenohBus(ZenohBusSettings(connect=[sys.argv[1]]))
    bus.subscribe("bench/ping", lambda s: bus.put("bench/pong", s.payload))
    bus.declare_liveliness("bench/alive/echo")
    print("READY", flush=True)
    sys.stdin.read()
    bus.close()
    """
)


@dataclass(frozen=True)
class LatencyStats:
    """Latency percentiles in milliseconds over ``n`` messages of ``payload_bytes``."""

    n: int
    payload_bytes: int
    p50_ms: float
    p99_ms: float
    max_ms: float

    def __str__(self) -> str:
        return (
            f"n={self.n} payload={self.payload_bytes} B: p50={self.p50_ms:.3f} ms "
            f"p99={self.p99_ms:.3f} ms max={self.max_ms:.3f} ms"
        )


def _stats(samples_s: list[float], payload_bytes: int) -> LatencyStats:
    """Summarise latencies given in seconds."""
    ms = np.asarray(samples_s) * 1000.0
    p50, p99 = np.percentile(ms, [50, 99])
    return LatencyStats(len(ms), payload_bytes, float(p50), float(p99), float(ms.max()))


class _Waiter:
    """Counts arrivals on a key and lets the sender wait for the next one."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.count = 0
        self.arrived_at = 0.0

    def __call__(self, sample: Sample) -> None:
        now = time.perf_counter()
        with self.cond:
            self.count += 1
            self.arrived_at = now
            self.cond.notify_all()

    def wait_beyond(self, count: int, timeout_s: float) -> bool:
        """Wait until more than ``count`` arrivals happened."""
        with self.cond:
            return self.cond.wait_for(lambda: self.count > count, timeout_s)


def _ping_until_heard(bus: Bus, key: str, payload: bytes, waiter: _Waiter, timeout_s: float) -> None:
    """Put repeatedly until the subscriber hears one (the declaration has propagated)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        seen = waiter.count
        bus.put(key, payload)
        if waiter.wait_beyond(seen, 0.05):
            return
    raise TimeoutError(f"no delivery on {key} within {timeout_s} s")


def _measure(bus: Bus, key: str, payload: bytes, waiter: _Waiter, n: int, timeout_s: float) -> list[float]:
    """Send ``n`` messages one at a time; return each put → callback latency in seconds."""
    out: list[float] = []
    for _ in range(n):
        seen = waiter.count
        sent_at = time.perf_counter()
        bus.put(key, payload)
        if not waiter.wait_beyond(seen, timeout_s):
            raise TimeoutError(f"message lost on {key}")
        out.append(waiter.arrived_at - sent_at)
    return out


def bench_latency(
    bus_a: Bus, bus_b: Bus, n: int = 500, payload_bytes: int = 1024, key: str = "bench/latency"
) -> LatencyStats:
    """Put from ``bus_a``, receive on ``bus_b`` (same process); return put → callback latency."""
    payload = os.urandom(payload_bytes)
    waiter = _Waiter()
    handle = bus_b.subscribe(key, waiter)
    try:
        _ping_until_heard(bus_a, key, payload, waiter, timeout_s=5.0)
        return _stats(_measure(bus_a, key, payload, waiter, n, timeout_s=2.0), payload_bytes)
    finally:
        handle.undeclare()


def bench_round_trip_processes(n: int = 500, payload_bytes: int = 1024) -> LatencyStats:
    """Round trip ping → echo process → pong over Zenoh on loopback; one-way latency is below this."""
    endpoint = fleet_endpoint(free_tcp_port())
    payload = os.urandom(payload_bytes)
    with ZenohBus(ZenohBusSettings(listen=[endpoint])) as bus:
        child = subprocess.Popen(
            [sys.executable, "-c", _ECHO_CHILD, endpoint],
            cwd=_REPO_ROOT,
            env={**os.environ, "PYTHONPATH": str(_REPO_ROOT)},
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            if child.stdout.readline().strip() != "READY":
                raise RuntimeError("echo process failed to start")
            waiter = _Waiter()
            bus.subscribe("bench/pong", waiter)
            _ping_until_heard(bus, "bench/ping", payload, waiter, timeout_s=5.0)
            return _stats(_measure(bus, "bench/ping", payload, waiter, n, timeout_s=2.0), payload_bytes)
        finally:
            child.communicate(timeout=5.0)


def _zenoh_pair() -> tuple[ZenohBus, ZenohBus]:
    """Two sessions in this process, the second connected to the first over loopback."""
    endpoint = fleet_endpoint(free_tcp_port())
    a = ZenohBus(ZenohBusSettings(listen=[endpoint]))
    return a, ZenohBus(ZenohBusSettings(connect=[endpoint]))


def main(argv: list[str] | None = None) -> None:
    """Print latency figures for the memory bus, two Zenoh sessions and two processes."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("-n", type=int, default=500)
    parser.add_argument("--payload-bytes", type=int, nargs="+", default=[64, 1024, 64 * 1024, 240 * 1024])
    args = parser.parse_args(argv)
    net = InMemoryNetwork()
    mem_a, mem_b = net.endpoint("a"), net.endpoint("b")
    z_a, z_b = _zenoh_pair()
    try:
        for size in args.payload_bytes:
            print(f"memory            {bench_latency(mem_a, mem_b, args.n, size)}")
            print(f"zenoh 2 sessions  {bench_latency(z_a, z_b, args.n, size)}")
            print(f"zenoh 2 processes round trip {bench_round_trip_processes(args.n, size)}")
    finally:
        z_b.close()
        z_a.close()


if __name__ == "__main__":
    main()
