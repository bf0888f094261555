"""The occupied voxels of an OctoMap ``.bt`` file: the reader beside octomap_io.py's writer.

It walks ``writeBinaryNode``'s pre-order stream the way ``shared/mapping/octomap_io.py`` writes it: two
bytes per inner node, two bits per child (00 unknown, 01 free leaf, 10 occupied leaf, 11 inner node), child
``i`` at +1 in x for bit 0 of ``i``, in y for bit 1, in z for bit 2; depth 16, key offset 32768. A pruned
occupied leaf above the voxel level stands for the whole cube of voxels under it.
"""

from __future__ import annotations

import numba
import numpy as np

from shared.mapping.octomap_io import INNER_NODE, KEY_OFFSET, OCCUPIED_LEAF, TREE_DEPTH

MAX_POINTS = 2_000_000  # a larger expansion of pruned leaves is refused (a 100 x 100 x 10 m solid block)


class BtError(ValueError):
    """The bytes are not an OctoMap binary tree as the server writes it."""


def parse_header(raw: bytes) -> tuple[float, int, bytes]:
    """Return (resolution in m, tree size, the node stream) of a .bt file. Raises BtError."""
    head, sep, data = raw.partition(b"\ndata\n")
    if not sep or not head.startswith(b"# Octomap OcTree binary file"):
        raise BtError("not an OctoMap binary file")
    fields = {}
    for line in head.decode("ascii", "replace").splitlines():
        if line and not line.startswith("#"):
            key, _, value = line.partition(" ")
            fields[key] = value.strip()
    if fields.get("id") != "OcTree":
        raise BtError(f"tree id {fields.get('id')!r}, not OcTree")
    try:
        res, size = float(fields["res"]), int(fields["size"])
    except (KeyError, ValueError) as exc:
        raise BtError(f"bad header: {exc}") from None
    if not res > 0:
        raise BtError(f"resolution {res}")
    return res, size, data


def occupied_centres(raw: bytes) -> tuple[np.ndarray, float]:
    """Return the (N, 3) float32 centres of the occupied voxels of a .bt file and its resolution (m)."""
    res, size, data = parse_header(raw)
    if size == 0 or not data:
        return np.zeros((0, 3), dtype=np.float32), res
    stream = np.frombuffer(data, dtype=np.uint8)
    levels, keys, ok = _occupied_leaves(stream)
    if not ok:
        raise BtError("the node stream ends early")
    n = int(np.sum(np.left_shift(np.ones_like(levels, dtype=np.int64), 3 * levels)))
    if n > MAX_POINTS:
        raise BtError(f"{n} occupied voxels, over {MAX_POINTS}")
    voxel_keys = _expand(levels, keys)
    return ((voxel_keys - KEY_OFFSET + 0.5) * res).astype(np.float32), res


@numba.njit(cache=True)
def _occupied_leaves(stream):
    """Return the level (0 = voxel) and lowest voxel key of every occupied leaf, and False if truncated."""
    stack = np.empty((8 * (TREE_DEPTH + 1), 4), dtype=np.int64)
    stack[0, 0] = TREE_DEPTH
    stack[0, 1:] = 0
    top = 1
    pos_in = 0
    cap = 1024
    levels = np.empty(cap, dtype=np.int64)
    keys = np.empty((cap, 3), dtype=np.int64)
    n = 0
    codes = np.empty(8, dtype=np.uint8)
    while top > 0:
        top -= 1
        child_level = stack[top, 0] - 1
        kx, ky, kz = 2 * stack[top, 1], 2 * stack[top, 2], 2 * stack[top, 3]
        if pos_in + 2 > stream.size or child_level < 0:
            return levels[:n], keys[:n], False
        first, second = stream[pos_in], stream[pos_in + 1]
        pos_in += 2
        for pos in range(8):
            byte = first if pos < 4 else second
            codes[pos] = (byte >> (2 * (pos % 4))) & 3
        for pos in range(8):
            if codes[pos] == OCCUPIED_LEAF:
                if n == cap:
                    cap *= 2
                    levels2 = np.empty(cap, dtype=np.int64)
                    keys2 = np.empty((cap, 3), dtype=np.int64)
                    levels2[:n] = levels[:n]
                    keys2[:n] = keys[:n]
                    levels, keys = levels2, keys2
                scale = 1 << child_level
                levels[n] = child_level
                keys[n, 0] = (kx + (pos & 1)) * scale
                keys[n, 1] = (ky + ((pos >> 1) & 1)) * scale
                keys[n, 2] = (kz + ((pos >> 2) & 1)) * scale
                n += 1
        for pos in range(7, -1, -1):
            if codes[pos] == INNER_NODE:
                stack[top, 0] = child_level
                stack[top, 1] = kx + (pos & 1)
                stack[top, 2] = ky + ((pos >> 1) & 1)
                stack[top, 3] = kz + ((pos >> 2) & 1)
                top += 1
    return levels[:n], keys[:n], True


def _expand(levels: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """Return the voxel keys covered by the leaves (a leaf at level L covers 2^L voxels a side)."""
    out = [keys[levels == 0]]
    for level in np.unique(levels[levels > 0]):
        side = 1 << int(level)
        offsets = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
        base = keys[levels == level]
        out.append((base[:, None, :] + offsets[None, :, :]).reshape(-1, 3))
    return np.concatenate(out) if out else np.zeros((0, 3), dtype=np.int64)
