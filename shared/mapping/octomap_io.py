"""OctoMap binary (.bt) files from dense voxel-state grids, in OcTree::writeBinary's format.

The tree is built bottom-up from the voxels (depth 16, leaves at the map resolution): a parent whose eight
children are the same known leaf state becomes one pruned leaf, as OctoMap's toMaxLikelihood() + prune()
leave it. The stream is OccupancyOcTreeBase::writeBinaryNode's: pre-order from the root, two bytes per
inner node holding two bits per child (child i in bits 2i, 2i+1 of the first byte for i < 4, of the second
byte for i >= 4): 00 unknown (no node), 01 free leaf, 10 occupied leaf, 11 inner node. Child i sits at
+1 in x if bit 0 of i is set, in y for bit 1, in z for bit 2 (OcTreeKey's computeChildIdx).
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np

from shared.mapping import FREE, OCCUPIED

TREE_DEPTH = 16
KEY_OFFSET = 1 << (TREE_DEPTH - 1)  # OctoMap key of voxel index 0

# Child codes: the two bits writeBinaryNode stores per child (bit 2i = low bit of the code).
UNKNOWN_NODE = 0
FREE_LEAF = 1
OCCUPIED_LEAF = 2
INNER_NODE = 3

BT_HEADER = (
    "# Octomap OcTree binary file\n"
    "# (feel free to add / change comments, but leave the first line as it is!)\n"
    "#\n"
)


def states_to_bt_bytes(states: np.ndarray, lo_index: tuple[int, int, int], resolution_m: float) -> bytes:
    """Return the .bt file content for int8 voxel states whose voxel [0,0,0] has global index lo_index."""
    levels, keys_lo = _node_pyramid(states, lo_index)
    flat = np.concatenate([level.reshape(-1) for level in levels])
    offsets = np.cumsum([0] + [level.size for level in levels[:-1]]).astype(np.int64)
    shapes = np.array([level.shape for level in levels], dtype=np.int64)
    if levels[-1][0, 0, 0] == UNKNOWN_NODE:
        data, n_nodes = b"", 0
    else:
        out = np.empty(2 * int(np.count_nonzero(flat == INNER_NODE)), dtype=np.uint8)
        n_bytes, n_nodes = _write_tree_stream(flat, offsets, shapes, np.array(keys_lo), out)
        data = out[:n_bytes].tobytes()
    header = f"{BT_HEADER}id OcTree\nsize {n_nodes}\nres {float(resolution_m)!r}\ndata\n"
    return header.encode("ascii") + data


def write_bt(
    path: str | Path, states: np.ndarray, lo_index: tuple[int, int, int], resolution_m: float
) -> None:
    """Write voxel states to an OctoMap .bt file."""
    Path(path).write_bytes(states_to_bt_bytes(states, lo_index, resolution_m))


def _node_pyramid(states: np.ndarray, lo_index) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Return the child code of every node per level (0 = voxels .. 16 = root) and each level's lowest key."""
    lo_key = np.asarray(lo_index, dtype=np.int64) + KEY_OFFSET
    if np.any(lo_key < 0) or np.any(lo_key + np.asarray(states.shape) > 2 * KEY_OFFSET):
        raise ValueError("voxel indices exceed OctoMap's 16-bit key range")
    codes = _leaf_codes(np.ascontiguousarray(states, dtype=np.int8))
    levels, keys_lo = [codes], [lo_key]
    for _ in range(TREE_DEPTH):
        codes, lo_key = _merge_octants(codes, lo_key)
        levels.append(codes)
        keys_lo.append(lo_key)
    return levels, keys_lo


@numba.njit(cache=True)
def _leaf_codes(states):
    """Return the leaf code of every voxel: FREE_LEAF, OCCUPIED_LEAF, or UNKNOWN_NODE for the rest."""
    codes = np.zeros(states.shape, dtype=np.uint8)
    flat_states, flat_codes = states.reshape(-1), codes.reshape(-1)
    for i in range(flat_states.size):
        if flat_states[i] == FREE:
            flat_codes[i] = FREE_LEAF
        elif flat_states[i] == OCCUPIED:
            flat_codes[i] = OCCUPIED_LEAF
    return codes


