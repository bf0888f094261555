"""The fleet as real OS processes on loopback Zenoh: ``octofleet up``, a robot joining mid-run, and robots
started before the server (a robot killed mid-run: tests/faults/test_dropout.py). Every wait has a timeout;
every process group is killed in a finally. The helpers live in fleet_helpers.py."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from services.bus.zenoh_bus import fleet_endpoint, free_tcp_port
from services.runner.episode import summary_from_metrics
from shared.bus.keys import Keys

from .fleet_helpers import OCTOFLEET, RTF, GoalWatch
from .fleet_helpers import alive_event as _alive
from .fleet_helpers import bus_to as _bus
from .fleet_helpers import endpoint as _endpoint
from .fleet_helpers import fleet_pids as _fleet_pids
from .fleet_helpers import kill_group as _kill_group
from .fleet_helpers import metrics as _metrics
from .fleet_helpers import new_fleet as _fleet
from .fleet_helpers import service_name as _service_name
from .fleet_helpers import shm_names as _shm
from .fleet_helpers import start as _start
from .fleet_helpers import stop_cleanly as _stop_cleanly
from .fleet_helpers import summary as _summary
from .fleet_helpers import wait_for as _wait_for

pytestmark = pytest.mark.slow

# Each test's waits add up to at most 480 s, under pytest's 600 s timeout with room for the teardown.
UP_FINISH_S = 450  # --max-sim-s 1500 ends the acceptance run within 375 s at --rtf 4
FLEET_DONE_S = 240  # robots before the server: 180 s of earlier waits + this + 30 s to stop = 450 s

# Python multiprocessing semaphores of unrelated jobs on a shared machine; no fleet process uses them.
FOREIGN_SHM_PREFIX = "sem.mp-"
# What only `octofleet up` adds to the summary: each process's memory, and any process left running.
UP_ONLY_KEYS = ["processes", "peak_rss_mib_total", "left_running"]
SUMMARY_KEYS = list(
    summary_from_metrics(
        "w", 1, "s", 0, "r", 0.0, 0.0,
        {k: 0 for k in (
            "explored_percent", "explored_volume_m3", "explorable_volume_m3", "path_length_total_m",
            "path_length_mean_m", "path_length_sd_m", "lateral_stress_total", "tangential_stress_total",
            "collisions_total", "per_robot",
        )},
    )
)


def test_up_thesis_multi_three_robots(tmp_path: Path) -> None:
    """The acceptance run: finishes, ≥ 5 processes, summary on the last line, nothing left behind."""
    fleet, runs = _fleet(), tmp_path / "runs"
    shm_before = _shm()
    proc = _start(["up", "--world", "thesis-multi", "--robots", "3", "--no-dashboard", "--exit-when-done",
                   "--rtf", RTF, "--fleet", fleet, "--max-sim-s", "1500", "--runs-dir", str(runs)],
                  tmp_path / "up")
    seen: dict[int, str] = {}
    try:
        deadline = time.monotonic() + UP_FINISH_S
        while proc.poll() is None and time.monotonic() < deadline:
            seen.update(_fleet_pids(fleet))
            time.sleep(1.0)
        assert proc.poll() is not None, f"up did not finish within {UP_FINISH_S} s"
    finally:
        _kill_group(proc)
    err = (tmp_path / "up.err").read_text()
    assert proc.returncode == 0, err[-3000:]
    summary = _summary(tmp_path / "up.out")
    assert list(summary) == [*SUMMARY_KEYS, *UP_ONLY_KEYS]  # the run's fields, then what only up measures
    assert summary["world"] == "thesis-multi" and summary["robots"] == 3
    assert summary["done_reason"] == "no_goals", summary
    names = {_service_name(a) for a in seen.values()}
    assert len(seen) >= 5 and {"sim", "server", "evaluator", "robot --name r1", "up"} <= names, names
    assert not _fleet_pids(fleet), "processes left behind"
    leaked = {n for n in _shm() - shm_before if not n.startswith(FOREIGN_SHM_PREFIX)}
    assert not leaked, f"new files in /dev/shm: {leaked}"
    assert summary["explored_percent"] >= 95.0, summary


def test_fourth_robot_joins_and_gets_a_goal(tmp_path: Path) -> None:
    """``octofleet robot --name r4`` joins a running fleet and gets a goal within 5 s of going live."""
    fleet, runs = _fleet(), tmp_path / "runs"
    up = _start(["up", "--world", "thesis-multi", "--robots", "3", "--no-dashboard", "--rtf", RTF,
                 "--fleet", fleet, "--runs-dir", str(runs), "--max-sim-s", "400"], tmp_path / "up")
    r4 = None
    try:
        endpoint = _endpoint(runs, fleet, up)
        with _bus(endpoint) as bus:
            goals = GoalWatch(bus, fleet)
            _wait_for("goals for r1", lambda: goals.first_with_goal("r1"), 120)
            alive = _alive(bus, Keys(fleet).alive_robot("r4"))
            r4 = _start(["robot", "--name", "r4", "--fleet", fleet, "--connect", endpoint], tmp_path / "r4")
            assert alive.wait(60), (tmp_path / "r4.err").read_text()[-2000:]
            t_alive = time.monotonic()
            t_goal = _wait_for("a goal for r4", lambda: goals.first_with_goal("r4", t_alive), 10, 0.05)
            assert t_goal - t_alive <= 5.0, f"r4's first goal came {t_goal - t_alive:.2f} s after it joined"
        up.send_signal(signal.SIGINT)
        up.wait(60)
        assert up.returncode == 0, (tmp_path / "up.err").read_text()[-3000:]
    finally:
        for p in (r4, up):
            if p is not None:
                _kill_group(p)
    assert not _fleet_pids(fleet)


def test_robots_started_before_the_server(tmp_path: Path) -> None:
    """Robots explore alone while no server runs; once it starts they get goals and the fleet finishes."""
    fleet = _fleet()
    hub = fleet_endpoint(free_tcp_port())
    peer = ["--fleet", fleet, "--connect", hub]
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs["sim"] = _start(["sim", "--fleet", fleet, "--listen", hub, "--world", "thesis-single",
                               "--rtf", RTF, "--wait-robots", "2", "--wait-for", "evaluator"],
                              tmp_path / "sim")
        procs["evaluator"] = _start(["evaluator", *peer, "--world", "thesis-single"], tmp_path / "evaluator")
        for name in ("r1", "r2"):
            procs[name] = _start(["robot", "--name", name, *peer], tmp_path / name)
        with _bus(hub) as bus:
            _wait_for(
                "robots exploring alone",
                lambda: (m := _metrics(bus, fleet)) and m["sim_s"] > 8 and m["explored_percent"] > 5,
                120,
            )
            goals = GoalWatch(bus, fleet)
            procs["server"] = _start(["server", *peer, "--world", "thesis-single"], tmp_path / "server")
            _wait_for("goals for both robots",
                      lambda: goals.first_with_goal("r1") and goals.first_with_goal("r2"), 60)
            done = _wait_for("the fleet done", lambda: (m := _metrics(bus, fleet)) and m["fleet_done"] and m,
                             FLEET_DONE_S, 1.0)
        assert done["explored_percent"] >= 95.0, done
        _stop_cleanly(procs, tmp_path)
    finally:
        for p in procs.values():
            _kill_group(p)
    assert not _fleet_pids(fleet)


def test_dead_server_stops_up_with_an_error(tmp_path: Path) -> None:
    """``octofleet health`` sees the server; once it is SIGKILLed, up names it and exits nonzero."""
    fleet, runs = _fleet(), tmp_path / "runs"
    up = _start(["up", "--world", "thesis-single", "--robots", "1", "--no-dashboard", "--rtf", RTF,
                 "--fleet", fleet, "--runs-dir", str(runs)], tmp_path / "up")
    try:
        endpoint = _endpoint(runs, fleet, up)
        health = [*OCTOFLEET, "health", "--fleet", fleet, "--connect", endpoint, "--timeout-s", "20"]
        assert subprocess.run([*health, "--service", "server"], timeout=60).returncode == 0
        pid = next(p for p, a in _fleet_pids(fleet).items() if "octofleet server " in a)
        os.kill(pid, signal.SIGKILL)
        assert up.wait(60) == 1
        cut = [*health[:-1], "2"]
        assert subprocess.run([*cut, "--service", "server"], timeout=60).returncode == 1
    finally:
        _kill_group(up)
    assert "the server process died unexpectedly" in (tmp_path / "up.err").read_text()
    assert not _fleet_pids(fleet)
