"""The Foxglove view: frames from state messages, paths, goals, and the map topics from the server's
replies."""

from __future__ import annotations

import json
import math

import msgpack
import numpy as np
import pytest

from services.recording.foxglove_view import (
    MAP,
    TOPIC_GOALS,
    TOPIC_GRID,
    TOPIC_OCCUPIED,
    TOPIC_ROBOTS,
    TOPIC_TF,
    WORLD,
    FoxgloveView,
    path_topic,
)
from shared.bus.keys import Keys
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.octomap_io import states_to_bt_bytes
from shared.messages import StateMsg

from .protobuf_wire import fields, frame_transforms, grid, point_cloud

KEYS = Keys("fl")
S = 1_000_000_000


class Collect:
    def __init__(self) -> None:
        self.out: list[tuple[str, str, bytes, int]] = []

    def __call__(self, topic, schema, data, t_ns) -> None:
        self.out.append((topic, schema.name, data, t_ns))

    def on(self, topic: str) -> list[tuple[str, str, bytes, int]]:
        return [o for o in self.out if o[0] == topic]


def _state(name, initial, pose, goal=None, stamp=1.0) -> bytes:
    return StateMsg(name, stamp, initial, pose, 0.2, "local", goal, -1).encode()


@pytest.fixture
def view() -> tuple[FoxgloveView, Collect]:
    sink = Collect()
    return FoxgloveView("fl", sink, path_period_s=1.0, path_step_m=0.05), sink


def test_a_state_message_places_the_robot_in_the_fleet_frame(view) -> None:
    v, sink = view
    v.on_put(KEYS.robot_state("r1"), _state("r1", (1.0, 2.0, math.pi / 2), (1.0, 0.0, 0.0)), 3 * S + 5)
    (tf,) = sink.on(TOPIC_TF)
    assert tf[1] == "foxglove.FrameTransforms" and tf[3] == 3 * S + 5
    (t,) = frame_transforms(tf[2])
    assert (t["parent"], t["child"], t["sec"], t["nsec"]) == (WORLD, "r1", 3, 5)
    assert t["x"] == pytest.approx(1.0) and t["y"] == pytest.approx(3.0)  # start ∘ own pose
    assert 2 * math.atan2(t["qz"], t["qw"]) == pytest.approx(math.pi / 2)
    assert sink.on(TOPIC_ROBOTS) and sink.on(path_topic("r1"))


def test_paths_grow_and_goals_follow_the_state(view) -> None:
    v, sink = view
    for k in range(5):
        v.on_put(KEYS.robot_state("r1"), _state("r1", (0.0, 0.0, 0.0), (0.1 * k, 0.0, 0.0), (2.0, 1.0, 0.25)),
                 int(k * 0.5 * S))
    paths = sink.on(path_topic("r1"))
    assert [p[3] for p in paths] == [0, S, 2 * S]  # every path_period_s, not every state
    assert len(fields(paths[-1][2])[3]) == 5  # five poses so far
    goals = sink.on(TOPIC_GOALS)
    assert len(goals) == 1 and b"goal/r1" in goals[0][2]  # published once: the goal did not change
    v.on_put(KEYS.robot_state("r1"), _state("r1", (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), None), 3 * S)
    assert len(sink.on(TOPIC_GOALS)) == 2  # the deletion
    before = len(sink.out)
    v.on_put(KEYS.robot_cloud("r1"), b"not a state", 4 * S)
    v.on_put(KEYS.robot_state("r1"), b"garbage", 4 * S)
    assert len(sink.out) == before  # nothing from either


def test_replies_give_the_map_frame_grid_and_occupied_voxels(view) -> None:
    v, sink = view
    v.on_put(KEYS.robot_state("r2"), _state("r2", (-1.0, 0.5, 0.3), (0.0, 0.0, 0.0)), 0)
    v.on_put(KEYS.robot_state("r1"), _state("r1", (4.0, 0.0, 0.0), (0.0, 0.0, 0.0)), 0)
    cells = np.full((6, 4), UNKNOWN, np.int8)
    cells[1, 2], cells[3, 0] = FREE, OCCUPIED
    map2d = msgpack.packb({"v": 1, "origin": [-1.0, -2.0], "res": 0.05, "shape": [6, 4],
                           "cells": cells.tobytes()})
    states = np.full((4, 4, 4), UNKNOWN, np.int8)
    states[1, 2, 3] = states[0, 0, 0] = OCCUPIED
    sink.out.clear()
    bt = states_to_bt_bytes(states, (0, 0, 0), 0.05)
    v.on_replies(5 * S, json.dumps({"root": "r2"}).encode(), map2d, bt)
    (tf,) = frame_transforms(sink.on(TOPIC_TF)[0][2])
    assert tf["child"] == MAP and tf["x"] == pytest.approx(-1.0) and tf["y"] == pytest.approx(0.5)
    g = grid(sink.on(TOPIC_GRID)[0][2])
    assert (g["frame_id"], g["column_count"], g["row_stride"], g["cell_stride"]) == (MAP, 6, 6, 1)
    occ = np.frombuffer(g["data"], np.int8).reshape(4, 6)  # rows along y
    assert occ[2, 1] == 0 and occ[0, 3] == 100 and (occ == -1).sum() == 22
    pc = point_cloud(sink.on(TOPIC_OCCUPIED)[0][2])
    pts = np.frombuffer(pc["data"], "<f4").reshape(-1, 3)
    assert pc["frame_id"] == MAP and pc["point_stride"] == 12
    assert sorted(map(tuple, np.round(pts / 0.05 - 0.5).astype(int))) == [(0, 0, 0), (1, 2, 3)]


def test_no_replies_and_no_robots_publish_nothing(view) -> None:
    v, sink = view
    v.on_replies(S, None, None, None)
    assert sink.out == []
