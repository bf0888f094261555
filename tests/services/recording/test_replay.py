"""``octofleet replay``: the recording back on a Zenoh bus; the dashboard started on it shows the robots and
the map from the recorded replies."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from services.bus.zenoh_bus import free_tcp_port
from services.recording.mcap_file import RecordingReader
from services.recording.schemas import PUT

from ..fleet_helpers import kill_group, wait_for
from .conftest import MAX_SIM_S

pytestmark = pytest.mark.slow

OCTOFLEET = str(Path(sys.executable).with_name("octofleet"))


def _get(port: int, path: str):
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}{path}", timeout=3) as r:
            return json.loads(r.read())
    except OSError:
        return None


def test_replay_shows_the_robots_on_the_dashboard(recorded_runs, tmp_path: Path) -> None:
    path = recorded_runs["multi"].path
    port = free_tcp_port()
    out, err = (tmp_path / "replay.out").open("w"), (tmp_path / "replay.err").open("w")
    proc = subprocess.Popen([OCTOFLEET, "replay", str(path), "--rtf", "0", "--dashboard-port", str(port)],
                            stdout=out, stderr=err, stdin=subprocess.DEVNULL, start_new_session=True)
    try:
        robots = wait_for("both robots on the dashboard",
                          lambda: (r := _get(port, "/api/robots")) and len(r) == 2 and r, 120, 0.5)
        assert [r["name"] for r in robots] == ["r1", "r2"]
        final = {r["name"]: r["stamp_s"] for r in robots}
        status = wait_for("the replayed server status", lambda: (s := _get(port, "/api/status"))
                          and s.get("server_reachable") and s, 60, 0.5)
        assert status["root"] == "r1"
        wait_for("the last states", lambda: all(
            r["stamp_s"] >= MAX_SIM_S - 1.0 for r in (_get(port, "/api/robots") or [])), 60, 0.5)
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/map.png", timeout=5) as r:
            assert r.status == 200 and r.headers["X-Map-Cells"]
        proc.send_signal(signal.SIGINT)
        assert proc.wait(60) == 0, (tmp_path / "replay.err").read_text()[-2000:]
    finally:
        kill_group(proc)
    assert final and "put" in (tmp_path / "replay.out").read_text()


def test_replay_without_dashboard_puts_every_recorded_message(recorded_runs) -> None:
    path = recorded_runs["single"].path
    puts = sum(1 for m in RecordingReader(path).messages((PUT,)))
    argv = [OCTOFLEET, "replay", str(path), "--rtf", "0", "--no-dashboard", "--exit-when-done"]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert f"put {puts} messages" in proc.stdout.strip().splitlines()[-1]
