"""The dashboard shows each robot's merge state (initial poses unknown): unmerged, merged, withdrawn."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from services.dashboard.fleet_view import FleetView
from shared.bus.memory import InMemoryNetwork
from shared.messages import FramesMsg, StateMsg

P = "octofleet/t"
R1_START = (-1.0, -4.0, math.pi / 2)
R2_TRUE = (0.0, -4.0, math.pi / 2)
STATIC = Path(__file__).resolve().parents[3] / "services" / "dashboard" / "static"


@pytest.fixture
def net():
    network = InMemoryNetwork()
    view = FleetView(network.endpoint("dash"), "t", trail_len=5, query_timeout_s=0.05)
    yield view, network.endpoint("fleet")
    view.close()


def _frames(r2_state: str, r2_start) -> bytes:
    accepted = 12.0 if r2_state == "merged" else -1.0
    return FramesMsg(13.0, {"r1": "known", "r2": r2_state}, {"r1": R1_START, "r2": r2_start},
                     {"r1": 0.0, "r2": accepted}, {"r1": 0, "r2": int(r2_state == "withdrawn")}).encode()


def test_each_robot_shows_its_merge_state_and_a_merged_one_sits_where_the_server_placed_it(net) -> None:
    view, bus = net
    r1 = StateMsg("r1", 1.0, R1_START, (0.0, 0.0, 0.0), 0.0, "server", None, 0)
    r2 = StateMsg("r2", 1.0, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0), 0.0, "local", None, 0, frame_known=False)
    bus.put(f"{P}/robot/r1/state", r1.encode())
    bus.put(f"{P}/robot/r2/state", r2.encode())
    assert {r["name"]: r["merge"] for r in view.robots()} == {"r1": "known", "r2": "known"}  # no frames yet
    bus.put(f"{P}/server/frames", _frames("unmerged", None))
    assert {r["name"]: r["merge"] for r in view.robots()} == {"r1": "known", "r2": "unmerged"}
    bus.put(f"{P}/server/frames", _frames("merged", R2_TRUE))
    r2 = view.robot("r2")
    assert r2["merge"] == "merged"
    # r2's own (1, 0) is 1 m north of its true start: (0, -3) in the world, (1, 0) in r1's frame.
    assert (r2["pose"]["x"], r2["pose"]["y"]) == pytest.approx((1.0, -1.0))
    bus.put(f"{P}/server/frames", _frames("withdrawn", None))
    assert view.robot("r2")["merge"] == "withdrawn"


def test_the_robot_table_has_a_merge_column() -> None:
    assert ">merge</th>" in (STATIC / "index.html").read_text()
    assert 'r.merge || "known"' in (STATIC / "app.js").read_text()
