"""Algorithm 1: exploration goal identification by the unknown fraction of voxel clusters."""

from __future__ import annotations

import numpy as np

from shared.exploration.goal_set import GoalSet
from shared.mapping import UNKNOWN

# Pad value for the voxels a partial edge cluster lacks: neither UNKNOWN nor counted as existing.
_SENTINEL = np.int8(-128)


def cluster_voxels(cluster_size_m: tuple[float, float, float], resolution_m: float) -> tuple[int, int, int]:
    """Return the cluster edge in voxels per axis: round(size / resolution), at least 1."""
    return tuple(max(1, round(s / resolution_m)) for s in cluster_size_m)  # type: ignore[return-value]


def cluster_goals(
    states: np.ndarray,
    origin_m: np.ndarray,
    resolution_m: float,
    cluster_size_m: tuple[float, float, float],
    unknown_fraction: float,
    require: np.ndarray | None = None,
) -> np.ndarray:
    """Return (K, 3) centres in metres of the clusters whose UNKNOWN fraction >= unknown_fraction, x-major.

    ``states`` is an int8 (nx, ny, nz) voxel block whose voxel [0, 0, 0] has its lower corner at
    ``origin_m``. Partial clusters at the far edges count only the voxels that exist, and their centre is
    the centre of those voxels. With ``require`` (a bool mask shaped like ``states``), a cluster must also
    hold at least one True voxel of it.
    """
    states = np.asarray(states)
    if states.ndim != 3:
        raise ValueError(f"states must be (nx, ny, nz), got shape {states.shape}")
    if min(states.shape) == 0:
        return np.empty((0, 3), dtype=np.float64)
    c = np.array(cluster_voxels(cluster_size_m, resolution_m))
    n_clusters = -(-np.array(states.shape) // c)
    padded = np.full(tuple(n_clusters * c), _SENTINEL, dtype=np.int8)
    padded[: states.shape[0], : states.shape[1], : states.shape[2]] = states
    blocks = padded.reshape(n_clusters[0], c[0], n_clusters[1], c[1], n_clusters[2], c[2])
    unknown = np.count_nonzero(blocks == UNKNOWN, axis=(1, 3, 5))
    valid = np.count_nonzero(blocks != _SENTINEL, axis=(1, 3, 5))
    hit = unknown >= unknown_fraction * valid - 1e-9
    if require is not None:
        req = np.zeros(padded.shape, dtype=bool)
        req[: states.shape[0], : states.shape[1], : states.shape[2]] = require
        hit &= req.reshape(blocks.shape).any(axis=(1, 3, 5))
    idx = np.argwhere(hit)
    lo = idx * c
    hi = np.minimum(lo + c, np.array(states.shape))
    return np.asarray(origin_m, dtype=np.float64) + 0.5 * (lo + hi) * resolution_m


def remove_unreachable(goals: np.ndarray, unreachable: GoalSet) -> np.ndarray:
    """Return the goals that match no goal in ``unreachable`` (Algorithm 1, lines 18-20)."""
    return unreachable.filter(goals)
