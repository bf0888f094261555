"""Sim or evaluator crash (reliability fault 6). Real processes over loopback Zenoh.

* Launched one by one: SIGKILL the evaluator, then the sim. The others stay up (still running, still
  answering their queryables; each exits 0 on SIGTERM later, so none crashed), and the fault is reported:
  the dashboard's ``/api/status`` shows the dead service as not alive.
* Under ``octofleet up``: SIGKILL the sim or the evaluator; ``up`` names the dead service on stderr, stops
  the others and exits 1 (the server's case is in tests/services/test_fleet_processes.py)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
import urllib.request
from pathlib import Path

import pytest

from services.bus.zenoh_bus import fleet_endpoint, free_tcp_port

from ..services.fleet_helpers import (
    RTF,
    bus_to,
    endpoint,
    fleet_pids,
    kill_group,
    metrics,
    new_fleet,
    server_status,
    service_pid,
    start,
    wait_for,
)

pytestmark = pytest.mark.slow
WORLD = "thesis-single"


def _api_status(port: int) -> dict | None:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/status", timeout=3) as r:
            return json.loads(r.read())
    except OSError:
        return None


def test_the_others_stay_up_and_report_a_dead_evaluator_and_sim(tmp_path: Path, figures) -> None:
    fleet, port = new_fleet(), free_tcp_port()
    hub = fleet_endpoint(free_tcp_port())
    peer = ["--fleet", fleet, "--connect", hub]
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs["sim"] = start(["sim", "--fleet", fleet, "--listen", hub, "--world", WORLD, "--rtf", RTF,
                              "--wait-robots", "2", "--wait-for", "evaluator", "--wait-for", "server"],
                             tmp_path / "sim")
        procs["server"] = start(["server", *peer, "--world", WORLD], tmp_path / "server")
        procs["evaluator"] = start(["evaluator", *peer, "--world", WORLD], tmp_path / "evaluator")
        for name in ("r1", "r2"):
            procs[name] = start(["robot", "--name", name, *peer], tmp_path / name)
        procs["dashboard"] = start(["dashboard", *peer, "--dashboard-port", str(port)],
                                   tmp_path / "dashboard")
        with bus_to(hub) as bus:
            essential = ("sim", "server", "evaluator")
            wait_for("everyone alive on the dashboard", lambda: (s := _api_status(port)) and all(
                s["alive"][k] for k in essential) and len(s["alive"]["robots"]) == 2, 120)
            wait_for("exploring", lambda: (m := metrics(bus, fleet)) and m["sim_s"] > 5, 60)
            reported = {}
            for dead in ("evaluator", "sim"):
                kill_group(procs.pop(dead))
                t = time.monotonic()
                wait_for(f"the dashboard reporting the {dead} dead",
                         lambda d=dead: (s := _api_status(port)) and s["alive"][d] is False, 15, 0.1)
                reported[dead] = round(time.monotonic() - t, 2)
                time.sleep(3.0)
                for name, p in procs.items():
                    assert p.poll() is None, f"{name} died after the {dead}: " + (
                        tmp_path / f"{name}.err").read_text()[-2000:]
                assert server_status(bus, fleet) is not None, "the server stopped answering"
            s = _api_status(port)
            assert s["server_reachable"] and s["alive"]["server"] and s["alive"]["robots"] == ["r1", "r2"]
        for p in procs.values():
            p.send_signal(signal.SIGTERM)
        codes = {name: p.wait(30) for name, p in procs.items()}
        assert codes == dict.fromkeys(procs, 0), codes
    finally:
        for p in procs.values():
            kill_group(p)
    assert not fleet_pids(fleet)
    figures(reported_dead_after_wall_s=reported)


@pytest.mark.parametrize("dead", ["sim", "evaluator"])
def test_up_names_a_dead_sim_or_evaluator_and_exits_nonzero(tmp_path: Path, dead: str, figures) -> None:
    fleet, runs = new_fleet(), tmp_path / "runs"
    up = start(["up", "--world", WORLD, "--robots", "2", "--no-dashboard", "--rtf", RTF, "--fleet", fleet,
                "--runs-dir", str(runs)], tmp_path / "up")
    try:
        hub = endpoint(runs, fleet, up)
        with bus_to(hub) as bus:
            wait_for("exploring", lambda: (m := metrics(bus, fleet)) and m["sim_s"] > 3, 120)
        os.kill(service_pid(fleet, f"octofleet {dead} "), signal.SIGKILL)
        t = time.monotonic()
        assert up.wait(60) == 1
        took = time.monotonic() - t
    finally:
        kill_group(up)
    err = (tmp_path / "up.err").read_text()
    assert f"the {dead} process died unexpectedly" in err, err[-3000:]
    assert f"{dead} exited with code -9" in err
    assert "Traceback" not in err, err[-3000:]
    assert not fleet_pids(fleet)
    figures(dead=dead, up_exit_after_wall_s=round(took, 2))
