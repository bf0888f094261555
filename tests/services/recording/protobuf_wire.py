"""A minimal protobuf wire-format reader for the tests (the project does not depend on protobuf): enough to
read foxglove-sdk's FrameTransforms, Grid and PointCloud messages field by field."""

from __future__ import annotations

import struct


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    shift = value = 0
    while True:
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            return value, i


def fields(buf: bytes) -> dict[int, list]:
    """Return {field number: [values]}: ints (varint, fixed32 as uint32), doubles (fixed64), bytes."""
    out: dict[int, list] = {}
    i = 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(buf, i)
        elif wire == 1:
            value = struct.unpack_from("<d", buf, i)[0]
            i += 8
        elif wire == 2:
            n, i = _varint(buf, i)
            value = bytes(buf[i : i + n])
            i += n
        elif wire == 5:
            value = struct.unpack_from("<I", buf, i)[0]
            i += 4
        else:
            raise ValueError(f"wire type {wire}")
        out.setdefault(number, []).append(value)
    return out


def frame_transforms(buf: bytes) -> list[dict]:
    """Decode a foxglove FrameTransforms message: parent, child, x, y, z and the quaternion of each."""
    out = []
    for raw in fields(buf).get(1, []):
        f = fields(raw)
        t = fields(f.get(4, [b""])[0])
        q = fields(f.get(5, [b""])[0])
        stamp = fields(f.get(1, [b""])[0])
        out.append({
            "sec": stamp.get(1, [0])[0], "nsec": stamp.get(2, [0])[0],
            "parent": f.get(2, [b""])[0].decode(), "child": f.get(3, [b""])[0].decode(),
            "x": t.get(1, [0.0])[0], "y": t.get(2, [0.0])[0], "z": t.get(3, [0.0])[0],
            "qx": q.get(1, [0.0])[0], "qy": q.get(2, [0.0])[0],
            "qz": q.get(3, [0.0])[0], "qw": q.get(4, [0.0])[0],
        })
    return out


def grid(buf: bytes) -> dict:
    """Decode the fields of a foxglove Grid the tests look at."""
    f = fields(buf)
    return {"frame_id": f.get(2, [b""])[0].decode(), "column_count": f.get(4, [0])[0],
            "row_stride": f.get(6, [0])[0], "cell_stride": f.get(7, [0])[0], "data": f.get(9, [b""])[0]}


def point_cloud(buf: bytes) -> dict:
    """Decode the fields of a foxglove PointCloud the tests look at."""
    f = fields(buf)
    return {"frame_id": f.get(2, [b""])[0].decode(), "point_stride": f.get(4, [0])[0],
            "data": f.get(6, [b""])[0]}
