"""Map queries are answered from the copies the server cycle made: at once, without reading the live map,
and refreshed once new frames were merged (the whole-map exports at most every WHOLE_MAP_PERIOD_S)."""

from __future__ import annotations

import numpy as np

from services.server.map_export import UNREAD_PERIODS, WHOLE_MAP_PERIOD_S, MapExport
from services.server.service import ServerService, build_server_core
from services.server.settings import ServerSettings
from shared.bus.keys import Keys
from shared.bus.memory import InMemoryNetwork
from shared.messages import CloudMsg, StateMsg

FLEET = "export-test"


def _scan(x_m: float) -> CloudMsg:
    """Return a frame of robot r1 seeing a wall 2 m ahead, from (x_m, 0)."""
    ys, zs = np.meshgrid(np.linspace(-1.0, 1.0, 21), np.linspace(0.05, 0.45, 9))
    hits = np.stack([np.full(ys.size, x_m + 2.0), ys.ravel(), zs.ravel()], axis=1).astype(np.float32)
    return CloudMsg("r1", 1, 0.0, (x_m, 0.0, 0.35), hits, np.zeros((0, 3), np.float32), (x_m, 0.0, 0.0))


def _server() -> tuple[ServerService, object, Keys]:
    net = InMemoryNetwork()
    area = {"area_min": (-5.0, -5.0, 0.0), "area_max": (5.0, 5.0, 0.5)}
    settings = ServerSettings(fleet=FLEET, input_workers=0, **area)
    server = ServerService(settings, net.endpoint("server"), build_server_core(settings))
    return server, net.endpoint("robot"), Keys(FLEET)


def _send(bus, keys: Keys, msg) -> None:
    bus.put(keys.robot_state("r1") if isinstance(msg, StateMsg) else keys.robot_cloud("r1"), msg.encode())


def _query(bus, key: str) -> bytes | None:
    replies = bus.get(key, timeout_s=1.0)
    return replies[0].payload if replies else None


def test_queries_get_the_cycle_copy_and_it_is_refreshed_after_new_frames():
    server, robot, keys = _server()
    state = StateMsg("r1", 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, "idle", None, 0)
    _send(robot, keys, state)
    _send(robot, keys, _scan(0.0))
    server.step(0.0)
    first_bt, first_2d = _query(robot, keys.server_map_bt), _query(robot, keys.server_map2d)
    assert first_bt == server.core.map.to_bt_bytes() and first_2d == server.map2d()

    _send(robot, keys, _scan(1.0))  # a new frame, merged by the next cycle
    server.step(1.0)
    assert _query(robot, keys.server_map2d) == server.map2d() != first_2d  # the 2D map: every cycle
    assert _query(robot, keys.server_map_bt) == first_bt  # the .bt: not before its period
    server.step(WHOLE_MAP_PERIOD_S + 0.5)
    fresh = _query(robot, keys.server_map_bt)
    assert fresh == server.core.map.to_bt_bytes() != first_bt
    status = server.status()["map_export"]
    assert status["bt"]["refreshes"] == 2 and status["map2d"]["refreshes"] == 2
    server.close()


def test_a_query_never_makes_the_export():
    calls = []
    export = MapExport({"bt": (lambda: calls.append(1) or b"bt", 5.0)})
    assert export.get("bt") is None  # before the first cycle: no map yet
    export.refresh(("map", 1), 0.0)
    assert [export.get("bt") for _ in range(10)] == [b"bt"] * 10 and len(calls) == 1
    export.refresh(("map", 1), 9.0)  # nothing changed: no new copy, however long ago
    export.refresh(("map", 2), 1.0)  # changed, but within the period
    assert len(calls) == 1
    export.refresh(("map", 2), 5.0)
    assert len(calls) == 2


def test_an_export_nobody_read_is_made_again_only_after_unread_periods():
    calls = []
    export = MapExport({"bt": (lambda: calls.append(1) or b"bt", 1.0)})
    export.refresh(("map", 1), 0.0)  # the first copy is made unasked
    export.refresh(("map", 2), 1.0)
    export.refresh(("map", 3), 2.0)
    assert len(calls) == 1  # the map changed, but no one read the copy
    assert export.get("bt") == b"bt"
    export.refresh(("map", 4), 3.0)
    assert len(calls) == 2  # read since: made again
    export.refresh(("map", 5), 4.0)
    assert len(calls) == 2
    export.refresh(("map", 6), 3.0 + UNREAD_PERIODS * 1.0)
    assert len(calls) == 3  # unread, but old enough: a first reader's copy stays recent
