"""One sample of every message kind (some kinds twice) and helpers to mutate and re-pack their wire maps."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest

from shared.geometry import Pose2D
from shared.messages import (
    BoundaryMsg,
    ClockMsg,
    CloudMsg,
    CmdVelMsg,
    DepthMsg,
    FramesMsg,
    GoalsMsg,
    JoinReply,
    JoinRequest,
    ManualGoalMsg,
    MessageError,
    MetricsMsg,
    OdomMsg,
    RobotTruth,
    SlamMsg,
    StateMsg,
    TruthMsg,
    UnreachableMsg,
)


def cloud(n_hits: int = 5, n_ends: int = 3) -> CloudMsg:
    """A cloud of random hits and ends (seeded)."""
    rng = np.random.default_rng(0)
    return CloudMsg(
        "r1",
        7,
        12.5,
        (0.1, 0.2, 0.3),
        rng.normal(size=(n_hits, 3)),
        rng.normal(size=(n_ends, 3)),
        (1, 2, 0.5),
    )


SAMPLES = [
    DepthMsg("r1", 1.5, 4, 3, np.arange(12, dtype=np.float32).reshape(3, 4)),
    OdomMsg("r1", 2.0, 1.0, -2.0, 0.3, 0.5, -0.1),
    SlamMsg("r2", 2.0, 1.0, -2.0, 3.1),
    CmdVelMsg("r-3", 0.0, 0.4, 0.2),
    ClockMsg(123.25),
    cloud(),
    cloud(0, 0),
    StateMsg("r1", 3.0, (0.0, 0.0, 0.0), (1.0, 2.0, 0.1), 0.3, "server", (4.0, 5.0, 0.5), 12),
    StateMsg("r1", 3.0, Pose2D(1, 2, 3), Pose2D(), 0.0, "idle", None, -1),
    UnreachableMsg("r1", 4.0, (1.0, 1.0, 0.0)),
    GoalsMsg(3, 5.0, {"r1": (1.0, 2.0, 0.0), "r2": None}, ["r1"], False),
    GoalsMsg(0, 0.0, {}),
    BoundaryMsg((-1.0, -2.0, 0.0), (10.0, 20.0, 3.0)),
    ManualGoalMsg("r1", (1.0, 2.0, 0.0)),
    ManualGoalMsg("r1", None),
    TruthMsg(9.0, {"r1": RobotTruth(1, 2, 0.1, 0.5, 0.0, 0.1, 0), "r2": (0, 0, 0, 0, 0, 0, 3)}),
    JoinRequest("r9"),
    JoinReply("r9", True, 2, (1.0, 0.0, 1.57), (-5.0, -5.0, 0.0), (5.0, 5.0, 0.5), ""),
    JoinReply("r9", False, -1, (0.0, 0.0, 0.0), reason="fleet full"),
    MetricsMsg(12.5, '{"explored_percent": 42.0}'),
    StateMsg("r2", 3.0, (0.0, 0.0, 0.0), (1.0, 2.0, 0.1), 0.0, "server", (4.0, 5.0, 0.5), 1, waiting_on="r1"),
    FramesMsg(7.0, {"r1": "known", "r2": "unmerged"}, {"r1": (1.0, 2.0, 0.5), "r2": None},
              {"r1": 0.0, "r2": -1.0}, {"r1": 0, "r2": 1}),
]


def raw(msg) -> dict:
    """The decoded msgpack map of a message."""
    return msgpack.unpackb(msg.encode(), raw=False)


def pack(obj) -> bytes:
    """Pack ``obj`` as the messages do."""
    return msgpack.packb(obj, use_bin_type=True)


def reject(cls, wire: dict, reason_part: str) -> None:
    """Assert that decoding ``wire`` as ``cls`` raises a MessageError whose reason has ``reason_part``."""
    with pytest.raises(MessageError) as info:
        cls.decode(pack(wire))
    assert reason_part in info.value.reason


def mutated(msg, **changes) -> dict:
    """The wire map of ``msg`` with some fields replaced."""
    wire = raw(msg)
    wire.update(changes)
    return wire
