"""FleetView from hand-made bus messages: root-frame poses and trails, root choice, liveliness, metrics,
boundary corners, rejects and writes; the settings."""

from __future__ import annotations

import json
import math
import threading

import pytest

from services.dashboard.fleet_view import FleetView
from services.dashboard.settings import DashboardSettings
from shared.bus.memory import InMemoryNetwork
from shared.messages import BoundaryMsg, GoalsMsg, ManualGoalMsg, MetricsMsg, StateMsg
from shared.settings import SettingsError

P = "octofleet/t"
# r1 starts at (-1, -4) facing north; r2 at (0, -4) facing north: in r1's frame r2 starts at (0, -1).
R1_START = (-1.0, -4.0, math.pi / 2)
R2_START = (0.0, -4.0, math.pi / 2)


@pytest.fixture
def net():
    """An in-memory network with the dashboard's view on one endpoint and a 'fleet' endpoint."""
    network = InMemoryNetwork()
    view = FleetView(network.endpoint("dash"), "t", trail_len=5, query_timeout_s=0.05)
    fleet = network.endpoint("fleet")
    yield view, fleet
    view.close()


def state(name, start, pose, goal=None, mode="server", stamp=1.0):
    """Return an encoded StateMsg."""
    return StateMsg(name, stamp, start, pose, 0.2, mode, goal, 0).encode()


def test_poses_goals_and_trails_are_in_the_root_frame(net):
    view, bus = net
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (1.0, 0.0, 0.0)))
    for x in (0.0, 0.5, 1.0):
        bus.put(f"{P}/robot/r2/state", state("r2", R2_START, (x, 0.0, 0.0), goal=(2.0, 0.0, 0.3)))
    r2 = view.robot("r2", trail=10)
    assert (r2["pose"]["x"], r2["pose"]["y"]) == pytest.approx((1.0, -1.0))
    assert r2["goal"] == pytest.approx({"x": 2.0, "y": -1.0, "z": 0.3})
    assert r2["trail"] == [[0.0, -1.0], [0.5, -1.0], [1.0, -1.0]]
    assert view.root_name() == "r1"


def test_trail_keeps_the_last_n_moves_only(net):
    view, bus = net
    for i in range(20):
        bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (i * 0.1, 0.0, 0.0)))
        bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (i * 0.1 + 0.001, 0.0, 0.0)))  # no move
    trail = view.robot("r1", trail=100)["trail"]
    assert len(trail) == 5 and trail[-1] == pytest.approx([1.9, 0.0])


def test_root_comes_from_the_server_status(net):
    view, bus = net
    bus.queryable(f"{P}/server/status", lambda k, p: json.dumps({"root": "r2", "robots": {}}).encode())
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    bus.put(f"{P}/robot/r2/state", state("r2", R2_START, (0.0, 0.0, 0.0)))
    assert view.root_name() == "r1"  # before any status: the first robot by name
    assert view.server_status()["root"] == "r2"
    r1 = view.robot("r1")
    assert view.root_name() == "r2"
    assert (r1["pose"]["x"], r1["pose"]["y"]) == pytest.approx((0.0, 1.0))


def test_a_robot_whose_token_vanishes_leaves_the_view(net):
    view, bus = net
    token = bus.declare_liveliness(f"{P}/alive/robot/r1")
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    assert view.robot("r1")["alive"] is True and view.alive()["robots"] == ["r1"]
    token.undeclare()
    assert view.robot("r1") is None and view.robot_names() == []


def test_metrics_feed_measures_and_history(net):
    view, bus = net
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    row = {"name": "r1", "path_length_m": 1.5, "lateral_stress": 0.1, "tangential_stress": 0.2}
    row["collisions"] = 0
    for t, pct in ((1.0, 5.0), (2.0, 9.0), (3.0, 12.5)):
        body = {"sim_s": t, "explored_percent": pct, "per_robot": [row]}
        bus.put(f"{P}/evaluator/metrics", MetricsMsg(t, json.dumps(body)).encode())
    assert view.history() == [[1.0, 5.0], [2.0, 9.0], [3.0, 12.5]]
    assert view.history(since_s=2.0) == [[2.0, 9.0], [3.0, 12.5]]
    assert view.robot("r1")["measures"] == {k: v for k, v in row.items() if k != "name"}
    bus.put(f"{P}/evaluator/metrics", MetricsMsg(0.5, json.dumps({"explored_percent": 1.0})).encode())
    assert view.history() == [[0.5, 1.0]]  # time went back: a new run


