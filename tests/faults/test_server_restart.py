"""Server restart (reliability fault 2): SIGKILL the server mid-run. The robots go on with stage 1 (their
StateMsg mode becomes "local"); the server restarts with the same arguments and, within 10 s, has the
merged map back, from its snapshot (``--snapshot-path``, services/server/snapshot.py) and the robots
re-sending the frames of the outage (services/robot/service.py). Coordination resumes, and the final
explored % is not below what it was at the kill. Real processes over loopback Zenoh."""

from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from pathlib import Path

import pytest

from services.bus.zenoh_bus import fleet_endpoint, free_tcp_port
from services.server.snapshot import DEFAULT_PERIOD_S
from shared.bus.keys import Keys
from shared.messages import StateMsg

from ..services.fleet_helpers import (
    RTF,
    GoalWatch,
    bus_to,
    fleet_pids,
    kill_group,
    metrics,
    new_fleet,
    server_status,
    start,
    stop_cleanly,
    wait_for,
)

pytestmark = pytest.mark.slow
WORLD = "thesis-single"
# 232 s of earlier waits + this + 30 s to stop = 472 s, under pytest's 600 s timeout with room to tear down.
FLEET_DONE_S = 210


class Modes:
    """The latest mode each robot reports on robot/*/state."""

    def __init__(self, bus, fleet: str) -> None:
        self.modes: dict[str, str] = {}
        self.lock = threading.Lock()
        bus.subscribe(Keys(fleet).robot_state("*"), self._on)

    def _on(self, sample) -> None:
        msg = StateMsg.decode(sample.payload)
        with self.lock:
            self.modes[msg.robot] = msg.mode

    def all(self, names, mode: str) -> bool:
        with self.lock:
            return all(self.modes.get(n) == mode for n in names)


def test_killed_server_restarts_from_its_snapshot_and_the_fleet_finishes(tmp_path: Path, figures) -> None:
    fleet, robots = new_fleet(), ("r1", "r2")
    hub = fleet_endpoint(free_tcp_port())
    peer = ["--fleet", fleet, "--connect", hub]
    server_args = ["server", *peer, "--world", WORLD, "--snapshot-path", str(tmp_path / "server.snapshot")]
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs["sim"] = start(["sim", "--fleet", fleet, "--listen", hub, "--world", WORLD, "--rtf", RTF,
                              "--wait-robots", "2", "--wait-for", "evaluator", "--wait-for", "server"],
                             tmp_path / "sim")
        procs["evaluator"] = start(["evaluator", *peer, "--world", WORLD], tmp_path / "evaluator")
        procs["server"] = start(server_args, tmp_path / "server")
        for name in robots:
            procs[name] = start(["robot", "--name", name, *peer], tmp_path / name)
        with bus_to(hub) as bus:
            goals, modes = GoalWatch(bus, fleet), Modes(bus, fleet)
            # Two snapshots: the first may be written (sim 2 s) before the server has merged any frame.
            wait_for("a third explored, two snapshots written", lambda: (
                (m := metrics(bus, fleet)) and m["explored_percent"] >= 33.0
                and (s := server_status(bus, fleet)) and s["snapshot"]["written"] >= 2), 120, 0.5)
            before = server_status(bus, fleet)
            explored_kill = metrics(bus, fleet)["explored_percent"]
            kill_group(procs.pop("server"))
            t_kill = time.monotonic()
            wait_for("both robots exploring alone (mode local)", lambda: modes.all(robots, "local"), 20, 0.1)
            t_local = time.monotonic()
            time.sleep(2.0)  # 8 sim s of stage 1 alone
            explored_down = metrics(bus, fleet)["explored_percent"]
            t_restart = time.monotonic()
            procs["server"] = start(server_args, tmp_path / "server2")
            known0 = before["known_voxels"]
            back = wait_for("the merged map back", lambda: (
                (s := server_status(bus, fleet)) and s["known_voxels"] >= known0 and s), 30, 0.1)
            t_map = time.monotonic()
            wait_for("goals for both robots again", lambda: all(
                goals.first_with_goal(n, t_restart) for n in robots), 30, 0.1)
            t_goals = time.monotonic()
            wait_for("both robots following the server again",
                     lambda: modes.all(robots, "server") or modes.all(robots, "done"), 30, 0.1)
            done = wait_for("the fleet done", lambda: (m := metrics(bus, fleet)) and m["fleet_done"] and m,
                            FLEET_DONE_S, 1.0)
            after = server_status(bus, fleet)
        stop_cleanly(procs, tmp_path)
    finally:
        for p in procs.values():
            kill_group(p)
    assert back["snapshot"]["restored_sim_s"] is not None and back["snapshot"]["restored_robots"] == 2
    assert t_map - t_restart <= 10.0, f"the map came back {t_map - t_restart:.1f} s after the restart"
    assert done["explored_percent"] >= explored_kill and done["explored_percent"] >= 95.0, done
    assert after["known_voxels"] >= before["known_voxels"]
    assert after["faults"]["total"] == 0, after["faults"]  # the restored records take their robots' messages
    assert not fleet_pids(fleet)
    figures(explored_at_kill=explored_kill, explored_while_down=explored_down,
            explored_final=done["explored_percent"], local_after_kill_wall_s=round(t_local - t_kill, 2),
            map_back_after_restart_wall_s=round(t_map - t_restart, 2),
            goals_after_restart_wall_s=round(t_goals - t_restart, 2),
            snapshot_load_ms=back["snapshot"]["load_ms"], known_voxels_at_kill=before["known_voxels"],
            known_voxels_at_restore=back["known_voxels"],
            snapshot_write_ms=before["snapshot"]["last_write_ms"])
    log = (tmp_path / "server2.err").read_text()
    found = re.search(r"snapshot \S+ loaded in \d+ ms: sim ([\d.]+) s, (\d+) known voxels", log)
    assert found, log[-2000:]
    from_snapshot, snapshot_sim_s = int(found.group(2)), float(found.group(1))
    # The snapshot is at most a period (2 sim s) older than the kill (plus the status query's lag); the
    # robots' re-sent frames cover that gap (known voxels back to the kill's count, above).
    assert from_snapshot > 0 and snapshot_sim_s >= before["sim_s"] - DEFAULT_PERIOD_S - 2.0, (
        snapshot_sim_s, before["sim_s"])
    figures(known_voxels_from_snapshot=from_snapshot, snapshot_sim_s=snapshot_sim_s,
            sim_s_at_kill=before["sim_s"], snapshot_bytes=os.path.getsize(tmp_path / "server.snapshot"))
