"""``octofleet replay FILE.mcap``: a recording put back on a Zenoh bus, at the recorded sim pace times rtf.

Replay opens a Zenoh session that listens on a free loopback port (the hub, as the sim is for ``up``) and
starts the dashboard (and, with ``--evaluator``, an evaluator) as child processes connected to it, exactly as
``up`` starts them; they run unchanged. Once they are alive it puts every recorded put on its recorded key,
spaced by the recorded log times divided by ``rtf`` (0: as fast as possible), and answers the server's
queryables (``server/status``, ``server/map2d``, ``server/map.bt``) with the latest recorded reply, so the
dashboard draws the map too. With ``--evaluator`` the recorded ``evaluator/*`` puts are left out: the live
evaluator publishes its own. At the end it holds the bus (and the dashboard) until Ctrl-C, or exits with
``--exit-when-done``.
"""

from __future__ import annotations

import logging
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from services.launcher.main import Child, say, spawn, stop_children
from services.process import StopFlag
from services.recording.mcap_file import RecordingReader
from services.recording.schemas import PUT, REPLY
from shared.bus.base import Bus
from shared.bus.keys import Keys

log = logging.getLogger("octofleet.replay")


@dataclass(frozen=True)
class ReplayConfig:
    """What to replay and how; times in seconds."""

    path: Path
    rtf: float = 1.0
    dashboard: bool = True
    dashboard_port: int = 8000
    evaluator: bool = False
    exit_when_done: bool = False
    start_timeout_s: float = 60.0
    stop_timeout_s: float = 10.0


class RecordedServer:
    """Answers the server's queryables with the latest recorded reply on each key (none before the first)."""

    def __init__(self, bus: Bus, keys: Keys) -> None:
        self._latest: dict[str, bytes] = {}
        self._lock = threading.Lock()
        served = (keys.server_status, keys.server_map2d, keys.server_map_bt, keys.server_map_voxels)
        self._handles = [bus.queryable(k, self._answer) for k in served]

    def _answer(self, key: str, payload: bytes) -> bytes | None:
        with self._lock:
            return self._latest.get(key)

    def set(self, key: str, payload: bytes) -> None:
        """Make ``payload`` the reply on ``key`` from now on."""
        with self._lock:
            self._latest[key] = payload


def wait_alive(bus: Bus, keys: list[str], stop: StopFlag, timeout_s: float) -> bool:
    """Wait until every liveliness token in ``keys`` is alive; False on a timeout or a stop."""
    alive: set[str] = set()
    lock = threading.Lock()

    def on_change(key: str, is_alive: bool) -> None:
        with lock:
            (alive.add if is_alive else alive.discard)(key)

    handles = [bus.subscribe_liveliness(k, on_change) for k in keys]
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not stop.wait(0.05):
            with lock:
                if set(keys) <= alive:
                    return True
        return False
    finally:
        for h in handles:
            h.undeclare()


def play(rec: RecordingReader, bus: Bus, server: RecordedServer, cfg: ReplayConfig, stop: StopFlag) -> int:
    """Put the recording on ``bus`` at its pace times ``cfg.rtf``; return how many messages were put."""
    keys = Keys(rec.fleet)
    skip = keys.prefix + "/evaluator/" if cfg.evaluator else None
    base: tuple[float, int] | None = None
    count = 0
    for m in rec.messages((PUT, REPLY)):
        if stop.stopped:
            break
        if cfg.rtf > 0:
            if base is None:
                base = (time.monotonic(), m.log_time_ns)
            ahead = base[0] + (m.log_time_ns - base[1]) / 1e9 / cfg.rtf - time.monotonic()
            if ahead > 0 and stop.wait(ahead):
                break
        if m.bus == REPLY:
            server.set(m.topic, m.data)
        elif skip is None or not m.topic.startswith(skip):
            bus.put(m.topic, m.data)
            count += 1
    return count


def _world_arg(rec: RecordingReader, tmp: Path) -> str:
    """Return a ``--world`` argument for the evaluator: the recorded world file's text, written to ``tmp``."""
    text = rec.start.get("world_yaml")
    if isinstance(text, str) and text:
        path = tmp / "world.yaml"
        path.write_text(text, encoding="utf-8")
        return str(path)
    return str(rec.start.get("world_source") or rec.start.get("world"))


def main(cfg: ReplayConfig, rec: RecordingReader | None = None) -> int:
    """Replay the recording (``rec``: it, already checked); return the exit code."""
    rec = rec or RecordingReader(cfg.path)
    stop = StopFlag().install()
    keys = Keys(rec.fleet)
    hub = fleet_endpoint(free_tcp_port())
    children: list[Child] = []
    with tempfile.TemporaryDirectory(prefix="octofleet-replay-") as tmp, \
            ZenohBus(ZenohBusSettings(listen=(hub,))) as bus:
        try:
            server = RecordedServer(bus, keys)
            waits = []
            if cfg.evaluator:
                children.append(spawn("evaluator", ["evaluator", "--fleet", rec.fleet, "--connect", hub,
                                                    "--world", _world_arg(rec, Path(tmp))]))
                waits.append(keys.alive_evaluator)
            if cfg.dashboard:
                children.append(spawn("dashboard", ["dashboard", "--fleet", rec.fleet, "--connect", hub,
                                                    "--dashboard-port", str(cfg.dashboard_port)]))
                waits.append(keys.alive_dashboard)
            say(f"octofleet replay: {cfg.path} (fleet {rec.fleet!r}) on {hub}, rtf {cfg.rtf:g}")
            if cfg.dashboard:
                say(f"dashboard: http://127.0.0.1:{cfg.dashboard_port}/")
            if waits and not wait_alive(bus, waits, stop, cfg.start_timeout_s) and not stop.stopped:
                say(f"octofleet replay: {', '.join(waits)} not alive after {cfg.start_timeout_s:g} s; "
                    "replaying anyway", sys.stderr)
            wall0 = time.monotonic()
            count = play(rec, bus, server, cfg, stop)
            end = rec.end or {}
            say(f"octofleet replay: put {count} messages ({end.get('sim_s', '?')} sim s) in "
                f"{time.monotonic() - wall0:.1f} wall s" + ("" if cfg.exit_when_done or stop.stopped
                                                             else "; holding until Ctrl-C"))
            while not cfg.exit_when_done and not stop.wait(0.5):
                pass
        finally:
            stop_children(children, cfg.stop_timeout_s)
    return 0
