"""Helpers for tests that run the fleet as real OS processes (tests/services, tests/faults): start
``octofleet`` commands in their own process groups, find and kill them, wait with timeouts, and watch the
bus from the test."""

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

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings
from shared.bus.keys import Keys
from shared.messages import GoalsMsg

OCTOFLEET = [str(Path(sys.executable).with_name("octofleet"))]
RTF = "4"
SHM = Path("/dev/shm")


def new_fleet() -> str:
    """Return a fresh fleet name, so concurrent test runs never share keys."""
    return "t" + uuid.uuid4().hex[:10]


def start(args: list[str], log: Path, prefix: list[str] | None = None) -> subprocess.Popen:
    """Start ``octofleet <args>`` in its own process group, stdout and stderr to ``log`` files.

    ``prefix`` runs it under another command (e.g. ``ip netns exec NS``)."""
    out = log.with_suffix(".out").open("w")
    err = log.with_suffix(".err").open("w")
    return subprocess.Popen([*(prefix or []), *OCTOFLEET, *args], stdout=out, stderr=err,
                            stdin=subprocess.DEVNULL, start_new_session=True)


def kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the process group of ``proc`` (children included) and reap it."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(10)


def stop_cleanly(procs: dict[str, subprocess.Popen], log_dir: Path) -> None:
    """SIGTERM every process and assert each exits 0 within 30 s (showing its stderr's tail if not)."""
    for p in procs.values():
        p.send_signal(signal.SIGTERM)
    for name, p in procs.items():
        assert p.wait(30) == 0, (log_dir / f"{name}.err").read_text()[-2000:]


def fleet_pids(fleet: str) -> dict[int, str]:
    """Return pid -> command line of every running process of ``fleet`` (found by its flags via ps)."""
    out = subprocess.run(["ps", "-ww", "-eo", "pid=,stat=,args="], capture_output=True, text=True, check=True)
    pids = {}
    for line in out.stdout.splitlines():
        pid, stat, args = line.strip().split(None, 2)
        if f"--fleet {fleet}" in args and "octofleet" in args and not stat.startswith("Z"):
            pids[int(pid)] = args
    return pids


def service_pid(fleet: str, needle: str) -> int:
    """Return the pid of the fleet process whose command line contains ``needle`` (e.g. 'octofleet sim ')."""
    pids = [p for p, a in fleet_pids(fleet).items() if needle in a]
    assert pids, f"no process of fleet {fleet} matches {needle!r}"
    return pids[0]


def service_name(args: str) -> str:
    """Return the service a command line runs: ``sim``, ``up``, ``robot --name r1``..."""
    words = args.split("octofleet ", 1)[1].split()
    return f"robot --name {words[words.index('--name') + 1]}" if words[0] == "robot" else words[0]


def shm_names() -> set[str]:
    """Return the names in /dev/shm."""
    return {p.name for p in SHM.iterdir()} if SHM.is_dir() else set()


def wait_for(what: str, check: Callable[[], object], timeout_s: float, period_s: float = 0.2):
    """Return check()'s first truthy value; fail after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(period_s)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


def summary(stdout: Path) -> dict:
    """Return the run summary: the last stdout line of ``octofleet up``."""
    lines = stdout.read_text().strip().splitlines()
    assert lines, "up printed nothing on stdout"
    return json.loads(lines[-1])


def endpoint(runs: Path, fleet: str, proc: subprocess.Popen) -> str:
    """Return the endpoint ``up`` wrote to ``runs/<fleet>/endpoint`` (waits up to 30 s)."""
    path = runs / fleet / "endpoint"
    wait_for("the endpoint file", lambda: path.exists() or proc.poll() is not None, 30)
    return path.read_text().strip()


@contextlib.contextmanager
def bus_to(endpoint: str, **settings) -> Iterator[ZenohBus]:
    """A Zenoh session connected to ``endpoint``, closed on exit."""
    with ZenohBus(ZenohBusSettings(connect=(endpoint,), **settings)) as bus:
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

    def last_time(self) -> float | None:
        """Return the wall time of the latest message."""
        with self.lock:
            return self.msgs[-1][0] if self.msgs else None


# How long a status query may wait for its reply (s). A service answers between its steps (one lock): with
# sim, server, evaluator and two robots on 2 cores, replies took up to 8.1 s (server) and 2.8 s (evaluator)
# over 60 s of thesis-single; a dead service still gives None, only later.
QUERY_TIMEOUT_S = 10.0


def query_json(bus: ZenohBus, key: str, timeout_s: float = QUERY_TIMEOUT_S) -> dict | None:
    """Return the first JSON reply to a get on ``key``, or None."""
    for s in bus.get(key, timeout_s=timeout_s):
        with contextlib.suppress(ValueError):
            return json.loads(s.payload)
    return None


def metrics(bus: ZenohBus, fleet: str) -> dict | None:
    """Return the evaluator's metrics (``evaluator/status``), or None."""
    return query_json(bus, Keys(fleet).evaluator_status)


def server_status(bus: ZenohBus, fleet: str) -> dict | None:
    """Return the server's status (``server/status``), or None."""
    return query_json(bus, Keys(fleet).server_status)


def alive_event(bus: ZenohBus, key: str) -> threading.Event:
    """Return an event set once the liveliness token ``key`` is seen."""
    ev = threading.Event()
    bus.subscribe_liveliness(key, lambda k, alive: alive and ev.set())
    return ev
