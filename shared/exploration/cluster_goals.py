"""Algorithm 1: exploration goal identification by the unknown fraction of voxel clusters."""

from __future__ import annotations

import numba
import numpy as np

from shared.exploration.goal_set import GoalSet
from shared.mapping import UNKNOWN

_UNKNOWN = np.int8(UNKNOWN)  # as the kernel compares it with int8 states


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
    """
    n_clusters = -(-np.array(states.shape) // c)
    use_require = require is not None
    req_in = np.asarray(require, dtype=np.bool_) if use_require else np.zeros((1, 1, 1), dtype=np.bool_)
    cx, cy, cz = (int(v) for v in c)
    states8 = np.asarray(states, dtype=np.int8)
    unknown, has_required = _cluster_counts(states8, cx, cy, cz, req_in, use_require)
    # Voxels each cluster holds: the product of its extents, c or less at the far edges.
    ext = [np.minimum(c[a], np.array(states.shape[a]) - np.arange(n_clusters[a]) * c[a]) for a in range(3)]
    valid = ext[0][:, None, None] * ext[1][None, :, None] * ext[2][None, None, :]
    hit = unknown >= unknown_fraction * valid - 1e-9
    if use_require:
        hit &= has_required
    return hit


@numba.njit(cache=True)
def _cluster_counts(states, cx, cy, cz, require, use_require):
    """Return per cluster of (cx, cy, cz) voxels: its UNKNOWN voxels (int64) and whether it holds a required
    voxel (``require`` is read only when ``use_require``)."""
    nx, ny, nz = states.shape
    kx, ky, kz = -(-nx // cx), -(-ny // cy), -(-nz // cz)
    unknown = np.zeros((kx, ky, kz), dtype=np.int64)
    has_required = np.zeros((kx, ky, kz), dtype=np.bool_)
    z_cluster = np.arange(nz) // cz
    for x in range(nx):
        i = x // cx
        for y in range(ny):
            j = y // cy
            for z in range(nz):
                unknown[i, j, z_cluster[z]] += states[x, y, z] == _UNKNOWN  # branch-free: maps are mixed
            if use_require:
                for z in range(nz):
                    if require[x, y, z]:
                        has_required[i, j, z_cluster[z]] = True
    return unknown, has_required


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
