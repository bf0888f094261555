"""Malformed input on every subscribed key of every service (reliability fault 5).

The real services of an episode (sim, robots r1 and r2, server, evaluator) and the dashboard's FleetView run
on one in-memory network, stepped by the sim clock (services.dashboard.harness.LocalFleet, composed like
``octofleet run``). An attacker endpoint on the same network puts, on each key, each fault of
tests/faults/payloads.py, twice. Every service that subscribes to the key must count both in its
RejectCounter, log the (key kind, reason) once, never raise, and still handle a valid message put right
after. The server's counts must show in ``server/status`` and all of them in the dashboard's
``/api/status``. One real-process check does the same over Zenoh against ``octofleet up``."""

from __future__ import annotations

import dataclasses
import json
import logging
import subprocess
import threading
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient

from services.dashboard.app import create_app
from services.dashboard.fleet_view import FleetView
from services.dashboard.harness import LocalFleet
from services.dashboard.settings import DashboardSettings
from services.process import SimClock
from shared.bus.keys import Keys, key_kind
from shared.bus.memory import InMemoryBus
from shared.messages import (
    BoundaryMsg,
    ClockMsg,
    CloudMsg,
    CmdVelMsg,
    DepthMsg,
    GoalsMsg,
    JoinRequest,
    ManualGoalMsg,
    Message,
    MetricsMsg,
    OdomMsg,
    RejectCounter,
    SlamMsg,
    StateMsg,
    TruthMsg,
    UnreachableMsg,
)

from ..services.fleet_helpers import (
    RTF,
    bus_to,
    endpoint,
    fleet_pids,
    kill_group,
    new_fleet,
    server_status,
    wait_for,
)
from ..services.fleet_helpers import start as start_octofleet
from ..services.fleet_helpers import summary as up_summary
from .payloads import FAULTS, bad_payloads

FLEET = "episode"
K = Keys(FLEET)


class LogLines(logging.Handler):
    """Collects the RejectCounter's 'rejected message on KEY: REASON' lines as (key kind, reason)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.pairs: Counter[tuple[str, str]] = Counter()

    def emit(self, record: logging.LogRecord) -> None:
        if record.msg.startswith("rejected message on") and len(record.args) >= 2:
            self.pairs[(key_kind(record.args[0]), record.args[1])] += 1


class RecordingView(FleetView):
    """The dashboard's FleetView, remembering every message it applied."""

    def __init__(self, *args, **kwargs) -> None:
        self.applied: list[Message] = []
        super().__init__(*args, **kwargs)

    def _on_state(self, key, msg):
        self.applied.append(msg)
        super()._on_state(key, msg)

    def _on_goals(self, key, msg):
        self.applied.append(msg)
        super()._on_goals(key, msg)

    def _on_boundary(self, key, msg):
        self.applied.append(msg)
        super()._on_boundary(key, msg)

    def _on_metrics(self, key, msg):
        self.applied.append(msg)
        super()._on_metrics(key, msg)


@dataclass
class Subscriber:
    """One service that listens on some keys: its reject counter and the messages it handled."""

    name: str
    rejects: RejectCounter
    handled: list[Message]


@dataclass
class World:
    """The running fleet, its subscribers by name, the attacker endpoint and valid payloads by key."""

    fleet: LocalFleet
    view: RecordingView
    attacker: InMemoryBus
    subs: dict[str, Subscriber]
    valid: dict[str, bytes]
    logs: LogLines

    def put(self, key: str, payload: bytes) -> None:
        """Put from the attacker, then let every service take it (one step of the fleet)."""
        with self.fleet.lock:
            self.attacker.put(key, payload)
        self.fleet.step()


