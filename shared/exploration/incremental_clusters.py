"""Algorithm 1 (``unexplored_clusters``) kept up to date over the region of the map that changed.

Most of a large map does not change between two server cycles: a frame touches a few square metres, the
boundary is 400 m² on a 20 x 20 m site. ``IncrementalClusters`` keeps Algorithm 1's per-cluster verdict
(``cluster_hits``) for the whole area and, each call, evaluates again only the clusters whose voxels may have
changed since the last call, as the map's change tracker reports them (``VoxelMap.changed_blocks_since``:
column blocks around each scan's reach, with a margin for the DDA's rounding and the frontier's
6-neighbourhood). A region is read with a one-voxel halo, clipped to the area, so that its frontier is the
one the whole area gives. The goals equal ``unexplored_clusters``' for the same map, boundary and unreachable
set (tested on random update sequences); a new map object, boundary or map resolution evaluates the whole
area again.
"""

from __future__ import annotations

import numpy as np

from shared.boundary import Boundary
from shared.exploration.cluster_goals import cluster_centres, cluster_hits, cluster_voxels
from shared.exploration.goal_set import GoalSet
from shared.exploration.unexplored_clusters import ClusterGoalSettings, goal_states
from shared.mapping.voxel_map import BLOCK_VOXELS, VoxelMap

HALO_VOXELS = 1  # the frontier test reads a voxel's 6 neighbours: one voxel around a region
TILE_CLUSTERS = 8  # changed clusters are evaluated again per tile of this many clusters square (2 m at 25 cm)


