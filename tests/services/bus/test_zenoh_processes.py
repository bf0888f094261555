"""A real second process on the Zenoh bus: pub, queryable, liveliness, and what SIGKILL looks like."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.bus.base import Sample
from tests.shared.bus.conftest import WAIT_S, wait_until

pytestmark = pytest.mark.timeout(90)

REPO_ROOT = Path(__file__).resolve().parents[3]

CHILD = textwrap.dedent(
    """
    import sys, time
    from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
    bus = ZenohBus(ZenohBusSettings(connect=[sys.argv[1]], lease_s=float(sys.argv[2])))
    bus.declare_liveliness("test/alive/child")
    bus.queryable("test/child/status", lambda key, payload: b"ok:" + payload)
    print("READY", flush=True)
    n = 0
    while True:
        bus.put("test/child/data", str(n).encode())
        n += 1
        time.sleep(0.02)
    """
)


def _shm_entries() -> set[str]:
    """Names in /dev/shm (empty if there is none)."""
    try:
        return set(os.listdir("/dev/shm"))
    except FileNotFoundError:
        return set()


def _spawn_child(endpoint: str, lease_s: float = 10.0) -> subprocess.Popen:
    """Start the child bus process and wait for it to say READY."""
    env = {**os.environ, "PYTHONPATH": str(REPO_ROOT)}
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, endpoint, str(lease_s)],
        cwd=REPO_ROOT,
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    line = child.stdout.readline()
    assert line.strip() == "READY", f"child failed to start: {line!r}"
    return child


def test_second_process_pub_get_liveliness_and_sigkill():
    shm_before = _shm_entries()
    endpoint = fleet_endpoint(free_tcp_port())
    events: list[tuple[str, bool]] = []
    data: list[Sample] = []
    lock = threading.Lock()

    def on_alive(key: str, alive: bool) -> None:
        with lock:
            events.append((key, alive))

    with ZenohBus(ZenohBusSettings(listen=[endpoint], lease_s=10.0)) as bus:
        bus.subscribe("test/child/data", data.append)
        bus.subscribe_liveliness("test/alive/**", on_alive)
        child = _spawn_child(endpoint)
        try:
            assert wait_until(lambda: ("test/alive/child", True) in events, WAIT_S)
            assert wait_until(lambda: len(data) >= 3, WAIT_S)
            assert bus.get("test/child/status", b"q", timeout_s=WAIT_S) == [
                Sample("test/child/status", b"ok:q")
            ]
            killed_at = time.monotonic()
            child.send_signal(signal.SIGKILL)
            assert wait_until(lambda: ("test/alive/child", False) in events, 3.0)
            vanish_s = time.monotonic() - killed_at
        finally:
            child.kill()
            child.wait(timeout=WAIT_S)
        assert bus.get("test/child/status", timeout_s=0.5) == []
    assert vanish_s < 3.0
    assert _shm_entries() - shm_before == set()


def test_frozen_process_vanishes_after_its_lease():
    endpoint = fleet_endpoint(free_tcp_port())
    events: list[tuple[str, bool]] = []
    with ZenohBus(ZenohBusSettings(listen=[endpoint])) as bus:
        bus.subscribe_liveliness("test/alive/**", lambda key, alive: events.append((key, alive)))
        child = _spawn_child(endpoint, lease_s=1.0)
        try:
            assert wait_until(lambda: ("test/alive/child", True) in events, WAIT_S)
            stopped_at = time.monotonic()
            child.send_signal(signal.SIGSTOP)
            assert not wait_until(lambda: ("test/alive/child", False) in events, 0.5)
            assert wait_until(lambda: ("test/alive/child", False) in events, 5.0)
            vanish_s = time.monotonic() - stopped_at
        finally:
            child.kill()
            child.wait(timeout=WAIT_S)
    assert 0.5 <= vanish_s < 5.0