def _merge_octants(codes: np.ndarray, lo_key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the parent level: a pruned leaf where all 8 children share a leaf code, else an inner node.

    Children outside the grid (the level's lowest key may be odd) count as unknown."""
    pad_before = lo_key % 2
    shape = (np.asarray(codes.shape) + pad_before + (lo_key + np.asarray(codes.shape)) % 2) // 2
    parent = _merge_octants_kernel(codes, pad_before, shape)
    return parent, (lo_key - pad_before) // 2


@numba.njit(cache=True)
def _merge_octants_kernel(codes, pad_before, shape):
    """Return the parents' codes: their children's code when all 8 agree, else INNER_NODE."""
    parent = np.empty((shape[0], shape[1], shape[2]), dtype=np.uint8)
    nx, ny, nz = codes.shape
    for px in range(shape[0]):
        for py in range(shape[1]):
            for pz in range(shape[2]):
                lo, hi = 255, 0
                for pos in range(8):
                    x = 2 * px + (pos & 1) - pad_before[0]
                    y = 2 * py + ((pos >> 1) & 1) - pad_before[1]
                    z = 2 * pz + ((pos >> 2) & 1) - pad_before[2]
                    c = 0
                    if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz:
                        c = codes[x, y, z]
                    lo, hi = min(lo, c), max(hi, c)
                # All children equal: unknown stays absent, equal leaves prune, all-inner stays inner.
                parent[px, py, pz] = lo if lo == hi else INNER_NODE
    return parent


@numba.njit(cache=True)
def _child_code(flat, offsets, shapes, keys_lo, level, kx, ky, kz):
    """Return the code of the node at (level, key), UNKNOWN_NODE outside that level's grid."""
    x = kx - keys_lo[level, 0]
    y = ky - keys_lo[level, 1]
    z = kz - keys_lo[level, 2]
    nx, ny, nz = shapes[level, 0], shapes[level, 1], shapes[level, 2]
    if x < 0 or y < 0 or z < 0 or x >= nx or y >= ny or z >= nz:
        return 0
    return flat[offsets[level] + (x * ny + y) * nz + z]


@numba.njit(cache=True)
def _write_tree_stream(flat, offsets, shapes, keys_lo, out):
    """Write writeBinaryNode's pre-order stream from the root into out; return (bytes, tree node count)."""
    stack = np.empty((8 * (TREE_DEPTH + 1), 4), dtype=np.int64)  # < 8 pending siblings per level
    stack[0, 0] = TREE_DEPTH
    stack[0, 1:] = 0
    top = 1
    n_bytes = 0
    n_nodes = 1  # the root
    codes = np.empty(8, dtype=np.uint8)
    while top > 0:
        top -= 1
        child_level = stack[top, 0] - 1
        kx, ky, kz = 2 * stack[top, 1], 2 * stack[top, 2], 2 * stack[top, 3]
        first, second = 0, 0
        for pos in range(8):
            c = _child_code(
                flat,
                offsets,
                shapes,
                keys_lo,
                child_level,
                kx + (pos & 1),
                ky + ((pos >> 1) & 1),
                kz + ((pos >> 2) & 1),
            )
            codes[pos] = c
            if c != 0:
                n_nodes += 1
            if pos < 4:
                first |= c << (2 * pos)
            else:
                second |= c << (2 * (pos - 4))
        out[n_bytes] = first
        out[n_bytes + 1] = second
        n_bytes += 2
        for pos in range(7, -1, -1):  # pushed in reverse so that child 0 is written first
            if codes[pos] == INNER_NODE:
                stack[top, 0] = child_level
                stack[top, 1] = kx + (pos & 1)
                stack[top, 2] = ky + ((pos >> 1) & 1)
                stack[top, 3] = kz + ((pos >> 2) & 1)
                top += 1
    return n_bytes, n_nodes