def _record_handled(svc, method: str) -> list[Message]:
    """Wrap ``svc.<method>`` (its inbox handler) to remember each message it is given."""
    seen: list[Message] = []
    inner = getattr(svc, method)

    def wrapper(*args):
        seen.append(args[-1])
        return inner(*args)

    setattr(svc, method, wrapper)
    return seen


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    logs = LogLines()
    logging.getLogger().addHandler(logs)
    fleet = LocalFleet(robots=2, world="thesis-multi")
    view = RecordingView(fleet.bus, fleet.fleet)
    attacker = fleet.ep.sim.shell.bus.network.endpoint("attacker")
    latest: dict[str, bytes] = {}
    attacker.subscribe(f"{K.prefix}/**", lambda s: latest.__setitem__(s.key, s.payload))
    ep = fleet.ep
    r1, r2 = ep.robots
    subs = {
        "r1": Subscriber("r1", r1.shell.rejects, _record_handled(r1, "_handle")),
        "r2": Subscriber("r2", r2.shell.rejects, _record_handled(r2, "_handle")),
        "server": Subscriber("server", ep.server.shell.rejects, _record_handled(ep.server, "_handle")),
        "evaluator": Subscriber("evaluator", ep.evaluator.shell.rejects,
                                _record_handled(ep.evaluator, "_handle")),
        "sim": Subscriber("sim", ep.sim.shell.rejects, _record_handled(ep.sim, "_apply_cmd")),
        "dashboard": Subscriber("dashboard", view.rejects, view.applied),
    }
    fleet.step_for(6.0)  # robots joined the server; goals, boundary and metrics flowed
    b = ep.server.core.boundary()
    valid = {key: latest[key] for key in (
        K.sim_depth("r1"), K.sim_odom("r1"), K.sim_slam("r1"), K.server_goals, K.robot_state("r2"),
        K.server_boundary, K.robot_cloud("r1"), K.robot_cmd_vel("r1"), K.sim_truth, K.evaluator_metrics)}
    valid[K.robot_unreachable("r1")] = UnreachableMsg("r1", fleet.sim_s, (40.0, 40.0, 0.2)).encode()
    valid[K.ops_boundary] = BoundaryMsg(b.box.lo, b.box.hi).encode()
    valid[K.ops_goal("r1")] = ManualGoalMsg("r1", None).encode()
    try:
        yield World(fleet, view, attacker, subs, valid, logs)
    finally:
        logging.getLogger().removeHandler(logs)
        attacker.close()
        view.close()
        fleet.close()


# key -> (message class, the subscribers that must reject a bad payload on it)
KEYS: dict[str, tuple[type[Message], tuple[str, ...]]] = {
    K.sim_depth("r1"): (DepthMsg, ("r1",)),
    K.sim_odom("r1"): (OdomMsg, ("r1",)),
    K.sim_slam("r1"): (SlamMsg, ("r1",)),
    K.server_goals: (GoalsMsg, ("r1", "r2", "evaluator", "dashboard")),
    K.robot_state("r2"): (StateMsg, ("r1", "r2", "server", "evaluator", "dashboard")),
    K.server_boundary: (BoundaryMsg, ("r1", "r2", "dashboard")),
    K.robot_cloud("r1"): (CloudMsg, ("server", "evaluator")),
    K.robot_unreachable("r1"): (UnreachableMsg, ("server",)),
    K.ops_boundary: (BoundaryMsg, ("server",)),
    K.ops_goal("r1"): (ManualGoalMsg, ("server",)),
    K.robot_cmd_vel("r1"): (CmdVelMsg, ("sim",)),
    K.sim_truth: (TruthMsg, ("evaluator",)),
    K.evaluator_metrics: (MetricsMsg, ("dashboard",)),
}
CASES = [(key, fault) for key in KEYS for fault in FAULTS]


def _case_id(case) -> str:
    key, fault = case
    return f"{key_kind(key).removeprefix('octofleet/*/')}-{fault}"


def _valid_with_float(world: World, key: str) -> Message:
    """The valid message for ``key``, with a number to spoil where it has none (a manual goal of None)."""
    cls = KEYS[key][0]
    if cls is ManualGoalMsg:
        return ManualGoalMsg("r1", (0.5, 0.5, 0.2))
    return cls.decode(world.valid[key])


def _totals(world: World, names) -> dict[str, int]:
    return {n: world.subs[n].rejects.total for n in names}


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_bad_payload_is_rejected_counted_and_the_service_goes_on(world: World, case) -> None:
    key, fault = case
    cls, names = KEYS[key]
    payloads = bad_payloads(_valid_with_float(world, key))
    if fault not in payloads:
        pytest.skip(f"{cls.__name__} has no number to make {fault}")
    before = _totals(world, names)
    handled_before = {n: len(world.subs[n].handled) for n in names}
    world.put(key, payloads[fault])
    world.put(key, payloads[fault])
    after = _totals(world, names)
    assert {n: after[n] - before[n] for n in names} == {n: 2 for n in names}, (fault, key)
    valid = cls.decode(world.valid[key])
    world.put(key, world.valid[key])
    for n in names:
        new = world.subs[n].handled[handled_before[n]:]
        assert any(m == valid for m in new), f"{n} did not handle a valid {cls.__name__} after {fault}"
        assert world.subs[n].rejects.total == after[n], f"{n} rejected the valid message"
    assert not world.fleet.ep.sim.shell.bus.network.callback_errors


