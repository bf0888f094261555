"""Frontier voxels and their clusters on a 3D map, kept up to date over the region each scan changed.

A frontier voxel is an UNKNOWN voxel inside the exploration area (its columns, and its height range: the
band the sensor is scored on) with a FREE 6-neighbour. Clusters are the 26-connected groups of frontier
voxels within one column tile (``BLOCK_VOXELS`` square, the map's change-tracking block), so that a
cluster stays small enough for one viewpoint to see and only the tiles a scan touched are recomputed
(FUEL's incremental frontier idea, not its code).

``FrontierClusters`` holds a copy of the area's states and per-tile clusters. Each
``update`` asks the map which blocks changed since the last one (VoxelMap.changed_blocks_since), reads the
states of those blocks again, and recomputes their frontier and clusters; a new area rebuilds everything.
The copy also serves the viewpoint gain (``gain_states``: voxels outside the area read FREE, so they
count nothing and stop nothing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from shared.boundary import Boundary
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.voxel_map import BLOCK_VOXELS, VoxelMap

# Tolerance (in voxels) when turning metre bounds into voxel indices, against rounding like 1.8 / 0.05.
_INDEX_EPS = 1e-9
_CONNECTIVITY_26 = np.ones((3, 3, 3), dtype=bool)
# The gain's copy seals obstacle surfaces: a voxel within SEAL_RADIUS_VOXELS in x/y of an OCCUPIED voxel
# whose centre lies above this height (m) stops a ray there. A seen face is rarely solid at 5 cm (oblique
# rays clear some of its voxels, noise leaves gaps), and rays through the gaps counted the obstacle's
# inside, which no pose can see (cluttered-hall: most of what the last trips promised lay inside boxes and
# spheres). The floor's own layer is not a source, or unknown floor beside seen floor would stop rays too.
SEAL_MIN_Z_M = 0.05
SEAL_RADIUS_VOXELS = 2  # gaps up to this wide (square neighbourhood); within the map's change margin


@dataclass(frozen=True)
class FrontierSettings:
    """Which frontier groups count as clusters: fewer voxels than this are sensor noise."""

    min_cluster_voxels: int = 8

    def __post_init__(self) -> None:
        if self.min_cluster_voxels < 1:
            raise ValueError("min_cluster_voxels must be >= 1")


@dataclass(frozen=True)
class Cluster:
    """One frontier cluster: its tile (global x/y voxel index of the tile's corner), voxel count, centroid
    and bounding box (metres), and the scan count of the map when it was found as it is (its version: a
    recomputed tile keeps the version of a cluster it finds again unchanged)."""

    tile: tuple[int, int]
    voxels: int
    centroid: tuple[float, float, float]
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    version: int


class FrontierClusters:
    """Frontier clusters of one map over one area, updated incrementally (see the module doc)."""

    def __init__(self, settings: FrontierSettings = FrontierSettings()) -> None:
        self.settings = settings
        self._key: tuple | None = None  # (resolution, area box in voxels, boundary) the cache was built for
        self._scan = 0  # map scan count at the last update
        self.lo_index = np.zeros(3, dtype=np.int64)  # global voxel index of states[1, 1, 1] (past the halo)
        self.resolution_m = 0.0
        self._inside = np.zeros((0, 0), dtype=bool)  # area columns (no halo)
        self.frontier = np.zeros((0, 0, 0), dtype=bool)  # area voxels (no halo)
        self.gain_states = np.zeros((0, 0, 0), dtype=np.int8)  # area voxels; outside columns FREE
        # Unknown voxels given up on (looked at from a viewpoint and still unknown): no gain, no frontier.
        self.given_up = np.zeros((0, 0, 0), dtype=bool)
        self._tiles: dict[tuple[int, int], list[Cluster]] = {}
        self.last_update_tiles = 0  # how many tiles the last update recomputed
        self._forced = False  # tiles must be recomputed although the map did not change there
        self.rebuilt = False  # the last update read the whole area anew
        # Area x/y columns whose gain states changed (updates, give-ups) since ``take_changes``.
        self._changed = np.zeros((0, 0), dtype=bool)

    # -- queries -------------------------------------------------------------------------------------

    @property
    def lo_corner_m(self) -> np.ndarray:
        """Return the lower corner (m) of voxel [0, 0, 0] of ``frontier`` and ``gain_states``."""
        return self.lo_index * self.resolution_m

    def clusters(self) -> list[Cluster]:
        """Return every cluster, in tile order (deterministic)."""
        return [c for key in sorted(self._tiles) for c in self._tiles[key]]

    def frontier_count(self) -> int:
        """Return how many frontier voxels the area holds."""
        return int(self.frontier.sum())

    def take_changes(self) -> np.ndarray:
        """Return the x/y centres (m, (N, 2)) of the columns whose gain states changed since the last call
        (each column once), and forget them."""
        cols = np.argwhere(self._changed)
        self._changed[:] = False
        return (cols + self.lo_index[:2] + 0.5) * self.resolution_m

    def give_up(self, marks: np.ndarray) -> int:
        """Give up on the UNKNOWN voxels of ``marks`` (area-shaped bool): they count no gain and make no
        frontier from now on; their tiles are recomputed at the next update. Return how many were new."""
        new = marks & ~self.given_up & (self.gain_states != FREE)
        if not new.any():
            return 0
        self.given_up |= new
        self.gain_states[new] = FREE
        self._changed |= new.any(axis=2)
        self.frontier &= ~new
        self._forced = True
        return int(new.sum())

    # -- update --------------------------------------------------------------------------------------

    def update(self, vmap: VoxelMap, boundary: Boundary) -> None:
        """Bring the clusters up to date with ``vmap`` over ``boundary``: the changed tiles, or all of them
        when the area (or the map's resolution) is new."""
        res = vmap.resolution_m
        area = boundary.aabb_local()
        inv = 1.0 / res
        lo = np.floor(np.asarray(area.lo) * inv + _INDEX_EPS).astype(np.int64)
        hi = np.ceil(np.asarray(area.hi) * inv - _INDEX_EPS).astype(np.int64)
        hi = np.maximum(hi, lo + 1)
        key = (res, tuple(lo.tolist()), tuple(hi.tolist()), boundary)
        self.rebuilt = False
        if key != self._key or vmap.scan_count < self._scan:
            self.rebuilt = True
            self._scan = vmap.scan_count
            self._rebuild(vmap, boundary, res, lo, hi)
            self._key = key
            return
        blocks = vmap.changed_blocks_since(self._scan)
        if self._forced:  # voxels given up on: recompute the tiles that hold them
            self._forced = False
            cols = np.argwhere(self.given_up.any(axis=2)) + self.lo_index[:2]
            blocks = np.unique(np.concatenate([blocks, (cols // BLOCK_VOXELS) * BLOCK_VOXELS]), axis=0)
        self._scan = vmap.scan_count
        if len(blocks):
            self._refresh(vmap, blocks)

    def _rebuild(
        self, vmap: VoxelMap, boundary: Boundary, res: float, lo: np.ndarray, hi: np.ndarray
    ) -> None:
        """Read the whole area anew and recompute every tile."""
        self.resolution_m = res
        self.lo_index = lo
        shape = hi - lo
        self.frontier = np.zeros(tuple(shape), dtype=bool)
        self.gain_states = np.full(tuple(shape), FREE, dtype=np.int8)
        self.given_up = np.zeros(tuple(shape), dtype=bool)
        self._inside = boundary.column_mask(lo[:2] * res, res, (int(shape[0]), int(shape[1])))
        self._tiles = {}
        self._changed = np.zeros(tuple(shape[:2]), dtype=bool)
        self._refresh_box(vmap, np.zeros(3, dtype=np.int64), shape.copy())

    def _refresh(self, vmap: VoxelMap, blocks: np.ndarray) -> None:
        """Recompute the area part of the changed blocks (one box around them all)."""
        rel = blocks - self.lo_index[:2]
        shape = np.asarray(self.frontier.shape)
        lo_xy = np.maximum(rel.min(axis=0), 0)
        hi_xy = np.minimum(rel.max(axis=0) + BLOCK_VOXELS, shape[:2])
        if np.any(hi_xy <= lo_xy):
            return
        self._refresh_box(vmap, np.array([lo_xy[0], lo_xy[1], 0]), np.array([hi_xy[0], hi_xy[1], shape[2]]))

    def _refresh_box(self, vmap: VoxelMap, a: np.ndarray, b: np.ndarray) -> None:
        """Recompute states, frontier and clusters over area voxels [a, b) (x/y widened to whole tiles)."""
        shape = np.asarray(self.frontier.shape)
        t0 = self._tile_origin_rel(a[:2])
        a = np.array([max(t0[0], 0), max(t0[1], 0), 0])
        t1 = self._tile_origin_rel(b[:2] - 1) + BLOCK_VOXELS
        b = np.array([min(t1[0], shape[0]), min(t1[1], shape[1]), shape[2]])
        # True states over the box and its halo (SEAL_RADIUS_VOXELS past the box on each side in x/y, one
        # in z); ``states`` is the box with a one-voxel halo, what the frontier needs.
        res = self.resolution_m
        h = SEAL_RADIUS_VOXELS
        g_lo = self.lo_index + a - np.array([h, h, 1])
        g_hi = self.lo_index + b + np.array([h, h, 1])
        wide, _ = vmap.states_box(tuple((g_lo + 0.5) * res), tuple((g_hi - 0.5) * res))
        states = wide[h - 1 : wide.shape[0] - h + 1, h - 1 : wide.shape[1] - h + 1, :]
        inner = states[1:-1, 1:-1, 1:-1]
        inside = self._inside[a[0] : b[0], a[1] : b[1]]
        keep = inside[:, :, None] & ~self.given_up[a[0] : b[0], a[1] : b[1], :]
        sealed = np.where(_beside_surface(wide, g_lo[2], res), np.int8(OCCUPIED), inner)
        fresh = np.where(keep, sealed, np.int8(FREE))
        old = self.gain_states[a[0] : b[0], a[1] : b[1], :]
        self._changed[a[0] : b[0], a[1] : b[1]] |= (fresh != old).any(axis=2)
        self.gain_states[a[0] : b[0], a[1] : b[1], :] = fresh
        front = _frontier_of(states) & keep
        self.frontier[a[0] : b[0], a[1] : b[1], :] = front
        self._recluster(front, a)

    def _tile_origin_rel(self, rel_xy: np.ndarray) -> np.ndarray:
        """Return the area-relative x/y index of the tile corner holding area-relative voxel ``rel_xy``."""
        g = np.asarray(rel_xy) + self.lo_index[:2]
        return (g // BLOCK_VOXELS) * BLOCK_VOXELS - self.lo_index[:2]

    def _recluster(self, front: np.ndarray, a: np.ndarray) -> None:
        """Replace the clusters of every tile in the box whose frontier is ``front`` (box corner ``a``, whole
        tiles); each tile's components are found within the tile alone, so a tile's clusters do not depend
        on the box it was recomputed in."""
        nx, ny = front.shape[:2]
        g0 = self.lo_index[:2] + a[:2]  # global x/y index of the box's voxel [0, 0]
        found = _tile_components(front, np.array([*g0, self.lo_index[2]]), self.resolution_m,
                                 self.settings.min_cluster_voxels)
        b = BLOCK_VOXELS
        count = 0
        for tx in range(int(g0[0]) // b * b, int(g0[0]) + nx, b):
            for ty in range(int(g0[1]) // b * b, int(g0[1]) + ny, b):
                count += 1
                before = {_shape_of(c): c for c in self._tiles.pop((tx, ty), [])}
                if (tx, ty) in found:
                    # A cluster the scan left as it was keeps its version (and so its cast viewpoints).
                    self._tiles[(tx, ty)] = [
                        before.get(f) or Cluster((tx, ty), *f, self._scan) for f in found[(tx, ty)]
                    ]
        self.last_update_tiles = count


def _shape_of(c: Cluster) -> tuple:
    """Return what ``_tile_components`` says of a cluster: (voxels, centroid, lo, hi)."""
    return (c.voxels, c.centroid, c.lo, c.hi)


def _tile_components(front: np.ndarray, corner: np.ndarray, res: float, min_voxels: int) -> dict:
    """Return, per tile (its corner's global x/y index) of the box ``front`` (global index of
    front[0, 0, 0]: ``corner``), the (voxels, centroid, lo, hi) of each 26-connected component found within
    the tile alone with at least ``min_voxels`` voxels, in the tile's label order. One labelling serves
    every tile: the tiles are laid apart by a voxel of empty space first."""
    b = BLOCK_VOXELS
    nx, ny, nz = front.shape
    off = corner[:2] % b  # the box's start within its first tile
    tx, ty = -(-(off[0] + nx) // b), -(-(off[1] + ny) // b)  # tiles the box touches per axis
    apart = np.zeros((tx, b + 1, ty, b + 1, nz), dtype=bool)
    whole = np.zeros((tx * b, ty * b, nz), dtype=bool)
    whole[off[0] : off[0] + nx, off[1] : off[1] + ny] = front
    apart[:, :b, :, :b] = whole.reshape(tx, b, ty, b, nz)
    labels, n = ndimage.label(apart.reshape(tx * (b + 1), ty * (b + 1), nz), structure=_CONNECTIVITY_26)
    if n == 0:
        return {}
    idx = np.argwhere(labels > 0)  # raster order: within a tile, the tile's own raster order
    lab = labels[idx[:, 0], idx[:, 1], idx[:, 2]] - 1
    tile_xy = idx[:, :2] // (b + 1)
    first_tile = corner[:2] - off  # global index of the first tile's corner
    glob = np.column_stack([first_tile + tile_xy * b + idx[:, :2] % (b + 1), corner[2] + idx[:, 2]])
    centres = (glob + 0.5) * res
    counts = np.bincount(lab, minlength=n)
    sums = np.stack([np.bincount(lab, weights=centres[:, i], minlength=n) for i in range(3)], axis=1)
    # Each label's box (slices of the laid-apart array, within one tile) in global voxel indices.
    boxes = ndimage.find_objects(labels)
    lo_ix = np.asarray([[sl.start for sl in box] for box in boxes], dtype=np.int64)
    hi_ix = np.asarray([[sl.stop - 1 for sl in box] for box in boxes], dtype=np.int64)
    label_tile = first_tile + (lo_ix[:, :2] // (b + 1)) * b
    los = (np.column_stack([label_tile + lo_ix[:, :2] % (b + 1), corner[2] + lo_ix[:, 2]]) + 0.5) * res
    his = (np.column_stack([label_tile + hi_ix[:, :2] % (b + 1), corner[2] + hi_ix[:, 2]]) + 0.5) * res
    half = 0.5 * res
    out: dict[tuple[int, int], list] = {}
    for k in np.flatnonzero(counts >= min_voxels):  # label order, so each tile's list is in its order
        out.setdefault((int(label_tile[k, 0]), int(label_tile[k, 1])), []).append((
            int(counts[k]),
            tuple(float(v) for v in sums[k] / counts[k]),
            tuple(float(v) - half for v in los[k]),
            tuple(float(v) + half for v in his[k]),
        ))
    return out


def _frontier_of(states: np.ndarray) -> np.ndarray:
    """Return the UNKNOWN voxels of the box inside a one-voxel halo (``states`` includes the halo) that
    have a FREE 6-neighbour."""
    free = states == FREE
    c = (slice(1, -1),) * 3
    near = np.zeros(tuple(s - 2 for s in states.shape), dtype=bool)
    for axis in range(3):
        for shift in (0, 2):
            sl = [slice(1, -1)] * 3
            sl[axis] = slice(shift, states.shape[axis] - 2 + shift)
            near |= free[tuple(sl)]
    return near & (states[c] == UNKNOWN)


def _beside_surface(wide: np.ndarray, z0_index: int, resolution_m: float) -> np.ndarray:
    """Return, for the voxels of ``wide`` inside its halo (SEAL_RADIUS_VOXELS in x/y, one in z; its first
    layer has global z index ``z0_index``), whether an OCCUPIED voxel above ``SEAL_MIN_Z_M`` lies within
    SEAL_RADIUS_VOXELS in x/y (a square) in the same layer."""
    h = SEAL_RADIUS_VOXELS
    z_centres = (z0_index + np.arange(wide.shape[2]) + 0.5) * resolution_m
    src = ((wide == OCCUPIED) & (z_centres > SEAL_MIN_Z_M)[None, None, :])[:, :, 1:-1]
    # The square includes the voxel itself: an OCCUPIED voxel stays OCCUPIED either way. A square's
    # dilation is a maximum filter, separable by axis (mode constant: nothing lies past the box).
    near = ndimage.maximum_filter(src, size=(2 * h + 1, 2 * h + 1, 1), mode="constant", cval=False)
    return near[h:-h, h:-h] if h else near
