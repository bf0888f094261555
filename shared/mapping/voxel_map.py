"""A robot's probabilistic 3D occupancy map: a dense, auto-growing log-odds voxel grid with OctoMap semantics.

Voxels align with OctoMap's key grid (index i = floor(x / res), centre (i + 0.5) * res), updates follow
OccupancyOcTreeBase::insertPointCloud, and the map exports to OctoMap's .bt format. The grid grows in x and
y in aligned chunks as scans reach outside it; its z range is fixed at construction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.octomap_io import states_to_bt_bytes
from shared.mapping.raycast_kernels import (
    classify_into,
    integrate_scan,
    project_columns_into,
    scan_index_box,
)

# Grid growth step in x and y, in voxels; extents stay multiples of it so that growth is rare.
CHUNK_VOXELS = 64
# Side of the column blocks whose last changing scan the map records (a dirty-region tracker for consumers
# that update incrementally, e.g. shared/exploration/frontier_clusters.py), in voxels; divides CHUNK_VOXELS.
BLOCK_VOXELS = 16
# Voxels of margin around a scan's reach when marking blocks changed: one for the DDA's rounding, two for a
# consumer's neighbourhood (a voxel next to a changed one may change its frontier status; the gain's seal
# reaches two voxels, shared/exploration/frontier_clusters.py).
_CHANGE_MARGIN_VOXELS = 3
# Tolerance (in voxels) when turning metre bounds into voxel index bounds, against rounding like 1.8/0.05.
_INDEX_EPS = 1e-9

Box3 = tuple[float, float, float]


def logodds(p: float) -> float:
    """Return the log-odds of probability p."""
    return math.log(p / (1.0 - p))


def _as_octomap_coords(points: np.ndarray) -> np.ndarray:
    """Return points rounded to float32 like OctoMap's point3d, as contiguous float64.

    OctoMap keys single-precision coordinates, so a point on a voxel border (e.g. z = 0.35 m at 5 cm)
    lands in the voxel the float32 value falls in; rounding the same way keeps the two maps aligned.
    """
    return np.ascontiguousarray(np.asarray(points, dtype=np.float32), dtype=np.float64)


@dataclass(frozen=True)
class OccupancyParams:
    """OctoMap's sensor model and thresholds, as probabilities (OctoMap's defaults)."""

    prob_hit: float = 0.7
    prob_miss: float = 0.4
    clamp_min: float = 0.1192
    clamp_max: float = 0.971
    occupancy_threshold: float = 0.5

    def __post_init__(self) -> None:
        probs = (self.prob_hit, self.prob_miss, self.clamp_min, self.clamp_max, self.occupancy_threshold)
        if not all(0.0 < p < 1.0 for p in probs):
            raise ValueError("occupancy probabilities must lie in (0, 1)")
        if not (self.prob_miss < 0.5 < self.prob_hit):
            raise ValueError("need prob_miss < 0.5 < prob_hit")
        if not (self.clamp_min < self.occupancy_threshold < self.clamp_max):
            raise ValueError("need clamp_min < occupancy_threshold < clamp_max")

    def update_model(self) -> tuple[np.float32, np.float32, np.float32, np.float32]:
        """Return float32 log-odds (hit, miss, clamp_lo, clamp_hi): OctoMap's node precision."""
        probs = (self.prob_hit, self.prob_miss, self.clamp_min, self.clamp_max)
        return tuple(np.float32(logodds(p)) for p in probs)

    def threshold_logodds(self) -> np.float32:
        """Return the occupancy threshold as float32 log-odds."""
        return np.float32(logodds(self.occupancy_threshold))


