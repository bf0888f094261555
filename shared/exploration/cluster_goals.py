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
    hit = cluster_hits(states, c, unknown_fraction, require)
    return cluster_centres(np.argwhere(hit), c, states.shape, origin_m, resolution_m)


def cluster_hits(
    states: np.ndarray, c: np.ndarray, unknown_fraction: float, require: np.ndarray | None = None
) -> np.ndarray:
    """Return the bool grid (ceil(shape / c)) of the clusters of ``c`` voxels per axis that make a goal.

    The per-cluster core of ``cluster_goals``: partial clusters at the far edges count only their voxels.
    Counts are summed one axis at a time (contiguous axes first), which is several times faster than one
    reduction over the three strided cluster axes and gives the same integers.
    """
    n_clusters = -(-np.array(states.shape) // c)
    padded = np.full(tuple(n_clusters * c), _SENTINEL, dtype=np.int8)
    padded[: states.shape[0], : states.shape[1], : states.shape[2]] = states
    blocks = (padded == UNKNOWN).view(np.uint8).reshape(
        n_clusters[0], c[0], n_clusters[1], c[1], n_clusters[2], c[2]
    )
    unknown = blocks.sum(axis=5, dtype=np.int64).sum(axis=3).sum(axis=1)
    # Voxels each cluster holds: the product of its extents, c or less at the far edges.
    ext = [np.minimum(c[a], np.array(states.shape[a]) - np.arange(n_clusters[a]) * c[a]) for a in range(3)]
    valid = ext[0][:, None, None] * ext[1][None, :, None] * ext[2][None, None, :]
    hit = unknown >= unknown_fraction * valid - 1e-9
    if require is not None:
        req = np.zeros(padded.shape, dtype=bool)
        req[: states.shape[0], : states.shape[1], : states.shape[2]] = require
        blocks_req = req.view(np.uint8).reshape(blocks.shape)
        hit &= blocks_req.max(axis=5).max(axis=3).max(axis=1) > 0
    return hit


def cluster_centres(
    idx: np.ndarray, c: np.ndarray, shape: tuple[int, ...], origin_m: np.ndarray, resolution_m: float
) -> np.ndarray:
    """Return the (K, 3) centres in metres of clusters ``idx`` (K, 3): the centres of the voxels they hold."""
    lo = idx * c
    hi = np.minimum(lo + c, np.array(shape))
    return np.asarray(origin_m, dtype=np.float64) + 0.5 * (lo + hi) * resolution_m


def remove_unreachable(goals: np.ndarray, unreachable: GoalSet) -> np.ndarray:
    """Return the goals that match no goal in ``unreachable`` (Algorithm 1, lines 18-20)."""
    return unreachable.filter(goals)
