"""What a recording's channels are called and how they are described.

* **Bus channels** carry the fleet's puts exactly as they travelled: topic = the bus key, message encoding
  ``msgpack``, schema ``octofleet.<kind>/<version>`` (``jsonschema``: the msgpack map's fields), channel
  metadata ``octofleet.bus = put``.
* **Reply channels** carry the server's query replies, sampled in time (``server/status`` JSON,
  ``server/map2d`` msgpack, ``server/map.bt`` OctoMap bytes): channel metadata ``octofleet.bus = reply``.
* **Foxglove channels** (topics starting with ``/``) carry foxglove-sdk's protobuf messages with the schemas
  foxglove-sdk exposes: ``octofleet.bus = foxglove``.
"""

from __future__ import annotations

import dataclasses
import json
from functools import lru_cache

import msgpack

from shared.bus.keyexpr import key_exprs_intersect
from shared.bus.keys import Keys
from shared.messages import ALL_MESSAGES, SCHEMA_VERSION

PUT, REPLY, FOXGLOVE = "put", "reply", "foxglove"
BUS_META = "octofleet.bus"  # channel metadata key: put, reply or foxglove
FORMAT = "octofleet-recording/1"
META_START = "octofleet"  # metadata record written first: what the run was
META_END = "octofleet.end"  # metadata record written last: where it ended

_CLASSES = {cls.KIND: cls for cls in ALL_MESSAGES}


def _put_kinds(keys: Keys) -> list[tuple[str, str]]:
    """Return (key expression, message kind) of every put key of the fleet."""
    return [
        (keys.robot_state("*"), "state"),
        (keys.robot_cloud("*"), "cloud"),
        (keys.robot_unreachable("*"), "unreachable"),
        (keys.robot_cmd_vel("*"), "cmd_vel"),
        (keys.robot_join("*"), "join_request"),
        (keys.sim_depth("*"), "depth"),
        (keys.sim_odom("*"), "odom"),
        (keys.sim_slam("*"), "slam"),
        (keys.sim_clock, "clock"),
        (keys.sim_truth, "truth"),
        (keys.server_goals, "goals"),
        (keys.server_boundary, "boundary"),
        (keys.ops_boundary, "boundary"),
        (keys.ops_goal("*"), "manual_goal"),
        (keys.evaluator_metrics, "metrics"),
    ]


@lru_cache(maxsize=4096)
def put_kind(fleet: str, key: str) -> str:
    """Return the message kind travelling on ``key`` (``unknown`` for a key outside the key table)."""
    for expr, kind in _put_kinds(Keys(fleet)):
        if key_exprs_intersect(expr, key):
            return kind
    return "unknown"


def sniff_kind(payload: bytes) -> str:
    """Return the ``k`` field of a msgpack message, or ``unknown``."""
    try:
        obj = msgpack.unpackb(payload, raw=False)
    except Exception:  # not msgpack: recorded all the same
        return "unknown"
    kind = obj.get("k") if isinstance(obj, dict) else None
    return kind if isinstance(kind, str) and kind in _CLASSES else "unknown"


def schema_name(kind: str) -> str:
    """Return the versioned schema name of a message kind, e.g. ``octofleet.state/1``."""
    return f"octofleet.{kind}/{SCHEMA_VERSION}"


@lru_cache(maxsize=64)
def message_schema(kind: str) -> bytes:
    """Return a JSON Schema describing the msgpack map of one message kind."""
    cls = _CLASSES.get(kind)
    props: dict[str, dict] = {"v": {"const": SCHEMA_VERSION}, "k": {"const": kind}}
    if cls is None:
        return json.dumps({"title": schema_name(kind), "description": "an unrecognised payload"}).encode()
    for f in dataclasses.fields(cls):
        props[f.name] = {"description": f"{f.type}; arrays travel as {{shape, data: float32 LE bytes}}"}
    body = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": schema_name(kind),
        "description": (cls.__doc__ or "").strip().splitlines()[0] + " (msgpack map)",
        "type": "object",
        "properties": props,
        "required": list(props),
    }
    return json.dumps(body).encode()


# Reply channels: key attribute of Keys -> (schema name, schema encoding, message encoding).
REPLY_KINDS = {
    "server_status": ("octofleet.server_status/1", "", "json"),
    "server_map2d": ("octofleet.map2d/1", "", "msgpack"),
    "server_map_bt": ("octofleet.octomap_bt/1", "", "octomap.bt"),
    "server_map_voxels": ("octofleet.map_voxels/1", "", "msgpack"),
}