def _forget_occupied_in_discs(
    logodds: np.ndarray, lo: np.ndarray, res: float, pts: np.ndarray, radius_m: float, z: tuple[int, int],
    threshold: np.float32,
) -> int:
    """Set to NaN (unknown) the voxels at or above ``threshold`` in grid z range ``z`` of the columns whose
    centre lies within ``radius_m`` of any (N, 2) point; ``lo`` is grid voxel [0, 0, 0]'s global index.
    Return how many."""
    nx, ny, _ = logodds.shape
    r_vox = int(math.ceil(radius_m / res)) + 1
    forgotten = 0
    for px, py in pts:
        cx, cy = int(math.floor(px / res)) - int(lo[0]), int(math.floor(py / res)) - int(lo[1])
        x0, x1 = max(cx - r_vox, 0), min(cx + r_vox + 1, nx)
        y0, y1 = max(cy - r_vox, 0), min(cy + r_vox + 1, ny)
        if x0 >= x1 or y0 >= y1:
            continue
        gx = (np.arange(x0, x1) + lo[0] + 0.5) * res - px
        gy = (np.arange(y0, y1) + lo[1] + 0.5) * res - py
        near = (gx[:, None] ** 2 + gy[None, :] ** 2) <= radius_m**2
        block = logodds[x0:x1, y0:y1, z[0]:z[1]]
        hit = (block >= threshold) & near[:, :, None]
        forgotten += int(np.count_nonzero(hit))
        block[hit] = np.nan
    return forgotten