UNKNOWN_ROBOT = {
    "robot/*/cloud at the server": (K.robot_cloud("ghost"), "server",
                                    lambda w: CloudMsg.decode(w.valid[K.robot_cloud("r1")])),
    "robot/*/unreachable at the server": (K.robot_unreachable("ghost"), "server",
                                          lambda w: UnreachableMsg("ghost", 1.0, (1.0, 1.0, 0.2))),
    "ops/goal/* at the server": (K.ops_goal("ghost"), "server",
                                 lambda w: ManualGoalMsg("ghost", (1, 1, 0.2))),
    "robot/*/cmd_vel at the sim": (K.robot_cmd_vel("ghost"), "sim",
                                   lambda w: CmdVelMsg("ghost", 1.0, 0.3, 0)),
    "sim/r1/depth naming another robot": (K.sim_depth("r1"), "r1",
                                          lambda w: DepthMsg.decode(w.valid[K.sim_depth("r1")])),
    "sim/r1/odom naming another robot": (K.sim_odom("r1"), "r1", lambda w: OdomMsg("r2", 1, 0, 0, 0, 0, 0)),
}


def _as_ghost(msg: Message) -> Message:
    """The same message naming robot ``ghost`` (an unknown one), when it names a robot."""
    if getattr(msg, "robot", None) == "r1":
        return dataclasses.replace(msg, robot="ghost")
    return msg


@pytest.mark.parametrize("case", sorted(UNKNOWN_ROBOT))
def test_a_message_from_an_unknown_robot_is_counted(world: World, case: str) -> None:
    key, name, make = UNKNOWN_ROBOT[case]
    msg = _as_ghost(make(world))
    sub = world.subs[name]
    before = _robot_rejects(sub, key)
    world.put(key, msg.encode())
    world.put(key, msg.encode())
    assert _robot_rejects(sub, key) - before == 2, sub.rejects.snapshot()


def _robot_rejects(sub, key: str) -> int:
    """Rejections for naming the wrong robot: unknown to the service, or not the one the key is for."""
    counts = sub.rejects.snapshot().get(key_kind(key), {})
    return counts.get("unknown robot", 0) + counts.get("robot name does not match key", 0)


@pytest.mark.parametrize("name", ["server", "evaluator"])
def test_a_cloud_naming_another_robot_than_its_key_is_counted(world: World, name: str) -> None:
    msg = dataclasses.replace(CloudMsg.decode(world.valid[K.robot_cloud("r1")]), robot="r2")
    sub = world.subs[name]
    before = sub.rejects.total
    world.put(K.robot_cloud("r1"), msg.encode())
    assert sub.rejects.total == before + 1


def test_a_wrong_size_depth_frame_and_a_huge_boundary_do_not_break_the_service(world: World) -> None:
    """Both decode (they are valid messages) but would fail or exhaust memory inside a step."""
    r1, server = world.subs["r1"], world.subs["server"]
    world.put(K.sim_depth("r1"), DepthMsg("r1", 1.0, 4, 3, np.ones((3, 4))).encode())
    assert r1.rejects.snapshot()[key_kind(K.sim_depth("r1"))]["depth: size does not match the sensor"] >= 1
    world.put(K.ops_boundary, BoundaryMsg((-1e6, -1e6, 0.0), (1e6, 1e6, 0.5)).encode())
    assert server.rejects.snapshot()[key_kind(K.ops_boundary)]["boundary: too large"] >= 1
    world.fleet.step_for(1.0)
    assert world.fleet.ep.server.core.area_root is None or world.fleet.ep.server.core.area_root.hi[0] < 1e5


def test_a_bad_join_query_is_counted_and_joins_still_work(world: World) -> None:
    sim = world.subs["sim"]
    for payload in (b"\xc1", JoinRequest("r1").encode()[:-2], b"\x80"):
        assert world.attacker.get(K.sim_join, payload) == []
    assert sim.rejects.snapshot()[key_kind(K.sim_join)] and sum(
        sim.rejects.snapshot()[key_kind(K.sim_join)].values()) >= 3
    [reply] = world.attacker.get(K.sim_join, JoinRequest("r1").encode())
    assert b"join_reply" in reply.payload


def test_a_bad_clock_is_counted_and_the_clock_goes_on() -> None:
    """``sim/clock`` is read by SimClock in every process (robot, server, evaluator)."""
    bus = InMemoryBus()
    clock = SimClock(bus, FLEET)
    try:
        good = ClockMsg(2.0)
        for payload in bad_payloads(good).values():
            bus.put(K.sim_clock, payload)
        assert clock.rejected == len(bad_payloads(good)) and clock.now_s is None
        bus.put(K.sim_clock, good.encode())
        assert clock.wait_newer(None, 1.0) == 2.0
    finally:
        clock.close()
        bus.close()