def test_history_is_thinned_to_max_points_keeping_the_last(net):
    view, bus = net
    for i in range(1001):
        msg = MetricsMsg(float(i), json.dumps({"explored_percent": i / 10}))
        bus.put(f"{P}/evaluator/metrics", msg.encode())
    thin = view.history(max_points=100)
    assert len(thin) <= 101 and thin[0] == [0.0, 0.0] and thin[-1] == [1000.0, 100.0]


def test_bad_messages_are_counted_not_raised(net):
    view, bus = net
    bus.put(f"{P}/robot/r1/state", b"\x00garbage")
    bus.put(f"{P}/evaluator/metrics", MetricsMsg(1.0, "[1, 2]").encode())
    bus.put(f"{P}/server/goals", b"")
    assert view.rejects.total == 3
    assert view.robot_names() == [] and view.metrics() is None


def test_a_state_naming_another_robot_than_its_key_is_refused_and_counted(net):
    """robot/r2/state must not carry r1's state (found by the decoder fuzz: the dashboard took it)."""
    view, bus = net
    bus.put(f"{P}/robot/r2/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    assert view.rejects.total == 1 and view.robot_names() == []
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    assert view.rejects.total == 1 and view.robot_names() == ["r1"]


def test_boundary_corners_are_in_the_root_frame(net):
    view, bus = net
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    # The configured area in the fleet frame (frame_pose identity), seen from r1's start.
    bus.put(f"{P}/server/boundary", BoundaryMsg((-5.0, -5.0, 0.0), (5.0, 5.0, 0.5)).encode())
    corners = view.boundary()["corners"]
    assert corners[0] == pytest.approx([-1.0, 4.0])  # fleet (-5, -5)
    assert corners[2] == pytest.approx([9.0, -6.0])  # fleet (5, 5)
    # An operator boundary: box in the root frame, frame_pose = the root's start.
    bus.put(f"{P}/server/boundary", BoundaryMsg((0.0, -1.0, 0.0), (2.0, 1.0, 0.5), R1_START).encode())
    assert view.boundary()["corners"][0] == pytest.approx([0.0, -1.0])


def test_goals_message_marks_manual_robots(net):
    view, bus = net
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    bus.put(f"{P}/server/goals", GoalsMsg(1, 1.0, {"r1": (1.0, 0.0, 0.2)}, ("r1",)).encode())
    assert view.robot("r1")["manual"] is True and view.manual() == ["r1"]


def test_writes_publish_ops_messages(net):
    view, bus = net
    seen = []
    bus.subscribe(f"{P}/ops/**", seen.append)
    assert view.send_goal("r1", (1.0, 2.0, 0.25)) is False  # not in view: nothing sent
    bus.put(f"{P}/robot/r1/state", state("r1", R1_START, (0.0, 0.0, 0.0)))
    assert view.send_goal("r1", (1.0, 2.0, 0.25)) is True
    assert view.send_goal("r1", None) is True
    view.set_boundary((0.0, 0.0, 0.0), (1.0, 1.0, 0.5))
    assert [s.key for s in seen] == [f"{P}/ops/goal/r1", f"{P}/ops/goal/r1", f"{P}/ops/boundary"]
    assert ManualGoalMsg.decode(seen[1].payload).goal is None


def test_queries_without_a_server_return_none(net):
    view, _ = net
    assert view.server_status() is None and view.map_bt() is None and view.map2d() is None


def test_concurrent_updates_and_reads_are_safe(net):
    view, bus = net
    errors = []

    def writer(name):
        try:
            start = (float(len(name)), 0.0, 0.0)
            for i in range(300):
                bus.put(f"{P}/robot/{name}/state", state(name, start, (i * 0.05, 0.0, 0.0)))
        except Exception as exc:
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(n,)) for n in ("r1", "r2", "r3")]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        for r in view.robots(trail=50):
            assert r["name"] in ("r1", "r2", "r3")
    for t in threads:
        t.join(timeout=30)
    assert errors == [] and view.robot_names() == ["r1", "r2", "r3"]


def test_settings_take_the_token_from_octofleet_token():
    s = DashboardSettings.load(env={"OCTOFLEET_TOKEN": "abc", "OCTOFLEET_DASHBOARD_PORT": "8123"})
    assert s.write_token() == "abc" and s.port == 8123 and s.host == "127.0.0.1"
    assert "abc" not in repr(s)
    assert DashboardSettings.load(env={}).write_token() is None
    assert DashboardSettings.load(env={"OCTOFLEET_TOKEN": ""}).write_token() is None


@pytest.mark.parametrize("bad", [{"port": 70000}, {"push_hz": 1.0}, {"fleet": "Bad"}, {"colour": "red"}])
def test_settings_reject_bad_values(bad):
    with pytest.raises(SettingsError):
        DashboardSettings.load(env={}, **bad)
