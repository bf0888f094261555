"""``octofleet dashboard`` as its own process on a real Zenoh bus: it sees a robot and forwards a goal."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import httpx
import pytest

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from services.cli import main as cli_main
from shared.messages import ManualGoalMsg, StateMsg

WAIT_S = 30.0


def _wait(predicate, timeout_s: float = WAIT_S):
    """Return predicate()'s first truthy value, polling until ``timeout_s``; fail on timeout."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            value = predicate()
        except httpx.HTTPError:
            value = None
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"timed out after {timeout_s} s")


def test_bad_flags_exit_2(capsys):
    assert cli_main(["dashboard", "--dashboard-port", "70000"]) == 2
    assert "port" in capsys.readouterr().err


def test_the_dashboard_logs_in_with_its_user_and_password(monkeypatch, capsys):
    import services.dashboard.main as dashboard_main

    monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD", raising=False)
    monkeypatch.delenv("OCTOFLEET_ZENOH_PASSWORD_DASHBOARD", raising=False)
    assert cli_main(["dashboard", "--zenoh-user", "dashboard"]) == 2
    assert "OCTOFLEET_ZENOH_PASSWORD" in capsys.readouterr().err
    seen = []
    monkeypatch.setattr(dashboard_main, "main", lambda settings: seen.append(settings) or 0)
    monkeypatch.setenv("OCTOFLEET_ZENOH_PASSWORD", "pw-dash")
    assert cli_main(["dashboard", "--zenoh-user", "dashboard", "--connect", "tcp/router:7447"]) == 0
    settings = seen[-1]
    assert settings.zenoh_user == "dashboard" and settings.zenoh_password.get_secret_value() == "pw-dash"
    assert "pw-dash" not in repr(settings)


def test_dashboard_process_over_zenoh(tmp_path):
    hub_port, http_port = free_tcp_port(), free_tcp_port()
    hub = ZenohBus(ZenohBusSettings(listen=(fleet_endpoint(hub_port),)))
    goals: list[ManualGoalMsg] = []
    hub.subscribe("octofleet/zt/ops/goal/*", lambda s: goals.append(ManualGoalMsg.decode(s.payload)))
    cmd = [sys.executable, "-m", "services.cli", "dashboard", "--fleet", "zt"]
    cmd += ["--connect", fleet_endpoint(hub_port), "--dashboard-port", str(http_port)]
    log = (tmp_path / "dashboard.log").open("w")
    proc = subprocess.Popen(cmd, env={**os.environ, "OCTOFLEET_TOKEN": "tok"}, stdout=log, stderr=log)
    base = f"http://127.0.0.1:{http_port}"
    try:
        _wait(lambda: httpx.get(f"{base}/api/status", timeout=5).status_code == 200)
        state = StateMsg("r1", 1.0, (0.0, 0.0, 0.0), (0.5, 0.25, 0.0), 0.1, "idle", None, 0).encode()

        def robots():
            hub.put("octofleet/zt/robot/r1/state", state)
            return httpx.get(f"{base}/api/robots", timeout=5).json()

        assert _wait(robots)[0]["pose"] == {"x": 0.5, "y": 0.25, "yaw": 0.0}
        auth = {"Authorization": "Bearer tok"}
        r = httpx.post(f"{base}/api/robots/r1/goal", json={"x": 1.0, "y": 2.0}, headers=auth, timeout=5)
        assert r.status_code == 200
        assert _wait(lambda: goals)[0] == ManualGoalMsg("r1", (1.0, 2.0, 0.25))
        assert httpx.post(f"{base}/api/boundary", json={}, timeout=5).status_code == 401
        assert httpx.get(f"{base}/api/map.bt", timeout=10).status_code == 503  # no server in this fleet
        proc.terminate()
        assert proc.wait(timeout=20) == 0  # SIGTERM is a clean stop, not death by signal (-15)
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
        log.close()
        hub.close()