def test_every_reject_is_logged_once_and_shows_in_the_status_routes(world: World, figures) -> None:
    """After all of the above: one log line per (service, key kind, reason); the counts in server/status
    and the dashboard's /api/status are the services' own; the fleet still explores."""
    for key in KEYS:  # so that this test stands alone too (run after the others it adds to their counts)
        world.put(key, world.valid[key][:-1])
    counts: Counter[tuple[str, str]] = Counter()
    for sub in world.subs.values():
        for kind, reasons in sub.rejects.snapshot().items():
            for reason in reasons:
                counts[(kind, reason)] += 1  # each service logs its own first time
    assert counts and world.logs.pairs == counts
    [reply] = world.fleet.bus.get(K.server_status)
    assert json.loads(reply.payload)["rejected"] == world.subs["server"].rejects.snapshot()
    world.fleet.step_for(2.0)  # the evaluator publishes its metrics (with its counts) again
    with TestClient(create_app(DashboardSettings(fleet=FLEET), world.view)) as client:
        body = client.get("/api/status").json()
    assert body["rejected"]["server"] == world.subs["server"].rejects.snapshot()
    assert body["rejected"]["dashboard"] == world.subs["dashboard"].rejects.snapshot()
    assert body["rejected"]["evaluator"] is not None and sum(
        sum(r.values()) for r in body["rejected"]["evaluator"].values()) > 0
    seq, explored = world.fleet.ep.server.seq, world.fleet.ep.evaluator.explored_pct
    world.fleet.step_for(10.0)
    assert world.fleet.ep.server.seq > seq and world.fleet.ep.evaluator.explored_pct > explored
    figures(rejected={n: s.rejects.total for n, s in world.subs.items()},
            log_lines=sum(world.logs.pairs.values()), reasons=len(counts))


# --- over Zenoh, against real processes --------------------------------------------------------------

GARBAGE: list[tuple[Callable[[Keys], str], bytes]] = [
    (lambda k: k.robot_cloud("r1"), b"\x92\x01\x02"),  # a msgpack list, not a map
    (lambda k: k.robot_state("r2"), bad_payloads(StateMsg("r2", 1.0, (0, 0, 0), (0, 0, 0), 0.0, "local",
                                                          None, 0))["nan"]),
    (lambda k: k.ops_boundary, BoundaryMsg((-1e6, -1e6, 0.0), (1e6, 1e6, 0.5)).encode()),
    (lambda k: k.ops_goal("ghost"), ManualGoalMsg("ghost", (1.0, 1.0, 0.2)).encode()),
    (lambda k: k.robot_unreachable("r1"), b"\xde\xad\xbe\xef"),
]


# The Zenoh test's waits before up's end add up to 185 s; this keeps it under 480 s, inside pytest's 600 s.
# --max-sim-s 600 ends up within 150 s at --rtf 4 even if the fleet never finishes.
UP_FINISH_S = 290


@pytest.mark.slow
def test_garbage_over_zenoh_is_counted_by_the_server_and_the_fleet_finishes(tmp_path: Path, figures) -> None:
    fleet, runs = new_fleet(), tmp_path / "runs"
    keys = Keys(fleet)
    up = start_octofleet(["up", "--world", "thesis-single", "--robots", "3", "--no-dashboard",
                          "--exit-when-done", "--rtf", RTF, "--fleet", fleet, "--runs-dir", str(runs),
                          "--max-sim-s", "600"], tmp_path / "up")
    try:
        hub = endpoint(runs, fleet, up)
        with bus_to(hub) as bus:
            wait_for("the server coordinating r1 and r2",
                     lambda: (s := server_status(bus, fleet)) and {"r1", "r2"} <= set(s["robots"]), 120)
            stop = threading.Event()

            def flood() -> None:  # keep putting garbage (as an attacker would) until the server counted it
                while not stop.wait(0.05):
                    for make_key, payload in GARBAGE:
                        bus.put(make_key(keys), payload)

            t = threading.Thread(target=flood, daemon=True)
            t.start()
            try:
                status = wait_for("every kind of garbage counted in server/status", lambda: (
                    (s := server_status(bus, fleet)) and len(s["rejected"]) >= len(GARBAGE) and s), 30)
            finally:
                stop.set()
                t.join(5)
            rejected = status["rejected"]
            assert rejected["octofleet/*/ops/boundary"] == {"boundary: too large": rejected[
                "octofleet/*/ops/boundary"]["boundary: too large"]}
            assert "unknown robot" in rejected["octofleet/*/ops/goal/*"]
            assert "not a map" in rejected["octofleet/*/robot/*/cloud"]
        assert up.wait(UP_FINISH_S) == 0, (tmp_path / "up.err").read_text()[-3000:]
    except subprocess.TimeoutExpired:
        pytest.fail(f"up did not finish within {UP_FINISH_S} s")
    finally:
        kill_group(up)
    s = up_summary(tmp_path / "up.out")
    assert s["done_reason"] == "no_goals" and s["explored_percent"] >= 95.0, s
    assert not fleet_pids(fleet)
    figures(rejected=rejected, explored_final=s["explored_percent"], time_to_explore_s=s["sim_s"])

