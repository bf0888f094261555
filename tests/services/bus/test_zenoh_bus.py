"""ZenohBus settings, config and latency figures."""

from __future__ import annotations

import json
import socket
import threading
import time

import pytest
import zenoh

from services.bench.bus_bench import bench_latency, bench_round_trip_processes
from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.bus.memory import InMemoryNetwork
from tests.shared.bus.conftest import open_zenoh_pair

pytestmark = pytest.mark.timeout(120)
# Longer than zenoh's 10 s open timeout per attempt: the silent first connection must fail that way.
SILENT_HANDSHAKE_S = 12.0


def test_settings_map_to_zenoh_config():
    settings = ZenohBusSettings(connect=["tcp/127.0.0.1:7000"], lease_s=2.5)
    conf = settings.to_zenoh_config()
    assert json.loads(conf.get_json("mode")) == "peer"
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:0"]
    assert json.loads(conf.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7000"]
    assert json.loads(conf.get_json("transport/link/tx/lease")) == 2500
    assert json.loads(conf.get_json("transport/shared_memory/enabled")) is False


def test_a_client_keeps_trying_its_router_while_it_opens():
    client = ZenohBusSettings(mode="client", listen=(), connect=["tcp/127.0.0.1:7000"],
                              connect_timeout_s=12.5)
    conf = client.to_zenoh_config()
    assert json.loads(conf.get_json("connect/timeout_ms")) == 12500
    assert json.loads(conf.get_json("connect/retry"))["period_init_ms"] > 0
    peer = ZenohBusSettings(connect=["tcp/127.0.0.1:7000"]).to_zenoh_config()  # zenoh's own: retry, no wait
    assert json.loads(peer.get_json("connect/timeout_ms")) != 12500


def test_a_client_opens_once_its_router_comes_up_late():
    """The hub starts 1.5 s after the client began to open: the client waits for it instead of failing."""
    endpoint = fleet_endpoint(free_tcp_port())
    hubs: list[ZenohBus] = []
    late = threading.Timer(1.5, lambda: hubs.append(ZenohBus(ZenohBusSettings(listen=[endpoint]))))
    late.start()
    try:
        t0 = time.monotonic()
        with ZenohBus(ZenohBusSettings(mode="client", listen=(), connect=[endpoint], connect_timeout_s=30.0)):
            assert time.monotonic() - t0 >= 1.0  # it did wait for the hub
    finally:
        late.join(10.0)
        for hub in hubs:
            hub.close()


def test_a_client_outlasts_a_handshake_that_never_answers():
    """The first connection is accepted and then never answered (a handshake lost on a lossy link), so that
    attempt times out after zenoh's 10 s; the client tries again and opens on the hub that answers."""
    port = free_tcp_port()
    silent = socket.create_server(("127.0.0.1", port))
    held: list[socket.socket] = []
    hubs: list[ZenohBus] = []

    def swap() -> None:
        held.append(silent.accept()[0])
        time.sleep(SILENT_HANDSHAKE_S)
        silent.close()
        hubs.append(ZenohBus(ZenohBusSettings(listen=[fleet_endpoint(port)])))

    swapper = threading.Thread(target=swap, daemon=True)
    swapper.start()
    try:
        with ZenohBus(ZenohBusSettings(mode="client", listen=(), connect=[fleet_endpoint(port)],
                                       connect_timeout_s=40.0)) as bus:
            assert not bus.closed and held
    finally:
        swapper.join(30.0)
        for s in held:
            s.close()
        for hub in hubs:
            hub.close()


def test_a_client_with_no_timeout_fails_at_once_without_its_router():
    endpoint = fleet_endpoint(free_tcp_port())
    with pytest.raises(zenoh.ZError):
        ZenohBus(ZenohBusSettings(mode="client", listen=(), connect=[endpoint], connect_timeout_s=0.0))


def test_settings_from_config_and_validation():
    s = ZenohBusSettings.from_config({"connect": "tcp/127.0.0.1:7000", "lease_s": 3})
    assert s.connect == ("tcp/127.0.0.1:7000",)
    assert s.listen == ("tcp/127.0.0.1:0",)
    with pytest.raises(ValueError, match="unknown"):
        ZenohBusSettings.from_config({"lease": 3})
    bad_settings = ({"mode": "router2"}, {"lease_s": 0.0}, {"lease_s": True}, {"connect": ["7000"]},
                    {"connect_timeout_s": -1.0}, {"connect_timeout_s": True},
                    {"connect_timeout_s": float("nan")})
    for bad in bad_settings:
        with pytest.raises(ValueError):
            ZenohBusSettings.from_config(bad)


def test_from_config_opens_and_closes():
    port = free_tcp_port()
    with ZenohBus.from_config({"listen": [fleet_endpoint(port)]}) as bus:
        assert len(bus.session_id) > 0
        assert not bus.closed
    assert bus.closed


def test_bench_latency_runs_on_both_buses():
    net = InMemoryNetwork()
    mem = bench_latency(net.endpoint("a"), net.endpoint("b"), n=50, payload_bytes=256)
    assert mem.n == 50 and mem.p99_ms < 5.0
    a, b = open_zenoh_pair()
    try:
        z = bench_latency(a, b, n=100, payload_bytes=1024)
    finally:
        b.close()
        a.close()
    assert z.p50_ms <= z.p99_ms < 20.0


def test_round_trip_between_processes_within_floor():
    stats = bench_round_trip_processes(n=200, payload_bytes=1024)
    assert stats.p99_ms <= 20.0
