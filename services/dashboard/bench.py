"""How much CPU the dashboard adds to a running fleet: ``bench_dashboard_cpu()``.

One 3-robot ``octofleet up --no-dashboard`` fleet (real processes over Zenoh, paced at rtf 1) runs through
alternating wall windows in the order off, on, on, off, off, on: "on" windows have an ``octofleet
dashboard`` process joined to the fleet with a connected client (a WebSocket reader and the page's map.png
fetch every 2 s; the client's own CPU is not counted). Per window, the user+system CPU of the fleet's
processes is summed, plus the dashboard's in "on" windows. The total difference is the mean "on" rate over
the mean "off" rate − 1; alternating cancels the fleet's drift as its map grows, but its load still varies
by ±20 % between windows, more than the dashboard costs. The reported added percentage is therefore the
larger of the total difference and the dashboard process's own CPU over the fleet's. The floor is ≤ 5 %.
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
from websockets.sync.client import connect as ws_connect

from services.bus.zenoh_bus import free_tcp_port

FLOOR_PERCENT = 5.0
TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def _stat(pid: int) -> tuple[int, float] | None:
    """Return (process group, user+system CPU seconds) of a living process, else None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    fields = stat[stat.rindex(")") + 2 :].split()
    return int(fields[2]), (int(fields[11]) + int(fields[12])) * TICK_S


def _group_cpu(pgid: int) -> dict[int, float]:
    """Return {pid: CPU seconds} for the processes in process group ``pgid``."""
    out = {}
    for entry in Path("/proc").iterdir():
        st = _stat(int(entry.name)) if entry.name.isdigit() else None
        if st is not None and st[0] == pgid:
            out[int(entry.name)] = st[1]
    return out


def _pids_cpu(pids: set[int]) -> dict[int, float]:
    """Return {pid: CPU seconds} for the living processes among ``pids``."""
    return {pid: st[1] for pid in pids if (st := _stat(pid)) is not None}


def _wait_ready(log: Path, proc: subprocess.Popen, timeout_s: float = 180.0) -> None:
    """Wait until the sim logs that the fleet is ready and its clock started."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if "fleet ready" in log.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            raise RuntimeError(f"octofleet up exited early; see {log}")
        time.sleep(0.2)
    raise TimeoutError(f"the fleet was not ready within {timeout_s} s; see {log}")


class _Client:
    """The page's load on the dashboard: a WebSocket reader and a map.png fetch every 2 s, in threads."""

    def __init__(self, port: int) -> None:
        self.base = f"http://127.0.0.1:{port}"
        self.snapshots = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=f, daemon=True) for f in (self._read_ws, self._fetch_map)]

    def start(self) -> _Client:
        """Connect and start reading."""
        for t in self._threads:
            t.start()
        return self

    def _read_ws(self) -> None:
        with ws_connect(self.base.replace("http", "ws") + "/ws", open_timeout=30) as ws:
            while not self._stop.is_set():
                json.loads(ws.recv(timeout=10))
                self.snapshots += 1

    def _fetch_map(self) -> None:
        with httpx.Client(timeout=10) as http:
            while not self._stop.wait(2.0):
                http.get(f"{self.base}/api/map.png?scale=1")

    def stop(self) -> None:
        """Stop both threads."""
        self._stop.set()
        for t in self._threads:
            t.join(timeout=15)


def _stop(proc: subprocess.Popen) -> None:
    """SIGTERM the fleet's process group; SIGKILL it if it lingers."""
    for sig, wait_s in ((signal.SIGTERM, 30), (signal.SIGKILL, 10)):
        try:
            os.killpg(proc.pid, sig)
            proc.wait(timeout=wait_s)
            return
        except ProcessLookupError:
            return
        except subprocess.TimeoutExpired:
            continue


ORDER = (False, True, True, False, False, True)


def _delta(before: dict[int, float], after: dict[int, float]) -> float:
    """Return the CPU seconds used between two readings by the processes present in both."""
    return sum(after[p] - before[p] for p in before.keys() & after.keys())


