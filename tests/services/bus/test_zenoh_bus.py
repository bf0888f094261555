"""ZenohBus settings, config and latency figures."""

from __future__ import annotations

import json

import pytest

from services.bench.bus_bench import bench_latency, bench_round_trip_processes
from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.bus.memory import InMemoryNetwork
from tests.shared.bus.conftest import open_zenoh_pair

pytestmark = pytest.mark.timeout(120)


def test_settings_map_to_zenoh_config():
    settings = ZenohBusSettings(connect=["tcp/127.0.0.1:7000"], lease_s=2.5)
    conf = settings.to_zenoh_config()
    assert json.loads(conf.get_json("mode")) == "peer"
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    assert json.loads(conf.get_json("listen/endpoints")) == ["tcp/127.0.0.1:0"]
    assert json.loads(conf.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7000"]
    assert json.loads(conf.get_json("transport/link/tx/lease")) == 2500
    assert json.loads(conf.get_json("transport/shared_memory/enabled")) is False


def test_settings_from_config_and_validation():
    s = ZenohBusSettings.from_config({"connect": "tcp/127.0.0.1:7000", "lease_s": 3})
    assert s.connect == ("tcp/127.0.0.1:7000",)
    assert s.listen == ("tcp/127.0.0.1:0",)
    with pytest.raises(ValueError, match="unknown"):
        ZenohBusSettings.from_config({"lease": 3})
    for bad in ({"mode": "router2"}, {"lease_s": 0.0}, {"lease_s": True}, {"connect": ["7000"]}):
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
