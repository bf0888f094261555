"""The validation spec: array wire form, every generic rejection rule, and fuzzing that decode only raises
MessageError."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shared.messages import (
    ALL_MESSAGES,
    ClockMsg,
    CloudMsg,
    CmdVelMsg,
    DepthMsg,
    GoalsMsg,
    JoinRequest,
    MessageError,
    OdomMsg,
    SlamMsg,
    StateMsg,
    TruthMsg,
)

from .samples import SAMPLES, cloud, mutated, pack, raw, reject


def test_arrays_travel_as_raw_float32_bytes():
    wire = raw(SAMPLES[0])
    assert wire["v"] == 1
    assert isinstance(wire["ranges_m"]["data"], bytes)
    assert wire["ranges_m"]["shape"] == [3, 4]
    assert len(wire["ranges_m"]["data"]) == 12 * 4
    back = DepthMsg.decode(SAMPLES[0].encode())
    assert back.ranges_m.dtype == np.float32
    assert not back.ranges_m.flags.writeable


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_rejects_non_finite_scalars(bad):
    reject(OdomMsg, mutated(SAMPLES[1], x=bad), "not finite")
    reject(ClockMsg, mutated(SAMPLES[4], sim_s=bad), "not finite")
    reject(StateMsg, mutated(SAMPLES[7], pose=[0.0, bad, 0.0]), "not finite")
    reject(GoalsMsg, mutated(SAMPLES[10], goals={"r1": [bad, 0.0, 0.0]}), "not finite")
    with pytest.raises(MessageError):
        OdomMsg("r1", 0.0, bad, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_rejects_non_finite_arrays(bad):
    hits = np.zeros((2, 3), np.float32)
    hits[1, 2] = bad
    wire = raw(cloud())
    wire["hits"] = {"shape": [2, 3], "data": hits.tobytes()}
    reject(CloudMsg, wire, "not finite")
    with pytest.raises(MessageError, match="not finite"):
        CloudMsg("r1", 0, 0.0, (0, 0, 0), hits, np.zeros((0, 3)), (0, 0, 0))


@pytest.mark.parametrize(
    ("array", "reason"),
    [
        ({"shape": [4, 3], "data": bytes(48)}, "does not match width_px"),
        ({"shape": [12], "data": bytes(48)}, "rank"),
        ({"shape": [3, 4], "data": bytes(47)}, "data size"),
        ({"shape": [3, -4], "data": bytes(48)}, "shape"),
        ({"shape": [3, True], "data": bytes(12)}, "shape"),
        ({"shape": [3, 4], "data": "x" * 48}, "data size"),
        ({"shape": [3, 4]}, "array map"),
        ([1.0] * 12, "array map"),
        ({"shape": [5000, 1], "data": bytes(20000)}, "too large"),
    ],
)
def test_rejects_bad_depth_arrays(array, reason):
    reject(DepthMsg, mutated(SAMPLES[0], ranges_m=array), reason)


@pytest.mark.parametrize(
    "data",
    [
        b"",
        b"\x85",
        SAMPLES[1].encode()[:-3],
        SAMPLES[5].encode()[:40],
        SAMPLES[1].encode() + b"\x00",
        b"\xc1",
    ],
)
def test_rejects_truncated_or_garbage(data):
    with pytest.raises(MessageError, match="not msgpack"):
        OdomMsg.decode(data)


def test_rejects_non_map_and_non_bytes():
    with pytest.raises(MessageError, match="not a map"):
        OdomMsg.decode(pack([1, 2, 3]))
    with pytest.raises(MessageError, match="not bytes"):
        OdomMsg.decode("a string")  # type: ignore[arg-type]


def test_rejects_unknown_and_missing_fields():
    reject(OdomMsg, mutated(SAMPLES[1], extra=1), "unknown field")
    wire = raw(SAMPLES[1])
    del wire["yaw"]
    reject(OdomMsg, wire, "missing field")


@pytest.mark.parametrize("version", [None, 0, 2, "1", 1.0, True])
def test_rejects_wrong_schema_version(version):
    wire = raw(SAMPLES[1])
    if version is None:
        del wire["v"]
        reject(OdomMsg, wire, "missing schema version")
    else:
        wire["v"] = version
        reject(OdomMsg, wire, "wrong schema version")


def test_rejects_wrong_kind():
    with pytest.raises(MessageError, match="wrong message kind"):
        SlamMsg.decode(SAMPLES[1].encode())
    with pytest.raises(MessageError):
        OdomMsg.decode(SAMPLES[2].encode())


@pytest.mark.parametrize("name", ["", "R1", "-x", "a" * 33, "a/b", 7, None, b"r1"])
def test_rejects_bad_robot_names(name):
    reject(OdomMsg, mutated(SAMPLES[1], robot=name), "robot name")
    reject(GoalsMsg, mutated(SAMPLES[10], manual=[name]), "")
    with pytest.raises(MessageError, match="robot name"):
        JoinRequest(name)  # type: ignore[arg-type]


def test_rejects_bad_goal_map_names():
    reject(GoalsMsg, mutated(SAMPLES[10], goals={"Bad": None}), "robot name")


def test_rejects_bool_as_number():
    reject(OdomMsg, mutated(SAMPLES[1], x=True), "not a number")
    reject(CloudMsg, mutated(cloud(), seq=False), "not an integer")
    reject(StateMsg, mutated(SAMPLES[7], goal=[True, 0.0, 0.0]), "not a number")
    reject(TruthMsg, mutated(SAMPLES[15], robots={"r1": [0.0] * 6 + [True]}), "not an integer")
    with pytest.raises(MessageError):
        CmdVelMsg("r1", 0.0, True, 0.0)  # type: ignore[arg-type]


def _decode_only_raises_message_error(data: bytes) -> None:
    for cls in ALL_MESSAGES:
        try:
            msg = cls.decode(data)
        except MessageError:
            continue
        assert isinstance(msg, cls)
        assert cls.decode(msg.encode()) == msg


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=512))
def test_fuzz_arbitrary_bytes(data):
    _decode_only_raises_message_error(data)


@st.composite
def _mutations(draw):
    data = bytearray(draw(st.sampled_from(SAMPLES)).encode())
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "truncate", "insert", "delete"]))
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[pos] ^= draw(st.integers(1, 255))
        elif op == "truncate":
            del data[pos:]
        elif op == "insert":
            data[pos:pos] = draw(st.binary(min_size=1, max_size=8))
        elif data:
            del data[pos : pos + draw(st.integers(1, 8))]
    return bytes(data)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutations())
def test_fuzz_mutated_valid_payloads(data):
    _decode_only_raises_message_error(data)


_leaf = (
    st.none()
    | st.booleans()
    | st.integers(-(2**63), 2**64 - 1)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=40)
    | st.binary(max_size=64)
)
_values = st.recursive(
    _leaf,
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=6),
    max_leaves=30,
)


@st.composite
def _structured(draw):
    msg = draw(st.sampled_from(SAMPLES))
    wire = raw(msg)
    for name in draw(st.lists(st.sampled_from(sorted(wire)), max_size=3)):
        wire[name] = draw(_values)
    if draw(st.booleans()):
        wire[draw(st.text(max_size=5))] = draw(_values)
    return pack(wire)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_structured())
def test_fuzz_structured_field_values(data):
    _decode_only_raises_message_error(data)