class _Dashboard:
    """An ``octofleet dashboard`` process joined to the fleet, with a client reading it."""

    def __init__(self, fleet: str, endpoint: str, log: Path) -> None:
        self.port = free_tcp_port()
        cmd = [sys.executable, "-m", "services.cli", "dashboard", "--fleet", fleet, "--connect", endpoint]
        cmd += ["--dashboard-port", str(self.port)]
        with log.open("a") as fh:
            self.proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)
        self._wait_up()
        self.client = _Client(self.port).start()

    def _wait_up(self, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                if httpx.get(f"http://127.0.0.1:{self.port}/api/robots", timeout=5).json():
                    return
            except (httpx.HTTPError, ValueError):
                pass
            time.sleep(0.2)
        raise TimeoutError("the dashboard did not come up")

    def stop(self) -> None:
        """Stop the client and the process."""
        self.client.stop()
        _stop(self.proc)


def _window(pgid: int, window_s: float, dash: _Dashboard | None) -> tuple[float, float, int]:
    """Return (fleet CPU-s/s, dashboard CPU-s/s, snapshots) over one window."""
    dash_pids = {dash.proc.pid} if dash else set()
    seen0 = dash.client.snapshots if dash else 0
    t0, f0, d0 = time.monotonic(), _group_cpu(pgid), _pids_cpu(dash_pids)
    time.sleep(window_s)
    t1, f1, d1 = time.monotonic(), _group_cpu(pgid), _pids_cpu(dash_pids)
    snaps = (dash.client.snapshots - seen0) if dash else 0
    return _delta(f0, f1) / (t1 - t0), _delta(d0, d1) / (t1 - t0), snaps


def _windows(pgid: int, fleet: str, endpoint: str, window_s: float, runs: Path) -> list[dict]:
    """Run the off/on windows; return one row per window."""
    rows = []
    for on in ORDER:
        dash = _Dashboard(fleet, endpoint, runs / "dashboard.log") if on else None
        try:
            if dash:
                time.sleep(3.0)  # past the dashboard's start-up
            fleet_rate, dash_rate, snaps = _window(pgid, window_s, dash)
        finally:
            if dash:
                dash.stop()
        row = {"on": on, "fleet": fleet_rate, "dashboard": dash_rate, "snapshots_per_s": snaps / window_s}
        rows.append(row)
    return rows


def bench_dashboard_cpu(robots: int = 3, warmup_s: float = 8.0, window_s: float = 15.0) -> dict:
    """Measure the fleet's CPU without and with the dashboard (and a client); print and return the result."""
    with tempfile.TemporaryDirectory(prefix="octofleet-bench-") as tmp:
        runs = Path(tmp)
        fleet = f"bench{os.getpid()}"
        cmd = [sys.executable, "-m", "services.cli", "up", "--world", "thesis-multi", "--robots", str(robots)]
        cmd += ["--rtf", "1", "--fleet", fleet, "--runs-dir", str(runs), "--no-dashboard"]
        log = runs / "up.log"
        with log.open("w") as fh:
            proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            _wait_ready(log, proc)
            endpoint = (runs / fleet / "endpoint").read_text().strip()
            time.sleep(warmup_s)
            rows = _windows(proc.pid, fleet, endpoint, window_s, runs)
        finally:
            _stop(proc)
    return _report(robots, window_s, rows)


def _report(robots: int, window_s: float, rows: list[dict]) -> dict:
    """Print and return the bench result."""
    off = statistics.mean(r["fleet"] for r in rows if not r["on"])
    on_fleet = statistics.mean(r["fleet"] for r in rows if r["on"])
    on_dash = statistics.mean(r["dashboard"] for r in rows if r["on"])
    total = 100.0 * ((on_fleet + on_dash) / off - 1.0)
    own = 100.0 * on_dash / off
    added = max(total, own)  # the fleet's own load varies more than the dashboard costs
    result = {
        "robots": robots,
        "window_s": window_s,
        "order": ["on" if r["on"] else "off" for r in rows],
        "fleet_cpu_per_s_off": round(off, 4),
        "fleet_cpu_per_s_on": round(on_fleet, 4),
        "dashboard_cpu_per_s": round(on_dash, 4),
        "added_percent": round(added, 2),
        "total_difference_percent": round(total, 2),
        "dashboard_process_percent": round(own, 2),
        "ws_snapshots_per_s": round(statistics.mean(r["snapshots_per_s"] for r in rows if r["on"]), 2),
        "windows": [{k: round(v, 4) if isinstance(v, float) else v for k, v in r.items()} for r in rows],
        "floor_percent": FLOOR_PERCENT,
        "within_floor": added <= FLOOR_PERCENT,
    }
    print(
        f"dashboard CPU bench, {robots} robots at rtf 1, {len(rows)} windows of {window_s:g} s: fleet "
        f"{off:.3f} CPU-s/s without the dashboard, {on_fleet:.3f} + dashboard {on_dash:.3f} with it and a "
        f"client: +{added:.2f} % (dashboard process {own:.2f} %, total difference {total:+.2f} %; "
        f"{result['ws_snapshots_per_s']} snapshots/s); floor {FLOOR_PERCENT:g} %: "
        f"{'ok' if result['within_floor'] else 'OVER'}"
    )
    return result


if __name__ == "__main__":
    print(json.dumps(bench_dashboard_cpu(), indent=2))