class IncrementalClusters:
    """Algorithm 1's goals on one map, evaluated again only where the map changed since the last call."""

    def __init__(self, settings: ClusterGoalSettings) -> None:
        self.settings = settings
        self._map: VoxelMap | None = None
        self._key: tuple | None = None
        self._scan = 0  # the map's scan count at the last evaluation
        self._hits = np.zeros((0, 0, 0), dtype=bool)
        self._c = np.ones(3, dtype=np.int64)  # cluster edge in voxels per axis
        self._lo_index = np.zeros(3, dtype=np.int64)  # global index of the area's voxel [0, 0, 0]
        self._origin = np.zeros(3)
        self._shape = (0, 0, 0)
        self._inside = np.zeros((0, 0), dtype=bool)
        self._z_m = (0.0, 0.0)  # the area's height range, metres (the full evaluation's)
        self.full_evaluations = 0
        self.last_clusters_evaluated = 0  # clusters evaluated by the last call (whole area on a rebuild)

    @property
    def area_columns(self) -> int:
        """Return how many cluster columns (all heights) the area holds: a whole evaluation's count."""
        return int(self._hits.shape[0] * self._hits.shape[1]) if self._hits.ndim == 3 else 0

    def goals(self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet) -> np.ndarray:
        """Return Algorithm 1's goals (K, 3), as ``unexplored_clusters(vmap, boundary, unreachable)``."""
        key = (boundary, vmap.resolution_m)
        if vmap is not self._map or key != self._key or vmap.scan_count < self._scan:
            self._rebuild(vmap, boundary, key)
        else:
            self._update(vmap)
        self._scan = vmap.scan_count
        if self._hits.size == 0:
            return np.zeros((0, 3))
        goals = cluster_centres(
            np.argwhere(self._hits), self._c, self._shape, self._origin, vmap.resolution_m
        )
        if len(goals):
            goals = goals[boundary.contains_xy(goals)]
        return unreachable.filter(goals)

    def _rebuild(self, vmap: VoxelMap, boundary: Boundary, key: tuple) -> None:
        """Evaluate the whole area (a new map, boundary or resolution)."""
        area = boundary.aabb_local()
        states, origin = vmap.states_box(area.lo, area.hi)
        self._map, self._key = vmap, key
        self.full_evaluations += 1
        self._shape = states.shape
        self._origin = origin
        self._z_m = (area.lo[2], area.hi[2])
        self._lo_index = np.round(np.asarray(origin) / vmap.resolution_m).astype(np.int64)
        self._c = np.array(cluster_voxels(self.settings.cluster_size_m, vmap.resolution_m), dtype=np.int64)
        if states.size == 0:
            self._hits = np.zeros((0, 0, 0), dtype=bool)
            self.last_clusters_evaluated = 0
            return
        self._inside = boundary.column_mask(origin, vmap.resolution_m, states.shape[:2])
        st, frontier = goal_states(states, self._inside, origin, vmap.resolution_m, self.settings)
        self._hits = cluster_hits(st, self._c, self.settings.unknown_fraction, frontier)
        self.last_clusters_evaluated = self._hits.shape[0] * self._hits.shape[1]

    def _update(self, vmap: VoxelMap) -> None:
        """Evaluate again the clusters in the column blocks that changed since the last call."""
        self.last_clusters_evaluated = 0
        if self._hits.size == 0:
            return
        dirty = self._dirty_clusters(vmap.changed_blocks_since(self._scan))
        ncx, ncy = dirty.shape
        for tx in range(0, ncx, TILE_CLUSTERS):
            for ty in range(0, ncy, TILE_CLUSTERS):
                tile = dirty[tx : tx + TILE_CLUSTERS, ty : ty + TILE_CLUSTERS]
                if not tile.any():
                    continue
                xs, ys = np.flatnonzero(tile.any(axis=1)), np.flatnonzero(tile.any(axis=0))
                self._evaluate(vmap, tx + xs[0], tx + xs[-1] + 1, ty + ys[0], ty + ys[-1] + 1)

    def _dirty_clusters(self, blocks: np.ndarray) -> np.ndarray:
        """Return the (ncx, ncy) bool mask of cluster columns that overlap a changed column block."""
        ncx, ncy = self._hits.shape[:2]
        dirty = np.zeros((ncx, ncy), dtype=bool)
        if len(blocks) == 0:
            return dirty
        n = np.array(self._shape[:2])
        lo = np.clip(blocks - self._lo_index[:2], 0, n)  # block corners, area-local voxel indices
        hi = np.clip(blocks + BLOCK_VOXELS - self._lo_index[:2], 0, n)
        c = self._c[:2]
        for (x0, y0), (x1, y1) in zip(lo // c, -(-hi // c), strict=True):
            dirty[x0:x1, y0:y1] = True
        return dirty

    def _evaluate(self, vmap: VoxelMap, cx0: int, cx1: int, cy0: int, cy1: int) -> None:
        """Evaluate clusters [cx0, cx1) x [cy0, cy1) (all heights) from the map's current states."""
        c, res = self._c, vmap.resolution_m
        nx, ny = self._shape[:2]
        x0, x1 = cx0 * c[0], min(cx1 * c[0], nx)  # the region, area-local voxel indices
        y0, y1 = cy0 * c[1], min(cy1 * c[1], ny)
        hx0, hx1 = max(x0 - HALO_VOXELS, 0), min(x1 + HALO_VOXELS, nx)  # with its halo, inside the area
        hy0, hy1 = max(y0 - HALO_VOXELS, 0), min(y1 + HALO_VOXELS, ny)
        # Voxel centres in metres select exactly these voxels (states_box rounds centres safely).
        lo_m = ((self._lo_index[0] + hx0 + 0.5) * res, (self._lo_index[1] + hy0 + 0.5) * res, self._z_m[0])
        hi_m = ((self._lo_index[0] + hx1 - 0.5) * res, (self._lo_index[1] + hy1 - 0.5) * res, self._z_m[1])
        states, origin = vmap.states_box(lo_m, hi_m)
        if states.shape != (hx1 - hx0, hy1 - hy0, self._shape[2]):
            raise RuntimeError(f"region read as {states.shape}, expected {(hx1 - hx0, hy1 - hy0)}")
        st, frontier = goal_states(states, self._inside[hx0:hx1, hy0:hy1], origin, res, self.settings)
        core = (slice(x0 - hx0, x1 - hx0), slice(y0 - hy0, y1 - hy0))
        hits = cluster_hits(
            st[core], c, self.settings.unknown_fraction, None if frontier is None else frontier[core]
        )
        self._hits[cx0:cx1, cy0:cy1] = hits
        self.last_clusters_evaluated += (cx1 - cx0) * (cy1 - cy0)
