"""Access control: deploy/zenoh-acl/zenohd-secure.json5 on a real Zenoh router (the router of
eclipse-zenoh's Python package, tests/faults/zenoh_router.py: no zenohd binary here) with a users file made
by the test. A monitor session (user ``monitor``, may only listen) records what the router delivers.

* Without credentials, or with a wrong password, a session cannot open a link (client mode) or reaches
  nothing (peer mode): it cannot inject goals or boundaries.
* With a robot's credentials, a session may publish under its own key space only: not goals, not
  boundaries, not manual goals, not another robot's state.
* Only the server's user delivers goals; only the dashboard's user delivers manual goals and boundaries.

Negative checks are ordered: after a refused put, the same session puts on a key it may use, and once that
arrives the refused one would have arrived before it (one link, in order)."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from services.bus.zenoh_bus import free_tcp_port
from shared.bus.keys import Keys
from shared.messages import BoundaryMsg, GoalsMsg, ManualGoalMsg, StateMsg

from ..services.fleet_helpers import kill_group, wait_for

HERE = Path(__file__).resolve().parent
CONFIG = HERE.parents[1] / "deploy" / "zenoh-acl" / "zenohd-secure.json5"
USERS = {"sim": "pw-sim", "server": "pw-server", "evaluator": "pw-eval", "dashboard": "pw-dash",
         "monitor": "pw-mon", "r1": "pw-r1", "r2": "pw-r2"}
K = Keys("acl")
GOALS = GoalsMsg(1, 1.0, {"r1": (1.0, 1.0, 0.2)}).encode()
BOUNDARY = BoundaryMsg((-1.0, -1.0, 0.0), (1.0, 1.0, 0.5)).encode()
MANUAL = ManualGoalMsg("r1", (1.0, 1.0, 0.2)).encode()


def _state(robot: str) -> bytes:
    return StateMsg(robot, 1.0, (0, 0, 0), (0, 0, 0), 0.0, "local", None, 0).encode()


def _config(endpoint: str, user: str | None, password: str | None, mode: str = "client") -> zenoh.Config:
    conf = zenoh.Config()
    entries = {"mode": mode, "connect/endpoints": [endpoint], "scouting/multicast/enabled": False,
               "transport/shared_memory/enabled": False, "listen/endpoints": []}
    if user is not None:
        entries["transport/auth/usrpwd"] = {"user": user, "password": password}
    for key, value in entries.items():
        conf.insert_json5(key, json.dumps(value))
    return conf


class Monitor:
    """Records (key, payload) of everything the router delivers under octofleet/**."""

    def __init__(self, session: zenoh.Session) -> None:
        self.seen: list[tuple[str, bytes]] = []
        self.lock = threading.Lock()
        self.sub = session.declare_subscriber("octofleet/**", self._on)

    def _on(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.seen.append((str(sample.key_expr), sample.payload.to_bytes()))

    def got(self, key: str, payload: bytes) -> bool:
        with self.lock:
            return (key, payload) in self.seen


@pytest.fixture(scope="module")
def router(tmp_path_factory) -> Iterator[str]:
    tmp = tmp_path_factory.mktemp("acl")
    users = tmp / "users.txt"
    users.write_text("".join(f"{u}:{p}\n" for u, p in USERS.items()))
    endpoint = f"tcp/127.0.0.1:{free_tcp_port()}"
    out = (tmp / "router.out").open("w")
    proc = subprocess.Popen(
        [sys.executable, str(HERE / "zenoh_router.py"), "--config", str(CONFIG), "--listen", endpoint,
         "--set", f"transport/auth/usrpwd/dictionary_file={json.dumps(str(users))}"],
        stdout=out, stderr=(tmp / "router.err").open("w"), start_new_session=True)
    try:
        wait_for("the router", lambda: "ready" in (tmp / "router.out").read_text() or proc.poll() is not None,
                 30)
        assert proc.poll() is None, (tmp / "router.err").read_text()
        yield endpoint
    finally:
        kill_group(proc)


@pytest.fixture(scope="module")
def monitor(router: str) -> Iterator[Monitor]:
    with zenoh.open(_config(router, "monitor", USERS["monitor"])) as session:
        m = Monitor(session)
        time.sleep(0.5)  # the subscription reaches the router
        yield m


def _attempt(router: str, monitor: Monitor, user: str | None, password: str | None,
             puts: list[tuple[str, bytes]], control: tuple[str, bytes] | None, mode: str = "client") -> dict:
    """Open a session as ``user``, put each (key, payload) then ``control``; return {key: delivered}."""
    try:
        session = zenoh.open(_config(router, user, password, mode))
    except zenoh.ZError:
        return {"open": False}
    with session:
        time.sleep(0.3)
        for key, payload in puts:
            session.put(key, payload)
        if control is not None:
            session.put(*control)
            wait_for(f"{user}'s own put delivered", lambda: monitor.got(*control), 5, 0.05)
        else:
            time.sleep(1.0)
    return {"open": True, **{key: monitor.got(key, payload) for key, payload in puts}}


ATTACKS = [(K.server_goals, GOALS), (K.ops_boundary, BOUNDARY), (K.ops_goal("r1"), MANUAL)]


@pytest.mark.parametrize("mode", ["client", "peer"])
@pytest.mark.parametrize("password", [None, "wrong"], ids=["no-credentials", "wrong-password"])
def test_no_credentials_no_goals_or_boundaries(router, monitor, mode: str, password: str | None) -> None:
    user = None if password is None else "server"
    out = _attempt(router, monitor, user, password, ATTACKS, None, mode)
    assert not any(v for k, v in out.items() if k != "open"), out
    if mode == "client":
        assert out == {"open": False}, "a client without valid credentials opened a session"


def test_a_robot_publishes_only_under_its_own_key_space(router, monitor) -> None:
    own = (K.robot_state("r1"), _state("r1"))
    puts = [*ATTACKS, (K.robot_state("r2"), _state("r2")), (K.robot_cloud("r2"), b"x")]
    out = _attempt(router, monitor, "r1", USERS["r1"], puts, own)
    assert out["open"] and not any(v for k, v in out.items() if k != "open"), out
    assert monitor.got(*own)


def test_only_the_server_publishes_goals(router, monitor) -> None:
    goals = (K.server_goals, GoalsMsg(2, 2.0, {"r1": None}).encode())
    out = _attempt(router, monitor, "server", USERS["server"], [(K.ops_boundary, BOUNDARY)], goals)
    assert out == {"open": True, K.ops_boundary: False}
    assert monitor.got(*goals)
    out = _attempt(router, monitor, "evaluator", USERS["evaluator"], [(K.server_goals, GOALS)],
                   (K.evaluator_metrics, b"{}"))
    assert out == {"open": True, K.server_goals: False}


def test_only_the_dashboard_publishes_manual_goals_and_boundaries(router, monitor) -> None:
    boundary = (K.ops_boundary, BoundaryMsg((-2.0, -2.0, 0.0), (2.0, 2.0, 0.5)).encode())
    out = _attempt(router, monitor, "dashboard", USERS["dashboard"],
                   [(K.ops_goal("r2"), ManualGoalMsg("r2", None).encode()), (K.server_goals, GOALS)],
                   boundary)
    assert out == {"open": True, K.ops_goal("r2"): True, K.server_goals: False}
    assert monitor.got(*boundary)


def test_a_service_bus_logs_in_with_its_credentials(router, monitor) -> None:
    """The services' own ZenohBus (settings user/password, flag --zenoh-user) passes the router's login."""
    from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings

    settings = ZenohBusSettings(mode="client", listen=(), connect=(router,), user="r1", password=USERS["r1"])
    with ZenohBus(settings) as bus:
        payload = _state("r1")
        wait_for("r1's state through the secure router", lambda: _put_and_seen(bus, monitor, payload), 20)


def _put_and_seen(bus, monitor: Monitor, payload: bytes) -> bool:
    bus.put(K.robot_state("r1"), payload)
    time.sleep(0.2)
    return monitor.got(K.robot_state("r1"), payload)
