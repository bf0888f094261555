"""``octofleet up --foxglove-port P --record FILE``: a Foxglove WebSocket client sees the advertised
channels, a robot's pose and a map message while the fleet runs; the recording written at the same time
is complete and scores."""

from __future__ import annotations

import json
import math
import struct
import time
from pathlib import Path

import numpy as np
import pytest
from websockets.sync.client import connect

from services.bus.zenoh_bus import free_tcp_port
from services.recording.mcap_file import RecordingReader
from services.recording.score import score_recording

from ..fleet_helpers import kill_group, new_fleet, start, summary, wait_for
from .protobuf_wire import frame_transforms, grid

pytestmark = pytest.mark.slow

# foxglove-sdk 0.30's server speaks foxglove.sdk.v1, the successor of foxglove.websocket.v1 (same framing:
# serverInfo, advertise, subscribe; binary message data = opcode 1, uint32 subscription id, uint64 time).
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
WANTED = {"/tf": "foxglove.FrameTransforms", "/map/grid": "foxglove.Grid",
          "/map/occupied": "foxglove.PointCloud", "/robots": "foxglove.SceneUpdate",
          "/goals": "foxglove.SceneUpdate"}
SUBSCRIBE = ((1, "/tf"), (2, "/map/grid"))  # (subscription id, topic)
# Sim seconds the fleet runs: at rtf 2 at least 20 s wall, time for the client to connect and hear a pose
# and a map (it connects as soon as the Foxglove server is up, before the robots start).
MAX_SIM_S = "40"
CLIENT_S = 240  # connecting and hearing a pose and a map: at most this long, wall


def _connect(port: int):
    def attempt():
        try:
            return connect(f"ws://127.0.0.1:{port}", subprotocols=SUBPROTOCOLS, open_timeout=3)
        except OSError:
            return None

    return wait_for("the Foxglove server", attempt, 120, 0.5)


def _listen(ws) -> tuple[dict[str, dict], dict[str, bytes]]:
    """Advertise, subscribe to /tf and /map/grid, and return (channels by topic, first payload by topic)."""
    channels: dict[str, dict] = {}
    got: dict[str, bytes] = {}
    subscribed: dict[int, str] = {}
    deadline = time.monotonic() + CLIENT_S
    while time.monotonic() < deadline and not ({"/tf", "/map/grid"} <= set(got)):
        frame = ws.recv(timeout=max(0.1, deadline - time.monotonic()))
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
                subs = [{"id": sid, "channelId": channels[t]["id"]} for sid, t in SUBSCRIBE
                        if t in channels and sid not in subscribed]
                if subs:
                    ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    subscribed.update({s["id"]: dict(SUBSCRIBE)[s["id"]] for s in subs})
            continue
        assert frame[0] == 1, f"binary opcode {frame[0]}"
        sub_id, _stamp = struct.unpack_from("<IQ", frame, 1)
        topic = subscribed[sub_id]
        if topic == "/tf" and not any(t["child"] == "r1" for t in frame_transforms(frame[13:])):
            continue  # the map frame's transform; wait for the robot's
        if topic == "/map/grid" and not (np.frombuffer(grid(frame[13:])["data"], np.int8) == 0).any():
            continue  # a map from before the first scan is in (all unknown): wait for one with free cells
        got.setdefault(topic, bytes(frame[13:]))
    return channels, got


def test_live_foxglove_channels_while_the_fleet_runs(tmp_path: Path) -> None:
    fleet, runs, port = new_fleet(), tmp_path / "runs", free_tcp_port()
    record = tmp_path / "up.mcap"
    proc = start(["up", "--world", "thesis-single", "--robots", "1", "--no-dashboard", "--rtf", "2",
                  "--fleet", fleet, "--runs-dir", str(runs), "--max-sim-s", MAX_SIM_S, "--exit-when-done",
                  "--foxglove-port", str(port), "--record", str(record)], tmp_path / "up")
    try:
        with _connect(port) as ws:
            assert ws.subprotocol in SUBPROTOCOLS
            info = json.loads(ws.recv(timeout=30))
            assert info["op"] == "serverInfo"
            channels, got = _listen(ws)
        for topic, schema in WANTED.items():
            assert channels[topic]["schemaName"] == schema and channels[topic]["encoding"] == "protobuf"
        assert {"/tf", "/map/grid"} <= set(got), f"no data on {set(channels) - set(got)}"
        (pose,) = [t for t in frame_transforms(got["/tf"]) if t["child"] == "r1"]
        assert pose["parent"] == "world" and math.isfinite(pose["x"]) and math.isfinite(pose["y"])
        assert pose["qw"] ** 2 + pose["qz"] ** 2 == pytest.approx(1.0)
        g = grid(got["/map/grid"])
        cells = np.frombuffer(g["data"], np.int8)
        assert g["frame_id"] == "map" and g["column_count"] > 0 and cells.size % g["row_stride"] == 0
        assert set(np.unique(cells)) <= {-1, 0, 100} and (cells == 0).any()
        proc.wait(300)
    finally:
        kill_group(proc)
    err = (tmp_path / "up.err").read_text()
    assert proc.returncode == 0, err[-3000:]
    ran = summary(tmp_path / "up.out")
    rec = RecordingReader(record)
    assert rec.start["origin"] == "up" and rec.end["done_reason"] == ran["done_reason"]
    scored = score_recording(str(record))
    assert (scored["world"], scored["robots"], scored["sim_s"], scored["done_reason"]) == (
        ran["world"], ran["robots"], ran["sim_s"], ran["done_reason"])
    assert scored["explored_percent"] == pytest.approx(ran["explored_percent"], abs=2.0)
    topics = {m.topic for m in rec.messages()}
    assert {"/tf", "/map/grid", f"octofleet/{fleet}/robot/r1/state", f"octofleet/{fleet}/sim/clock"} <= topics