class VoxelMap:
    """Occupancy voxels (float32 log-odds, NaN = unknown) over a grid that grows in x and y."""

    def __init__(
        self,
        resolution_m: float = 0.05,
        z_min_m: float = -0.2,
        z_max_m: float = 1.8,
        params: OccupancyParams = OccupancyParams(),
        max_range_m: float | None = None,
    ) -> None:
        if resolution_m <= 0.0:
            raise ValueError("resolution_m must be positive")
        if z_max_m <= z_min_m:
            raise ValueError("need z_min_m < z_max_m")
        if max_range_m is not None and max_range_m <= 0.0:
            raise ValueError("max_range_m must be positive (or None for unlimited)")
        self.resolution_m = float(resolution_m)
        self.z_min_m = float(z_min_m)
        self.z_max_m = float(z_max_m)
        self.params = params
        self.max_range_m = max_range_m
        self._inv_res = 1.0 / self.resolution_m  # OctoMap's resolution_factor: keys use x * (1/res)
        self._model = params.update_model()
        self._threshold = params.threshold_logodds()
        # Voxels covering [z_min, z_max): index range fixed for the map's life.
        iz_lo = math.floor(self.z_min_m * self._inv_res + _INDEX_EPS)
        iz_hi = math.ceil(self.z_max_m * self._inv_res - _INDEX_EPS)
        self._lo = np.array([0, 0, iz_lo], dtype=np.int64)  # global index of grid voxel [0, 0, 0]
        self._logodds = np.full((0, 0, iz_hi - iz_lo), np.nan, dtype=np.float32)
        self._stamp = np.zeros(self._logodds.shape, dtype=np.int32)  # last scan id that updated a voxel
        self._scan_id = 0
        self._block_scan = np.zeros((0, 0), dtype=np.int64)  # per column block: last scan that changed it
        self._block_lo: np.ndarray | None = None  # global block index of _block_scan[0, 0]

    # -- integration ---------------------------------------------------------------------------------

    def insert_scan(
        self,
        origin: np.ndarray,
        hits: np.ndarray,
        max_range_ends: np.ndarray,
        dedupe_end_voxels: bool = False,
    ) -> None:
        """Integrate one scan as OctoMap's insertPointCloud does: hits end occupied, all rays clear free.

        ``dedupe_end_voxels``: walk one ray per distinct end voxel (its end cut at the max range): the first
        that ends in it, hits before ends; about half the rays of a 5 cm map's depth frame. Every in-range
        hit still marks its voxel, so the occupied voxels are a superset of the full scan's and the free
        ones a subset (the dropped rays' near-twins carve the rest): 0.6 % fewer known voxels on a
        wandering fleet's merged map. Not OctoMap's ``discretize``, whose rays to voxel centres run on into
        the surface at grazing angles: it left 10 % fewer occupied voxels on the same frames.
        """
        origin = _as_octomap_coords(origin).reshape(3)
        hits = _as_octomap_coords(hits).reshape(-1, 3)
        ends = _as_octomap_coords(max_range_ends).reshape(-1, 3)
        if hits.shape[0] + ends.shape[0] == 0:
            return
        max_range = -1.0 if self.max_range_m is None else float(self.max_range_m)
        # The voxel box the rays reach, from the kernel's own cut at max range (where its walks end).
        lo, hi = scan_index_box(origin, self.resolution_m, hits, ends, max_range)
        lo_xy, hi_xy = np.array(lo[:2], dtype=np.int64), np.array(hi[:2], dtype=np.int64)
        self._grow_to_cover_index(lo_xy, hi_xy)
        self._scan_id += 1
        self._mark_changed_index(lo_xy, hi_xy)
        grid_lo = tuple(int(v) for v in self._lo)
        integrate_scan(
            self._logodds,
            self._stamp,
            self._scan_id,
            grid_lo,
            self.resolution_m,
            origin,
            hits,
            ends,
            max_range,
            self._model,
            (lo, hi),
            dedupe_end_voxels,
        )

    def _grow_to_cover_index(self, lo_xy: np.ndarray, hi_xy: np.ndarray) -> None:
        """Enlarge the grid in x and y, in whole aligned chunks, so that it contains the global voxel index
        box ``lo_xy``..``hi_xy`` (inclusive)."""
        # One voxel of margin: the DDA may step one voxel off a segment's bounding box by rounding.
        need_lo, need_hi = lo_xy - 1, hi_xy + 2
        nx, ny, nz = self._logodds.shape
        if nx > 0:
            cur_lo, cur_hi = self._lo[:2], self._lo[:2] + (nx, ny)
            if np.all(need_lo >= cur_lo) and np.all(need_hi <= cur_hi):
                return
            need_lo, need_hi = np.minimum(need_lo, cur_lo), np.maximum(need_hi, cur_hi)
        new_lo = (need_lo // CHUNK_VOXELS) * CHUNK_VOXELS
        new_hi = -((-need_hi) // CHUNK_VOXELS) * CHUNK_VOXELS
        shape = (int(new_hi[0] - new_lo[0]), int(new_hi[1] - new_lo[1]), nz)
        grown = np.full(shape, np.nan, dtype=np.float32)
        if nx > 0:
            ox, oy = (self._lo[:2] - new_lo).tolist()
            grown[ox : ox + nx, oy : oy + ny, :] = self._logodds
        self._logodds = grown
        self._stamp = np.zeros(shape, dtype=np.int32)  # stamps only matter within one scan
        self._lo = np.array([new_lo[0], new_lo[1], self._lo[2]], dtype=np.int64)

    def _mark_changed_index(self, lo_xy: np.ndarray, hi_xy: np.ndarray) -> None:
        """Record the current scan id on every column block within the margin of a global voxel index box."""
        blocks = self._block_scan
        nbx, nby = self._logodds.shape[0] // BLOCK_VOXELS, self._logodds.shape[1] // BLOCK_VOXELS
        if blocks.shape != (nbx, nby):  # the grid grew (or was replaced): blocks unseen so far count changed
            grown = np.full((nbx, nby), self._scan_id, dtype=np.int64)
            if blocks.size and self._block_lo is not None:
                o = (self._block_lo - self._lo[:2] // BLOCK_VOXELS).tolist()
                bx, by = blocks.shape
                if o[0] >= 0 and o[1] >= 0 and o[0] + bx <= nbx and o[1] + by <= nby:
                    grown[o[0] : o[0] + bx, o[1] : o[1] + by] = blocks
            self._block_scan = blocks = grown
        self._block_lo = self._lo[:2] // BLOCK_VOXELS
        lo = np.maximum((lo_xy - self._lo[:2] - _CHANGE_MARGIN_VOXELS) // BLOCK_VOXELS, 0)
        hi = np.minimum((hi_xy - self._lo[:2] + _CHANGE_MARGIN_VOXELS) // BLOCK_VOXELS + 1, (nbx, nby))
        blocks[lo[0] : hi[0], lo[1] : hi[1]] = self._scan_id

    @property
    def scan_count(self) -> int:
        """Return how many scans the map has integrated (the id of the last one)."""
        return self._scan_id

    def changed_blocks_since(self, scan_id: int) -> np.ndarray:
        """Return the (N, 2) global x/y voxel index of the lower corner of every column block (BLOCK_VOXELS
        square, all heights) that a scan after ``scan_id`` may have changed."""
        nbx, nby = self._logodds.shape[0] // BLOCK_VOXELS, self._logodds.shape[1] // BLOCK_VOXELS
        if self._block_scan.shape != (nbx, nby):  # replaced from outside (a snapshot): all may have changed
            ij = np.argwhere(np.ones((nbx, nby), dtype=bool))
        else:
            ij = np.argwhere(self._block_scan > scan_id)
        return ij.astype(np.int64) * BLOCK_VOXELS + self._lo[:2]

    def forget_occupied_within(self, xy: np.ndarray, radius_m: float, z_lo_m: float, z_hi_m: float) -> int:
        """Make the OCCUPIED voxels between ``z_lo_m`` and ``z_hi_m`` in columns whose centre lies within
        ``radius_m`` of any (N, 2) point unknown again (where a body is known to have stood, what the sensor
        took for a wall was that body); count it as a change like a scan's. Return how many were forgotten."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if pts.shape[0] == 0 or self._logodds.shape[0] == 0 or radius_m <= 0.0:
            return 0
        iz = np.floor(np.array([z_lo_m, z_hi_m]) * self._inv_res + _INDEX_EPS).astype(np.int64) - self._lo[2]
        z = (max(int(iz[0]), 0), min(int(iz[1]) + 1, self._logodds.shape[2]))
        n = _forget_occupied_in_discs(self._logodds, self._lo, self.resolution_m, pts, radius_m, z,
                                      self._threshold)
        if n:
            self._scan_id += 1
            idx = np.floor(np.vstack([pts - radius_m, pts + radius_m]) * self._inv_res).astype(np.int64)
            self._mark_changed_index(idx.min(axis=0), idx.max(axis=0))
        return n

    # -- queries -------------------------------------------------------------------------------------

    def states_at(self, points: np.ndarray) -> np.ndarray:
        """Return the int8 state of the voxel containing each (N, 3) point in metres."""
        return self._classify(self.logodds_at(points))

    def logodds_at(self, points: np.ndarray) -> np.ndarray:
        """Return the float32 log-odds of the voxel containing each (N, 3) point, NaN where unknown."""
        pts = _as_octomap_coords(points).reshape(-1, 3)
        idx = np.floor(pts * self._inv_res).astype(np.int64) - self._lo
        inside = np.all((idx >= 0) & (idx < self._logodds.shape), axis=1)
        values = np.full(pts.shape[0], np.nan, dtype=np.float32)
        i = idx[inside]
        values[inside] = self._logodds[i[:, 0], i[:, 1], i[:, 2]]
        return values

    def states_box(self, lo: Box3, hi: Box3) -> tuple[np.ndarray, np.ndarray]:
        """Return int8 states of the voxels whose centres lie in [lo, hi] and voxel [0,0,0]'s lower corner."""
        lo_index, shape = self._index_box(lo, hi)
        states = np.full(tuple(int(s) for s in shape), UNKNOWN, dtype=np.int8)
        if (overlap := _box_overlap(self._lo, self._logodds.shape, lo_index, shape)) is not None:
            src, dst = overlap  # only the part on the grid is read; the rest stays unknown
            states[dst] = self._classify(self._logodds[src])
        return states, lo_index * self.resolution_m

    def _index_box(self, lo: Box3, hi: Box3) -> tuple[np.ndarray, np.ndarray]:
        """Return (global index of the lowest voxel, shape) of the voxels whose centres lie in [lo, hi]."""
        lo_index = np.ceil(np.asarray(lo, dtype=np.float64) * self._inv_res - 0.5 - _INDEX_EPS)
        hi_index = np.floor(np.asarray(hi, dtype=np.float64) * self._inv_res - 0.5 + _INDEX_EPS)
        lo_index = lo_index.astype(np.int64)
        return lo_index, np.maximum(hi_index.astype(np.int64) - lo_index + 1, 0)

    def project_2d(
        self, z_lo_m: float, z_hi_m: float, lo_xy: tuple[float, float], hi_xy: tuple[float, float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Return an int8 2D map of the voxel columns in the height band, and cell [0,0]'s lower corner.

        A column is OCCUPIED if any of its voxels is, FREE if none is occupied and one is free, else UNKNOWN.
        """
        lo_index, shape = self._index_box((lo_xy[0], lo_xy[1], z_lo_m), (hi_xy[0], hi_xy[1], z_hi_m))
        grid = np.full((int(shape[0]), int(shape[1])), UNKNOWN, dtype=np.int8)
        if (overlap := _box_overlap(self._lo, self._logodds.shape, lo_index, shape)) is not None:
            src, dst = overlap  # voxels off the allocated grid are unknown: they leave a column as it is
            project_columns_into(self._logodds[src], self._threshold, UNKNOWN, FREE, OCCUPIED, grid[dst[:2]])
        return grid, (lo_index * self.resolution_m)[:2]

    def known_mask(self, lo_index: tuple[int, int, int], shape: tuple[int, int, int]) -> np.ndarray:
        """Return a bool grid, True where the voxel (global indices lo_index + [0, shape)) is known."""
        return ~np.isnan(self._logodds_block(np.asarray(lo_index, dtype=np.int64), np.asarray(shape)))

    def extent(self) -> tuple[tuple[int, int, int], tuple[int, int, int]]:
        """Return the allocated grid's (lowest, one-past-highest) global voxel indices."""
        hi = self._lo + self._logodds.shape
        return tuple(int(v) for v in self._lo), tuple(int(v) for v in hi)

    def count_known(self) -> int:
        """Return how many voxels have been observed."""
        return int(np.count_nonzero(~np.isnan(self._logodds)))

    def copy(self) -> VoxelMap:
        """Return an independent copy of the map."""
        twin = VoxelMap(self.resolution_m, self.z_min_m, self.z_max_m, self.params, self.max_range_m)
        twin._lo = self._lo.copy()
        twin._logodds = self._logodds.copy()
        twin._stamp = np.zeros(self._logodds.shape, dtype=np.int32)
        twin._scan_id = self._scan_id
        twin._block_scan = self._block_scan.copy()
        twin._block_lo = None if self._block_lo is None else self._block_lo.copy()
        return twin

    # -- export --------------------------------------------------------------------------------------

    def to_bt_bytes(self) -> bytes:
        """Return the map as OctoMap .bt file content (maximum-likelihood states, pruned)."""
        lo, _ = self.extent()
        return states_to_bt_bytes(self._classify(self._logodds), lo, self.resolution_m)

    def write_bt(self, path: str | Path) -> None:
        """Write the map to an OctoMap .bt file."""
        Path(path).write_bytes(self.to_bt_bytes())

    # -- helpers -------------------------------------------------------------------------------------

    def _classify(self, logodds_values: np.ndarray) -> np.ndarray:
        """Return int8 states for log-odds values: NaN unknown, >= threshold occupied (isNodeOccupied)."""
        values = np.ascontiguousarray(logodds_values, dtype=np.float32)
        states = np.empty(values.shape, dtype=np.int8)
        classify_into(values.reshape(-1), self._threshold, UNKNOWN, FREE, OCCUPIED, states.reshape(-1))
        return states

    def _logodds_block(self, lo_index: np.ndarray, shape: np.ndarray) -> np.ndarray:
        """Return log-odds over a global index box, NaN where it lies outside the allocated grid."""
        block = np.full(tuple(int(s) for s in shape), np.nan, dtype=np.float32)
        if (overlap := _box_overlap(self._lo, self._logodds.shape, lo_index, shape)) is not None:
            src, dst = overlap
            block[dst] = self._logodds[src]
        return block


def _box_overlap(
    grid_lo: np.ndarray, grid_shape: tuple[int, ...], lo_index: np.ndarray, shape: np.ndarray
) -> tuple[tuple, tuple] | None:
    """Return (slices into the allocated grid, slices into the box) of where a global index box (lowest
    index, shape) overlaps the grid (lowest index ``grid_lo``, ``grid_shape``), or None when it does not."""
    src_lo = np.maximum(lo_index, grid_lo)
    src_hi = np.minimum(lo_index + shape, grid_lo + np.asarray(grid_shape))
    if np.any(src_hi <= src_lo):
        return None
    a, b = src_lo - grid_lo, src_hi - grid_lo
    c, d = src_lo - lo_index, src_hi - lo_index
    return (tuple(slice(int(i), int(j)) for i, j in zip(a, b, strict=True)),
            tuple(slice(int(i), int(j)) for i, j in zip(c, d, strict=True)))
