"""Malformed payloads made from a valid message: one per reliability fault (NaN and Inf, wrong shapes and
types, truncated msgpack, oversize, unknown fields, a wrong schema version). Each is built on the wire
(msgpack), since a message's constructor refuses to make an invalid one."""

from __future__ import annotations

import math
from typing import Any

import msgpack
import numpy as np

from shared.messages import MAX_CLOUD_POINTS, MAX_DEPTH_SIDE_PX, MAX_ROBOTS, Message

FAULTS = ("nan", "inf", "wrong_shape", "wrong_type", "truncated", "oversize", "unknown_field",
          "wrong_version")


def raw(msg: Message) -> dict[str, Any]:
    """Return the message's wire map."""
    return msgpack.unpackb(msg.encode(), raw=False)


def pack(obj: Any) -> bytes:
    """Return ``obj`` as msgpack."""
    return msgpack.packb(obj, use_bin_type=True)


def _is_array(v: Any) -> bool:
    return isinstance(v, dict) and set(v) == {"shape", "data"}


def _fields(obj: dict) -> list[str]:
    return [k for k in obj if k not in ("v", "k")]


def _replace_first_float(obj: Any, value: Any) -> bool:
    """Replace the first float (depth first, in field order) inside ``obj`` by ``value``; True if done."""
    items = (
        [(k, obj[k]) for k in (_fields(obj) if "k" in obj else obj)]
        if isinstance(obj, dict) else list(enumerate(obj)) if isinstance(obj, list) else []
    )
    for k, v in items:
        if isinstance(v, float):
            obj[k] = value
            return True
        if _is_array(v) and len(v["data"]) >= 4:
            arr = np.frombuffer(v["data"], dtype="<f4").copy()
            arr[0] = value
            v["data"] = arr.tobytes()
            return True
        if isinstance(v, dict | list) and _replace_first_float(v, value):
            return True
    return False


def _non_finite(msg: Message, value: float) -> bytes | None:
    obj = raw(msg)
    return pack(obj) if _replace_first_float(obj, value) else None


def _wrong_shape(msg: Message) -> bytes:
    """An array with a wrong last axis, a vector of the wrong length, or a list where a map belongs."""
    obj = raw(msg)
    for name in _fields(obj):
        v = obj[name]
        if _is_array(v):
            n = math.prod(v["shape"])
            v["shape"] = [n] if len(v["shape"]) == 2 else [n, 1, 1]  # the wrong rank
            return pack(obj)
    for name in _fields(obj):
        if isinstance(obj[name], list) and obj[name]:
            obj[name] = obj[name][:-1]  # e.g. a pose of 2
            return pack(obj)
        if isinstance(obj[name], dict) and obj[name]:
            obj[name] = list(obj[name].values())  # a map became a list
            return pack(obj)
    return pack([obj[k] for k in obj])  # the message as a list, not a map


def _wrong_type(msg: Message) -> bytes:
    """A number (or the first field) replaced by a string; a bool in a numeric field."""
    obj = raw(msg)
    for name in _fields(obj):
        if isinstance(obj[name], int | float) and not isinstance(obj[name], bool):
            obj[name] = "1.0"
            return pack(obj)
    obj[_fields(obj)[0]] = True  # e.g. a robot name that is a bool
    return pack(obj)


def _oversize(msg: Message) -> bytes:
    """Over a size limit: too many cloud points, too big a depth image, too many robots, too long a text."""
    obj = raw(msg)
    kind = obj["k"]
    if kind == "cloud":
        hits = np.zeros((MAX_CLOUD_POINTS // 2 + 1, 3), "<f4")
        obj["hits"] = {"shape": list(hits.shape), "data": hits.tobytes()}
        obj["ends"] = dict(obj["hits"])
        return pack(obj)
    if kind == "depth":
        w = MAX_DEPTH_SIDE_PX + 1
        obj.update(width_px=w, height_px=1, ranges_m={"shape": [1, w], "data": bytes(4 * w)})
        return pack(obj)
    for name in ("goals", "robots"):
        if isinstance(obj.get(name), dict) and obj[name]:
            one = next(iter(obj[name].values()))
            obj[name] = {f"x{i}": one for i in range(MAX_ROBOTS + 1)}
            return pack(obj)
    for name in ("robot", "body_json"):
        if name in obj:
            obj[name] = "r" * 2_000_000 if name == "body_json" else "r" * 300
            return pack(obj)
    obj["min"] = [1e300] * 3  # no size limit left to break: a number beyond float32 range, then max < min
    return pack(obj)


def bad_payloads(msg: Message) -> dict[str, bytes]:
    """Return {fault: payload} for every fault of FAULTS that applies to ``msg`` (NaN needs a number)."""
    data = msg.encode()
    with_extra = raw(msg)
    with_extra["extra"] = 1
    version = raw(msg)
    version["v"] = 2
    out = {
        "nan": _non_finite(msg, float("nan")),
        "inf": _non_finite(msg, float("inf")),
        "wrong_shape": _wrong_shape(msg),
        "wrong_type": _wrong_type(msg),
        "truncated": data[: len(data) // 2],
        "oversize": _oversize(msg),
        "unknown_field": pack(with_extra),
        "wrong_version": pack(version),
    }
    return {k: v for k, v in out.items() if v is not None}
