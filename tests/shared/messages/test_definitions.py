"""The message kinds: round trips, the pinned wire bytes, each kind's own limits and value rules."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from shared.messages import (
    ALL_MESSAGES,
    MAX_CLOUD_POINTS,
    BoundaryMsg,
    ClockMsg,
    CloudMsg,
    DepthMsg,
    GoalsMsg,
    JoinReply,
    JoinRequest,
    MessageError,
    OdomMsg,
    RobotTruth,
    StateMsg,
    TruthMsg,
)

from .samples import SAMPLES, cloud, mutated, raw, reject

# sha256 of each sample's encoding (index into SAMPLES); SAMPLES[5] holds random points, so it is left out.
WIRE_SHA256 = {
    0: "7f2406849b3e7e2c85433a79cd11aa9c5f81e236c84ef41be5e3fd436edee9e9",
    1: "62193bdd5b8eb1fb66e23df91375f418e7986ecaaabc98367777dd96caa93840",
    2: "72eb85800ab0f34a5e74baae8f7e1739e832c5dfc372c85bb51b1c8366506223",
    3: "00a8cd07a0a5a7cc51d8072421773d72de6162e108e920e98922b60fff4cd64f",
    4: "9027c979e3ed3f040e2d85639419ce1da1b06585623a4116da1bcdd04050b1da",
    6: "2b98b7e04cb8460ed3e85d6117140e35d4105eadeeaeb7df5f0adf36f537670e",
    7: "3aa2cb685ee8ecf8a64fe14d429425d22227982ee3461f966f6d4fa28ab742a9",
    8: "44c78576e3973ab4210d4282447525a11a6117be478775d13c09b4a64ee0b9b3",
    9: "0aa96305513eec686097156e09a7c53ea6dcddf30068377843cbec660140d615",
    10: "8ce9abdb68b8ffc56f074725fc3b2daed4ad399c994a72193378b56413db1fa2",
    11: "fe912253132e32046317df0f1828e6a5dbf8866ea125599891d11b283ee096e8",
    12: "ef144ecdb9dbc532e92b91f90950d9d1d72b497c83e321b3770224e43315f0ef",
    13: "f06ae6de08f64a250dd02fb162e2c82df99c366cb7e25b985558c6ed08b01225",
    14: "69b2ba678fe20a55df9a2b9700862642ae9bde6087ebe07d6be6727980bc7da4",
    15: "2440aa64299f19fcbe3c85537912f3cf700f7a5a02b6676583f0f6db3a7656db",
    16: "8eeae38e91e9344f05512935b7dea5a5b55bc619365a30bc1c3948adf2a9d90b",
    17: "87052d40c0eceea4e476bd4a5d9794d54f4b6f9e68d28f6a2e77d553c67ccc16",
    18: "eeb64efe6b8480b245a559a4bd1b8227dc40f8c81b195b3383cdc5f7a062bec5",
    19: "42be1e35bec4af2940b7cef017bce457ba56cd23d24b073a65802d87e4cf3586",
    20: "73f1d29ca85b04faa1f661af93db1e99bc04d848e3d96f87da4923e21271238e",
}


def test_every_message_type_has_a_sample():
    assert {type(m) for m in SAMPLES} == set(ALL_MESSAGES)


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip(msg):
    data = msg.encode()
    back = type(msg).decode(data)
    assert back == msg
    assert back.encode() == data


def test_wire_bytes_are_pinned():
    assert ClockMsg(123.25).encode().hex() == "83a17601a16ba5636c6f636ba573696d5f73cb405ed00000000000"
    assert JoinRequest("r9").encode().hex() == "83a17601a16bac6a6f696e5f72657175657374a5726f626f74a27239"
    assert {i: hashlib.sha256(SAMPLES[i].encode()).hexdigest() for i in WIRE_SHA256} == WIRE_SHA256


def test_constructor_normalises_types():
    s = SAMPLES[8]
    assert s.initial_pose == (1.0, 2.0, 3.0)
    assert TruthMsg.decode(SAMPLES[15].encode()).robots["r2"] == RobotTruth(0, 0, 0, 0, 0, 0, 3)
    assert GoalsMsg.decode(SAMPLES[10].encode()).manual == ("r1",)
    assert BoundaryMsg((0, 0, 0), (1, 1, 1)).to_aabb().hi == (1.0, 1.0, 1.0)


def test_cloud_limit_is_inclusive():
    half = MAX_CLOUD_POINTS // 2
    msg = cloud(half, MAX_CLOUD_POINTS - half)
    assert CloudMsg.decode(msg.encode()) == msg


def test_rejects_negative_depth():
    ranges = -np.ones((3, 4), np.float32)
    reject(DepthMsg, mutated(SAMPLES[0], ranges_m={"shape": [3, 4], "data": ranges.tobytes()}), "negative")


def test_rejects_wrong_cloud_columns():
    wire = raw(cloud())
    wire["ends"] = {"shape": [2, 2], "data": bytes(16)}
    reject(CloudMsg, wire, "shape")


def test_rejects_oversize_cloud():
    half = MAX_CLOUD_POINTS // 2
    wire = raw(cloud(half, 1))
    wire["ends"] = {"shape": [half + 1, 3], "data": bytes((half + 1) * 12)}
    reject(CloudMsg, wire, "too many points")
    with pytest.raises(MessageError, match="too many points"):
        cloud(half + 1, half)


def test_rejects_oversize_depth():
    with pytest.raises(MessageError, match="too many pixels"):
        DepthMsg("r1", 0.0, 2000, 1001, np.zeros((1001, 2000), np.float32))


@pytest.mark.parametrize(
    ("cls", "sample", "changes", "reason"),
    [
        (OdomMsg, 1, {"x": "1.0"}, "not a number"),
        (OdomMsg, 1, {"stamp_s": -1.0}, "below minimum"),
        (CloudMsg, 5, {"seq": 1.0}, "not an integer"),
        (CloudMsg, 5, {"seq": -1}, "out of range"),
        (CloudMsg, 5, {"origin": [0.0, 0.0]}, "vector of 3"),
        (CloudMsg, 5, {"pose": {"x": 0}}, "vector of 3"),
        (StateMsg, 7, {"mode": "flying"}, "not one of"),
        (StateMsg, 7, {"mode": 1}, "not a string"),
        (StateMsg, 7, {"last_cloud_seq": -2}, "out of range"),
        (StateMsg, 7, {"waiting_on": "R 2!"}, "invalid robot name"),
        (StateMsg, 7, {"waiting_on": "r" * 40}, "too long"),
        (GoalsMsg, 10, {"done": 1}, "not a bool"),
        (GoalsMsg, 10, {"manual": ["r1", "r1"]}, "duplicate"),
        (GoalsMsg, 10, {"manual": ["r3"]}, "without a goal"),
        (GoalsMsg, 10, {"manual": "r1"}, "not a list"),
        (GoalsMsg, 10, {"goals": [1]}, "not a map"),
        (GoalsMsg, 10, {"goals": {f"r{i}": None for i in range(65)}}, "too many robots"),
        (BoundaryMsg, 12, {"max": [-5.0, 30.0, 3.0]}, "max must exceed min"),
        (TruthMsg, 15, {"robots": {"r1": [0.0] * 6}}, "truth record"),
        (JoinReply, 17, {"reason": "x" * 300}, "too long"),
        (JoinReply, 17, {"ok": "yes"}, "not a bool"),
    ],
)
def test_rejects_wrong_values(cls, sample, changes, reason):
    reject(cls, mutated(SAMPLES[sample], **changes), reason)


def test_messages_are_frozen():
    with pytest.raises(AttributeError):
        SAMPLES[1].x = 3.0  # type: ignore[misc]
