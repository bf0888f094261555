"""The fleet as real OS processes on loopback Zenoh: ``octofleet up``, a robot joining mid-run, a robot
killed with SIGKILL, and robots started before the server. Every wait has a timeout; every process group
is killed in a finally."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from services.runner.episode import summary_from_metrics
from shared.bus.keys import Keys
from shared.bus.zenoh_bus import ZenohBus, ZenohBusSettings, fleet_endpoint, free_tcp_port
from shared.messages import GoalsMsg

pytestmark = pytest.mark.slow

OCTOFLEET = [str(Path(sys.executable).with_name("octofleet"))]
RTF = "4"
SHM = Path("/dev/shm")
# Python multiprocessing semaphores of unrelated jobs on a shared machine; no fleet process uses them.
FOREIGN_SHM_PREFIX = "sem.mp-"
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


def _fleet() -> str:
    return "t" + uuid.uuid4().hex[:10]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    """Start ``octofleet <args>`` in its own process group, stdout and stderr to ``log`` files."""
    out = log.with_suffix(".out").open("w")
    err = log.with_suffix(".err").open("w")
    return subprocess.Popen([*OCTOFLEET, *args], stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                            start_new_session=True)


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the process group of ``proc`` (children included) and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(10)


def _fleet_pids(fleet: str) -> dict[int, str]:
    """Return pid -> command line of every running process of ``fleet`` (found by its flags via ps)."""
    out = subprocess.run(["ps", "-ww", "-eo", "pid=,stat=,args="], capture_output=True, text=True, check=True)
    pids = {}
    for line in out.stdout.splitlines():
        pid, stat, args = line.strip().split(None, 2)
        if f"--fleet {fleet}" in args and "octofleet" in args and not stat.startswith("Z"):
            pids[int(pid)] = args
    return pids


def _service_name(args: str) -> str:
    """Return the service a command line runs: ``sim``, ``up``, ``robot --name r1``..."""
    words = args.split("octofleet ", 1)[1].split()
    return f"robot --name {words[words.index('--name') + 1]}" if words[0] == "robot" else words[0]


def _shm() -> set[str]:
    return {p.name for p in SHM.iterdir()} if SHM.is_dir() else set()


def _wait_for(what: str, check: Callable[[], object], timeout_s: float, period_s: float = 0.2):
    """Return check()'s first truthy value; fail after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(period_s)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


def _summary(stdout: Path) -> dict:
    lines = stdout.read_text().strip().splitlines()
    assert lines, "up printed nothing on stdout"
    return json.loads(lines[-1])


def _endpoint(runs: Path, fleet: str, proc: subprocess.Popen) -> str:
    path = runs / fleet / "endpoint"
    _wait_for("the endpoint file", lambda: path.exists() or proc.poll() is not None, 30)
    return path.read_text().strip()


@contextlib.contextmanager
def _bus(endpoint: str) -> Iterator[ZenohBus]:
    with ZenohBus(ZenohBusSettings(connect=(endpoint,))) as bus:
        yield bus


class GoalWatch:
    """Records every GoalsMsg on ``server/goals`` with its wall arrival time."""

    def __init__(self, bus: ZenohBus, fleet: str) -> None:
        self.msgs: list[tuple[float, GoalsMsg]] = []
        self.lock = threading.Lock()
        bus.subscribe(Keys(fleet).server_goals, self._on)

    def _on(self, sample) -> None:
        with self.lock:
            self.msgs.append((time.monotonic(), GoalsMsg.decode(sample.payload)))

    def first_with_goal(self, robot: str, after: float = 0.0) -> float | None:
        """Return the wall time of the first message after ``after`` giving ``robot`` a goal."""
        with self.lock:
            hits = [t for t, m in self.msgs if t >= after and m.goals.get(robot) is not None]
        return hits[0] if hits else None

    def first_after(self, after: float, pred: Callable[[GoalsMsg], bool]) -> GoalsMsg | None:
        """Return the first message after ``after`` for which ``pred`` holds."""
        with self.lock:
            return next((m for t, m in self.msgs if t >= after and pred(m)), None)


def _metrics(bus: ZenohBus, fleet: str) -> dict | None:
    for s in bus.get(Keys(fleet).evaluator_status, timeout_s=2.0):
        return json.loads(s.payload)
    return None


def _alive(bus: ZenohBus, key: str) -> threading.Event:
    ev = threading.Event()
    bus.subscribe_liveliness(key, lambda k, alive: alive and ev.set())
    return ev


def test_up_thesis_multi_three_robots(tmp_path: Path) -> None:
    """The acceptance run: finishes, ≥ 5 processes, summary on the last line, nothing left behind."""
    fleet, runs = _fleet(), tmp_path / "runs"
    shm_before = _shm()
    proc = _start(["up", "--world", "thesis-multi", "--robots", "3", "--no-dashboard", "--exit-when-done",
                   "--rtf", RTF, "--fleet", fleet, "--max-sim-s", "1500", "--runs-dir", str(runs)],
                  tmp_path / "up")
    seen: dict[int, str] = {}
    try:
        deadline = time.monotonic() + 900
        while proc.poll() is None and time.monotonic() < deadline:
            seen.update(_fleet_pids(fleet))
            time.sleep(1.0)
        assert proc.poll() is not None, "up did not finish within 900 s"
    finally:
        _kill_group(proc)
    err = (tmp_path / "up.err").read_text()
    assert proc.returncode == 0, err[-3000:]
    summary = _summary(tmp_path / "up.out")
    assert list(summary) == SUMMARY_KEYS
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


def test_killed_robot_loses_its_goals_and_the_fleet_finishes(tmp_path: Path) -> None:
    """SIGKILL one robot: the server drops it (liveliness), the others get its region, the run completes."""
    fleet, runs = _fleet(), tmp_path / "runs"
    up = _start(["up", "--world", "thesis-single", "--robots", "3", "--no-dashboard", "--exit-when-done",
                 "--rtf", RTF, "--fleet", fleet, "--runs-dir", str(runs), "--max-sim-s", "600"],
                tmp_path / "up")
    try:
        endpoint = _endpoint(runs, fleet, up)
        with _bus(endpoint) as bus:
            goals = GoalWatch(bus, fleet)
            _wait_for("goals for r3", lambda: goals.first_with_goal("r3"), 120)
            pid = next(p for p, a in _fleet_pids(fleet).items() if "robot --name r3 " in a)
            os.kill(pid, signal.SIGKILL)
            t_kill = time.monotonic()
            dropped = _wait_for(
                "goals without r3", lambda: goals.first_after(t_kill, lambda m: "r3" not in m.goals), 15, 0.05
            )
            assert {"r1", "r2"} <= set(dropped.goals)
        up.wait(600)
    finally:
        _kill_group(up)
    err = (tmp_path / "up.err").read_text()
    assert up.returncode == 0, err[-3000:]
    assert "r3 exited with code -9" in err
    summary = _summary(tmp_path / "up.out")
    assert summary["done_reason"] == "no_goals", summary
    assert summary["explored_percent"] >= 95.0, summary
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
                             300, 1.0)
        assert done["explored_percent"] >= 95.0, done
        for p in procs.values():
            p.send_signal(signal.SIGTERM)
        for name, p in procs.items():
            assert p.wait(30) == 0, (tmp_path / f"{name}.err").read_text()[-2000:]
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
