"""Wire messages: round trips, every rejection rule, and fuzzing that decode only raises MessageError."""

from __future__ import annotations

import logging

import msgpack
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shared.bus.base import Sample
from shared.geometry import Pose2D
from shared.messages import (
    ALL_MESSAGES,
    MAX_CLOUD_POINTS,
    BoundaryMsg,
    ClockMsg,
    CloudMsg,
    CmdVelMsg,
    DepthMsg,
    GoalsMsg,
    JoinReply,
    JoinRequest,
    ManualGoalMsg,
    MessageError,
    MetricsMsg,
    OdomMsg,
    RejectCounter,
    RobotTruth,
    SlamMsg,
    StateMsg,
    TruthMsg,
    UnreachableMsg,
    decode_or_count,
)


def _cloud(n_hits: int = 5, n_ends: int = 3) -> CloudMsg:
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
    _cloud(),
    _cloud(0, 0),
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
]


def _raw(msg) -> dict:
    """The decoded msgpack map of a message."""
    return msgpack.unpackb(msg.encode(), raw=False)


def _pack(obj) -> bytes:
    return msgpack.packb(obj, use_bin_type=True)


def test_every_message_type_has_a_sample():
    assert {type(m) for m in SAMPLES} == set(ALL_MESSAGES)


@pytest.mark.parametrize("msg", SAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip(msg):
    data = msg.encode()
    back = type(msg).decode(data)
    assert back == msg
    assert back.encode() == data


def test_arrays_travel_as_raw_float32_bytes():
    raw = _raw(SAMPLES[0])
    assert raw["v"] == 1
    assert isinstance(raw["ranges_m"]["data"], bytes)
    assert raw["ranges_m"]["shape"] == [3, 4]
    assert len(raw["ranges_m"]["data"]) == 12 * 4
    back = DepthMsg.decode(SAMPLES[0].encode())
    assert back.ranges_m.dtype == np.float32
    assert not back.ranges_m.flags.writeable


def test_constructor_normalises_types():
    s = SAMPLES[8]
    assert s.initial_pose == (1.0, 2.0, 3.0)
    assert TruthMsg.decode(SAMPLES[15].encode()).robots["r2"] == RobotTruth(0, 0, 0, 0, 0, 0, 3)
    assert GoalsMsg.decode(SAMPLES[10].encode()).manual == ("r1",)
    assert BoundaryMsg((0, 0, 0), (1, 1, 1)).to_aabb().hi == (1.0, 1.0, 1.0)


def test_cloud_limit_is_inclusive():
    half = MAX_CLOUD_POINTS // 2
    msg = _cloud(half, MAX_CLOUD_POINTS - half)
    assert CloudMsg.decode(msg.encode()) == msg


def _reject(cls, raw: dict, reason_part: str) -> None:
    with pytest.raises(MessageError) as info:
        cls.decode(_pack(raw))
    assert reason_part in info.value.reason


def _mutated(msg, **changes) -> dict:
    raw = _raw(msg)
    raw.update(changes)
    return raw


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_rejects_non_finite_scalars(bad):
    _reject(OdomMsg, _mutated(SAMPLES[1], x=bad), "not finite")
    _reject(ClockMsg, _mutated(SAMPLES[4], sim_s=bad), "not finite")
    _reject(StateMsg, _mutated(SAMPLES[7], pose=[0.0, bad, 0.0]), "not finite")
    _reject(GoalsMsg, _mutated(SAMPLES[10], goals={"r1": [bad, 0.0, 0.0]}), "not finite")
    with pytest.raises(MessageError):
        OdomMsg("r1", 0.0, bad, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_rejects_non_finite_arrays(bad):
    hits = np.zeros((2, 3), np.float32)
    hits[1, 2] = bad
    raw = _raw(_cloud())
    raw["hits"] = {"shape": [2, 3], "data": hits.tobytes()}
    _reject(CloudMsg, raw, "not finite")
    with pytest.raises(MessageError, match="not finite"):
        CloudMsg("r1", 0, 0.0, (0, 0, 0), hits, np.zeros((0, 3)), (0, 0, 0))


def test_rejects_negative_depth():
    ranges = -np.ones((3, 4), np.float32)
    _reject(DepthMsg, _mutated(SAMPLES[0], ranges_m={"shape": [3, 4], "data": ranges.tobytes()}), "negative")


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
    _reject(DepthMsg, _mutated(SAMPLES[0], ranges_m=array), reason)


def test_rejects_wrong_cloud_columns():
    raw = _raw(_cloud())
    raw["ends"] = {"shape": [2, 2], "data": bytes(16)}
    _reject(CloudMsg, raw, "shape")


def test_rejects_oversize_cloud():
    half = MAX_CLOUD_POINTS // 2
    raw = _raw(_cloud(half, 1))
    raw["ends"] = {"shape": [half + 1, 3], "data": bytes((half + 1) * 12)}
    _reject(CloudMsg, raw, "too many points")
    with pytest.raises(MessageError, match="too many points"):
        _cloud(half + 1, half)


def test_rejects_oversize_depth():
    with pytest.raises(MessageError, match="too many pixels"):
        DepthMsg("r1", 0.0, 2000, 1001, np.zeros((1001, 2000), np.float32))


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
        OdomMsg.decode(_pack([1, 2, 3]))
    with pytest.raises(MessageError, match="not bytes"):
        OdomMsg.decode("a string")  # type: ignore[arg-type]


def test_rejects_unknown_and_missing_fields():
    _reject(OdomMsg, _mutated(SAMPLES[1], extra=1), "unknown field")
    raw = _raw(SAMPLES[1])
    del raw["yaw"]
    _reject(OdomMsg, raw, "missing field")


@pytest.mark.parametrize("version", [None, 0, 2, "1", 1.0, True])
def test_rejects_wrong_schema_version(version):
    raw = _raw(SAMPLES[1])
    if version is None:
        del raw["v"]
        _reject(OdomMsg, raw, "missing schema version")
    else:
        raw["v"] = version
        _reject(OdomMsg, raw, "wrong schema version")


def test_rejects_wrong_kind():
    with pytest.raises(MessageError, match="wrong message kind"):
        SlamMsg.decode(SAMPLES[1].encode())
    with pytest.raises(MessageError):
        OdomMsg.decode(SAMPLES[2].encode())


@pytest.mark.parametrize("name", ["", "R1", "-x", "a" * 33, "a/b", 7, None, b"r1"])
def test_rejects_bad_robot_names(name):
    _reject(OdomMsg, _mutated(SAMPLES[1], robot=name), "robot name")
    _reject(GoalsMsg, _mutated(SAMPLES[10], manual=[name]), "")
    with pytest.raises(MessageError, match="robot name"):
        JoinRequest(name)  # type: ignore[arg-type]


def test_rejects_bad_goal_map_names():
    _reject(GoalsMsg, _mutated(SAMPLES[10], goals={"Bad": None}), "robot name")


def test_rejects_bool_as_number():
    _reject(OdomMsg, _mutated(SAMPLES[1], x=True), "not a number")
    _reject(CloudMsg, _mutated(_cloud(), seq=False), "not an integer")
    _reject(StateMsg, _mutated(SAMPLES[7], goal=[True, 0.0, 0.0]), "not a number")
    _reject(TruthMsg, _mutated(SAMPLES[15], robots={"r1": [0.0] * 6 + [True]}), "not an integer")
    with pytest.raises(MessageError):
        CmdVelMsg("r1", 0.0, True, 0.0)  # type: ignore[arg-type]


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
    _reject(cls, _mutated(SAMPLES[sample], **changes), reason)


def test_messages_are_frozen():
    with pytest.raises(AttributeError):
        SAMPLES[1].x = 3.0  # type: ignore[misc]


def test_reject_counter_and_decode_or_count(caplog):
    counter = RejectCounter()
    good = Sample("octofleet/f/robot/r1/state", SAMPLES[7].encode())
    assert decode_or_count(StateMsg, good, counter) == SAMPLES[7]
    with caplog.at_level(logging.WARNING, logger="shared.messages"):
        for name in ("r1", "r2", "r3"):
            assert (
                decode_or_count(StateMsg, Sample(f"octofleet/f/robot/{name}/state", b"\xc1"), counter) is None
            )
        assert decode_or_count(StateMsg, Sample("octofleet/f/robot/r1/state", _pack([])), counter) is None
    assert counter.snapshot() == {
        "octofleet/*/robot/*/state": {"not a map": 1, "not msgpack (or truncated)": 3},
    }
    assert counter.total == 4
    assert len([r for r in caplog.records if "rejected message" in r.message]) == 2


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
    raw = _raw(msg)
    for name in draw(st.lists(st.sampled_from(sorted(raw)), max_size=3)):
        raw[name] = draw(_values)
    if draw(st.booleans()):
        raw[draw(st.text(max_size=5))] = draw(_values)
    return _pack(raw)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_structured())
def test_fuzz_structured_field_values(data):
    _decode_only_raises_message_error(data)
