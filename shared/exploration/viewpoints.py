"""Viewpoints: the poses (x, y, yaw) from which the sensor would see the most of the unknown, around each
frontier cluster (FUEL's viewpoint idea, not its code).

Public API (the robot's ``tour`` strategy, the server's routing coordinator and the done check use it):

- ``find_viewpoints(vmap, boundary, unreachable, stand, sensor, settings) -> Viewpoints``: candidate poses
  sampled on rings around each frontier cluster (shared/exploration/frontier_clusters.py), kept where the
  robot can stand (``stand``: known-free cells the planner reaches, see ``stand_grid``), inside the
  boundary and off the unreachable set. A pose's yaw is the heading that sees the most; its ``gain`` is
  the count of distinct unknown voxels of the area that the sensor's rays (its field of view, its
  min/max range, from its mount height) would cross from there (shared/mapping/viewpoint_gain.py). Only
  poses whose gain reaches ``settings.min_gain_voxels`` are returned, best first within each cluster.
- Done: no viewpoint left (``len(find_viewpoints(...)) == 0``) means no reachable pose with gain of at
  least ``MIN_VIEWPOINT_GAIN_VOXELS`` (or the settings' threshold) is left on the map in use.
- ``ViewpointFinder`` is the same with a memory: a robot that calls it every planning round keeps its
  frontier clusters (updated over the changed region only) and each cluster's sampled poses with their
  gains. A gain only falls as the map fills in (unknown voxels become known, rays stop sooner; an occupied
  voxel cleared again is the rare exception), so a gain cast on an older map is an upper bound; poses
  are cast again lazily, best bound first, until every pose that could be returned is current (``find``),
  or only for the clusters a caller names (``find(..., settle=False)`` then ``settle``). Every gain a
  settled cluster returns is therefore current, but its ranking of the other poses may rest on bounds.

Gains are counts of ray-sampled voxels (``azimuth_bins`` x ``elevation_rays`` rays around the circle),
not volumes: a denser ray set counts more of the same space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from shared.boundary import Boundary
from shared.exploration.frontier_clusters import Cluster, FrontierClusters, FrontierSettings
from shared.exploration.goal_set import GoalSet
from shared.mapping import FREE
from shared.mapping.viewpoint_gain import (
    GainWorkspace,
    binned_gains,
    circle_directions,
    seen_voxels,
    sensor_elevations_rad,
    window_gains,
)
from shared.mapping.voxel_map import VoxelMap
from shared.planning.grid import OccupancyGrid2D, nearest_free_cell
from shared.planning.planning_module import PlanningSettings
from shared.sensor import SensorSpec

# A viewpoint must reveal at least this many (ray-sampled) unknown voxels to be worth driving to; below it
# the area counts as explored. About 0.4 m of unseen floor strip or a hand-sized shadow at 5 cm.
MIN_VIEWPOINT_GAIN_VOXELS = 25
# The done check's threshold (oens's robots and the server's merged map): a viewpoint must see this many
# unknown voxels (ray-sampled) to keep the fleet going once Algorithm 1 has no candidate: 8 x the floor, a
# hole worth a trip (an unentered room sees thousands); finer remnants are what Algorithm 1's clusters
# already judged explored.
DONE_CHECK_MIN_GAIN_VOXELS = 8 * MIN_VIEWPOINT_GAIN_VOXELS
_EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)
# A changed cluster whose centroid moved at most this far (m, x/y) from an old cluster of its tile keeps that
# cluster's sampled poses: about a sample ring's spacing at its innermost radius (0.7 m * 2 pi / 12).
CARRY_POSES_M = 0.35
# A new ring sample this close (m) to a kept pose adds nothing: it sees what that pose sees.
SAME_POSE_M = 0.1
# The gain bound of a pose not cast yet: above any cast gain.
_UNCAST_GAIN = np.iinfo(np.int64).max
# Ranking keys hold a gain below this (a cast gain is at most rays x steps, far less; an uncast one caps
# here and still outranks every cast gain), so that cluster x limit + gain fits an int64.
_GAIN_KEY_LIMIT = 2**40


@dataclass(frozen=True)
class ViewpointSettings:
    """Where viewpoints are sampled (metres), how many are kept, and the gain's ray set and threshold."""

    sample_radii_m: tuple[float, ...] = (0.7, 1.2, 1.8, 2.4)  # rings around a cluster's centroid
    sample_directions: int = 12  # poses per ring
    max_candidates_per_cluster: int = 24  # poses ray-cast per cluster (spread evenly over the rings)
    keep_per_cluster: int = 3  # best poses returned per cluster
    azimuth_bins: int = 36  # rays around the circle (10 degree bins); the yaw's resolution
    elevation_rays: int = 7  # rays over the vertical field of view
    min_gain_voxels: int = MIN_VIEWPOINT_GAIN_VOXELS
    frontier: FrontierSettings = FrontierSettings()

    def __post_init__(self) -> None:
        if not self.sample_radii_m or min(self.sample_radii_m) <= 0.0:
            raise ValueError("sample_radii_m must be positive")
        if min(self.sample_directions, self.max_candidates_per_cluster, self.keep_per_cluster) < 1:
            raise ValueError("sample_directions, max_candidates_per_cluster, keep_per_cluster must be >= 1")
        if self.azimuth_bins < 4 or self.elevation_rays < 1 or self.min_gain_voxels < 0:
            raise ValueError("need azimuth_bins >= 4, elevation_rays >= 1, min_gain_voxels >= 0")


@dataclass(frozen=True)
class StandGrid:
    """Cells a robot's centre may stand on: ``mask`` bool (nx, ny) indexed [ix, iy], cell [0, 0]'s lower
    corner at ``origin_xy`` (m)."""

    mask: np.ndarray
    origin_xy: tuple[float, float]
    resolution_m: float

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Return a bool per (N, 2) point: does it lie on a standing cell."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ij = np.floor((xy - np.asarray(self.origin_xy, dtype=float)) / self.resolution_m).astype(np.int64)
        nx, ny = self.mask.shape
        ok = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
        out = np.zeros(len(xy), dtype=bool)
        out[ok] = self.mask[ij[ok, 0], ij[ok, 1]]
        return out


def stand_grid(
    grid: OccupancyGrid2D,
    blocked: np.ndarray,
    starts_xy: list[tuple[float, float]],
    escape_radius_m: float = PlanningSettings.escape_radius_m,
) -> StandGrid:
    """Return the known-FREE, unblocked cells of ``grid`` connected (8-neighbours, over unblocked cells,
    unknown ones included as the planner allows) to any of ``starts_xy``; ``blocked`` is the planner's
    inflated mask (PlanningModule.blocked). A start on a blocked cell counts from the free cell the planner
    backs out to (within ``escape_radius_m``): the robot's own cell is often inflated after a close pass,
    and an empty grid there once read as "nothing left" and ended a run at 81 %."""
    open_ = ~np.asarray(blocked, dtype=bool)
    labels, _ = ndimage.label(open_, structure=_EIGHT_CONNECTED)
    keep = np.zeros(labels.max() + 1, dtype=bool)
    for x, y in starts_xy:
        i, j = grid.world_to_cell(x, y)
        if not grid.in_bounds(i, j):
            continue
        if labels[i, j] == 0:
            esc = nearest_free_cell(~open_, (i, j), int(escape_radius_m / grid.resolution_m))
            if esc is None:
                continue
            i, j = esc
        keep[labels[i, j]] = True
    keep[0] = False
    mask = keep[labels] & (grid.cells == FREE)
    return StandGrid(mask, (float(grid.origin_xy[0]), float(grid.origin_xy[1])), grid.resolution_m)


@dataclass(frozen=True)
class Viewpoints:
    """K viewpoints: ``xyz`` (K, 3) m (z: the sensor's mount height), ``yaw_rad`` (K,), ``gain`` (K,) voxel
    counts, ``cluster`` (K,) index into ``clusters``."""

    xyz: np.ndarray
    yaw_rad: np.ndarray
    gain: np.ndarray
    cluster: np.ndarray
    clusters: list[Cluster] = field(default_factory=list)
    # Per viewpoint: is its gain cast on the current map (None: all are)? A stale gain is an upper bound.
    fresh: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.gain)

    @classmethod
    def empty(cls, clusters: list[Cluster] | None = None) -> Viewpoints:
        """Return no viewpoints."""
        return cls(np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                   clusters or [])

    def best_per_cluster(self) -> np.ndarray:
        """Return the index of the highest-gain viewpoint of each cluster that has one, in cluster order."""
        out = []
        for c in np.unique(self.cluster):
            members = np.flatnonzero(self.cluster == c)
            out.append(int(members[np.argmax(self.gain[members])]))
        return np.asarray(out, dtype=np.int64)


@dataclass
class _Candidates:
    """The sampled poses of one cluster version: xy (N, 2), best yaw (N,), gain (N,), and whether each
    gain was cast on the current map (``fresh``); a stale gain is the pose's gain on an older map."""

    xy: np.ndarray
    yaw_rad: np.ndarray
    gain: np.ndarray
    fresh: np.ndarray

    @classmethod
    def uncast(cls, xy: np.ndarray) -> _Candidates:
        """Return poses at ``xy`` not cast yet: their gain bound is unlimited."""
        n = len(xy)
        return cls(xy, np.zeros(n), np.full(n, _UNCAST_GAIN, dtype=np.int64), np.zeros(n, dtype=bool))


class _Pool:
    """One find's poses of every cluster as flat arrays (rows grouped by cluster, ``owner`` the cluster
    index), so that ranking and casting run over all clusters at once; ``eligible`` and ``top`` are bool
    per row (may be returned; among its cluster's best eligible)."""

    def __init__(self, sizes) -> None:
        self.sizes = np.asarray(sizes, dtype=np.int64)
        self.starts = np.cumsum(self.sizes) - self.sizes
        self.owner = np.repeat(np.arange(len(self.sizes)), self.sizes)
        n = int(self.sizes.sum())
        self.xy, self.yaw_rad = np.zeros((n, 2)), np.zeros(n)
        self.gain, self.fresh = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=bool)
        self.eligible, self.top = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)

    @classmethod
    def assemble(cls, old: _Pool, source: np.ndarray, sampled: dict[int, _Candidates]) -> _Pool:
        """Return the pool whose cluster k holds the rows of ``old``'s cluster ``source[k]`` (copied), or,
        where ``source[k]`` is -1, the poses ``sampled[k]``."""
        kept = np.flatnonzero(source >= 0)
        sizes = np.zeros(len(source), dtype=np.int64)
        sizes[kept] = old.sizes[source[kept]]
        for k, cand in sampled.items():
            sizes[k] = len(cand.xy)
        pool = cls(sizes)
        src = _ranges(old.starts[source[kept]], sizes[kept])
        dst = _ranges(pool.starts[kept], sizes[kept])
        pool.xy[dst], pool.yaw_rad[dst] = old.xy[src], old.yaw_rad[src]
        pool.gain[dst], pool.fresh[dst] = old.gain[src], old.fresh[src]
        for k, cand in sampled.items():
            sl = slice(int(pool.starts[k]), int(pool.starts[k] + sizes[k]))
            pool.xy[sl], pool.yaw_rad[sl], pool.gain[sl], pool.fresh[sl] = (
                cand.xy, cand.yaw_rad, cand.gain, cand.fresh)
        return pool

    def cluster(self, k: int, rows: np.ndarray) -> _Candidates:
        """Return those of cluster ``k``'s poses that ``rows`` (bool per row) selects (copied)."""
        sl = slice(int(self.starts[k]), int(self.starts[k] + self.sizes[k]))
        pick = rows[sl]
        return _Candidates(self.xy[sl][pick], self.yaw_rad[sl][pick], self.gain[sl][pick],
                           self.fresh[sl][pick])

    def set_eligible(self, stand: StandGrid, unreachable: GoalSet) -> None:
        """Mark the rows on ``stand`` and off the unreachable set."""
        ok = stand.contains(self.xy)
        if len(unreachable) and ok.any():
            ok[ok] = ~_matches(unreachable, self.xy[ok])
        self.eligible = ok

    def rank(self, clusters: np.ndarray, keep: int) -> None:
        """Set ``top`` over the rows of ``clusters`` (bool per cluster): the ``keep`` eligible rows of each
        with the highest gain (the first on ties)."""
        mine = clusters[self.owner]
        self.top[mine] = False
        rows = _by_cluster_then_gain(self, np.flatnonzero(self.eligible & mine))
        first = np.ones(len(rows), dtype=bool)
        first[1:] = self.owner[rows[1:]] != self.owner[rows[:-1]]
        group_start = np.maximum.accumulate(np.where(first, np.arange(len(rows)), 0))
        self.top[rows[np.arange(len(rows)) - group_start < keep]] = True

    def top_order(self) -> np.ndarray:
        """Return the ``top`` rows, cluster by cluster, best first."""
        return _by_cluster_then_gain(self, np.flatnonzero(self.top))


def _by_cluster_then_gain(pool: _Pool, rows: np.ndarray) -> np.ndarray:
    """Return ``rows`` sorted by cluster, then gain (highest first), then row."""
    # One stable sort on a combined key (cluster major, gain descending minor); rows start in row order.
    gain = np.minimum(pool.gain[rows], _GAIN_KEY_LIMIT - 1)
    key = pool.owner[rows] * _GAIN_KEY_LIMIT + (_GAIN_KEY_LIMIT - 1 - gain)
    return rows[np.argsort(key, kind="stable")]


def _ranges(starts: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Return the concatenated index ranges [start, start + size) in order."""
    total = int(sizes.sum())
    offsets = np.cumsum(sizes) - sizes
    return np.repeat(starts - offsets, sizes) + np.arange(total)


class GainCaster:
    """The sensor's full-circle ray set and the yaw window of its field of view."""

    def __init__(self, sensor: SensorSpec, settings: ViewpointSettings) -> None:
        self.sensor = sensor
        self.bins = settings.azimuth_bins
        self.dirs, self.ray_bins = circle_directions(
            self.bins, sensor_elevations_rad(sensor.vfov_deg, settings.elevation_rays)
        )
        self.bin_rad = 2.0 * math.pi / self.bins
        self.window = max(1, round(math.radians(sensor.hfov_deg) / self.bin_rad))
        # A window of w bins summed from bin a - w//2 is centred this many bins past a.
        self.centre_offset_bins = (2 * -(self.window // 2) + self.window - 1) / 2.0
        self.workspace = GainWorkspace()

    def gains(self, frontier: FrontierClusters, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (best yaw (N,), its gain (N,)) of poses at ``xy`` (N, 2) on the frontier's state copy."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(xy) == 0:
            return np.zeros(0), np.zeros(0, dtype=np.int64)
        origins = np.column_stack([xy, np.full(len(xy), self.sensor.mount_height_m)])
        s = self.sensor
        binned = binned_gains(
            frontier.gain_states, frontier.lo_corner_m, frontier.resolution_m, origins, self.dirs,
            self.ray_bins, self.bins, s.min_range_m, s.max_range_m, self.workspace,
        )
        win = window_gains(binned, self.window)
        best = np.argmax(win, axis=1)
        yaw = (best + self.centre_offset_bins) * self.bin_rad
        return np.arctan2(np.sin(yaw), np.cos(yaw)), win[np.arange(len(xy)), best]

    def gain_at(self, frontier: FrontierClusters, x: float, y: float, yaw_rad: float) -> int:
        """Return the gain of the pose (x, y, yaw): the window of bins nearest the yaw."""
        origins = np.array([[x, y, self.sensor.mount_height_m]])
        s = self.sensor
        binned = binned_gains(
            frontier.gain_states, frontier.lo_corner_m, frontier.resolution_m, origins, self.dirs,
            self.ray_bins, self.bins, s.min_range_m, s.max_range_m, self.workspace,
        )
        return int(window_gains(binned, self.window)[0, self._bin_of(yaw_rad)])

    def _bin_of(self, yaw_rad: float) -> int:
        """Return the bin whose window is centred nearest ``yaw_rad``."""
        return int(round(yaw_rad / self.bin_rad - self.centre_offset_bins)) % self.bins

    def seen(self, frontier: FrontierClusters, x: float, y: float, yaw_rad: float) -> np.ndarray:
        """Return the mask of the unknown voxels the pose (x, y, yaw) counts as gain."""
        a = self._bin_of(yaw_rad)
        window = [(a + k) % self.bins for k in range(-(self.window // 2), -(self.window // 2) + self.window)]
        dirs = self.dirs[np.isin(self.ray_bins, window)]
        s = self.sensor
        origin = np.array([x, y, s.mount_height_m])
        return seen_voxels(frontier.gain_states, frontier.lo_corner_m, frontier.resolution_m, origin, dirs,
                           s.min_range_m, s.max_range_m)


class ViewpointFinder:
    """``find_viewpoints`` with a memory: frontier clusters kept up to date incrementally, and each
    cluster's sampled poses kept with their gains. A pose's gain only falls as the map fills in (its unknown
    voxels become known, its rays stop sooner), so a gain cast on an older map is an upper bound: the
    poses are cast again lazily, best bound first, until every pose that could be returned is current
    (lazy greedy evaluation). A changed cluster keeps the poses of the cluster it grew from (same tile,
    centroid within ``CARRY_POSES_M``) as such bounds, and only its new ring samples are cast at once."""

    def __init__(self, sensor: SensorSpec, settings: ViewpointSettings = ViewpointSettings()) -> None:
        self.settings = settings
        self.frontier = FrontierClusters(settings.frontier)
        self.caster = GainCaster(sensor, settings)
        # Each cluster version's index in ``_pool`` (key: tile, version, centroid).
        self._index: dict[tuple, int] = {}
        self.cast_clusters = 0  # clusters whose poses the last call sampled anew (none carried over)
        self.cast_poses = 0  # poses the last call ray-cast
        # The last find's clusters and their poses (``settle`` casts more of them).
        self._clusters: list[Cluster] = []
        self._pool = _Pool([])

    def find(
        self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, stand: StandGrid, settle: bool = True
    ) -> Viewpoints:
        """Return the viewpoints of ``vmap`` over ``boundary`` (see the module doc). With ``settle`` False,
        poses cast on an older map are not cast again: their gains are upper bounds (``Viewpoints.fresh``
        says which), for a caller that settles only the clusters it needs (``settle``)."""
        self.frontier.update(vmap, boundary)
        if self.frontier.rebuilt:  # a new area or map: old gains bound nothing (the area may have grown)
            self._index = {}
        clusters = self.frontier.clusters()
        changed = self.frontier.take_changes()
        self.cast_clusters = self.cast_poses = 0
        before: dict[tuple, list] = {}
        for key, k in self._index.items():
            before.setdefault(key[0], []).append((key[2], k))
        keys = [(c.tile, c.version, c.centroid) for c in clusters]
        source = np.asarray([self._index.get(key, -1) for key in keys], dtype=np.int64)
        sampled = self._sample(clusters, np.flatnonzero(source < 0).tolist(), boundary, stand, before)
        self._pool = pool = _Pool.assemble(self._pool, source, sampled)
        self._clusters, self._index = clusters, {key: k for k, key in enumerate(keys)}
        pool.fresh[(source[pool.owner] >= 0) & self._near(pool.xy, changed)] = False
        pool.set_eligible(stand, unreachable)
        self._settle(np.ones(len(clusters), dtype=bool), cast_stale=settle)
        return self._viewpoints()

    def settle(self, cluster_ids) -> Viewpoints:
        """Cast again the stale best poses of these clusters (indices into the last ``find``'s clusters)
        until they are current; return the last ``find``'s viewpoints so updated."""
        which = np.zeros(len(self._clusters), dtype=bool)
        which[np.asarray(cluster_ids, dtype=np.int64)] = True
        self._settle(which, cast_stale=True)
        return self._viewpoints()

    def refresh(self, vmap: VoxelMap, boundary: Boundary) -> None:
        """Bring the frontier up to date with ``vmap`` now, so that ``gain_at`` counts the latest frames;
        the next ``find`` still casts again the poses that see into what this changed (the frontier keeps
        the changes until ``find`` takes them)."""
        self.frontier.update(vmap, boundary)
        if self.frontier.rebuilt:
            self._index = {}

    def gain_at(self, x: float, y: float, yaw_rad: float) -> int:
        """Return the gain of one pose on the map as of the last ``find`` or ``refresh``."""
        return self.caster.gain_at(self.frontier, x, y, yaw_rad)

    def give_up_seen(self, x: float, y: float, yaw_rad: float) -> int:
        """The robot looked from pose (x, y, yaw): give up on the frontier voxels it should have seen there
        and did not (they count no gain from now on); return how many. Only the frontier: the unknown
        behind it was never in plain view, and giving it up too ended a cluttered hall at 94.8 %."""
        seen = self.caster.seen(self.frontier, x, y, yaw_rad)
        return self.frontier.give_up(seen & self.frontier.frontier)

    def _near(self, xy: np.ndarray, changed_xy: np.ndarray) -> np.ndarray:
        """Return a bool per pose (``xy`` (N, 2) m): could its rays reach a changed column (centres
        ``changed_xy``, m)."""
        out = np.zeros(len(xy), dtype=bool)
        if not len(changed_xy) or not len(xy):
            return out
        # A ray of max range reaches a column whose centre lies up to half a column's diagonal farther.
        reach = self.caster.sensor.max_range_m + self.frontier.resolution_m
        lo, hi = changed_xy.min(axis=0) - reach, changed_xy.max(axis=0) + reach
        box = np.flatnonzero(np.all((xy >= lo) & (xy <= hi), axis=1))
        if len(box):
            d, _ = cKDTree(changed_xy).query(xy[box], distance_upper_bound=reach)
            out[box] = np.isfinite(d)
        return out

    def _settle(self, which: np.ndarray, cast_stale: bool) -> None:
        """Cast the poses of the clusters ``which`` (bool per cluster) lazily until each one's best eligible
        poses (standing, not unreachable; at most ``keep_per_cluster``) are all cast, and, with
        ``cast_stale``, all current."""
        pool, keep = self._pool, self.settings.keep_per_cluster
        mine = which[pool.owner]
        dirty = which  # the clusters whose ranking may have changed: only they are ranked again
        while True:
            pool.rank(dirty, keep)
            again = pool.top & mine & ~pool.fresh if cast_stale else np.zeros(len(mine), dtype=bool)
            uncast = pool.eligible & (pool.gain == _UNCAST_GAIN)
            # An uncast pose outranks any cast one: a cluster with one among its best casts all of them.
            has_uncast = np.zeros(len(which), dtype=bool)
            has_uncast[pool.owner[pool.top & uncast & mine]] = True
            again |= uncast & has_uncast[pool.owner]
            rows = np.flatnonzero(again)
            if len(rows) == 0:
                return
            pool.yaw_rad[rows], pool.gain[rows] = self.caster.gains(self.frontier, pool.xy[rows])
            pool.fresh[rows] = True
            self.cast_poses += len(rows)
            dirty = np.zeros(len(which), dtype=bool)
            dirty[pool.owner[rows]] = True

    def _viewpoints(self) -> Viewpoints:
        """Return the best poses (``_pool.top``) whose gain reaches the threshold, cluster by cluster."""
        pool = self._pool
        rows = pool.top_order()
        rows = rows[pool.gain[rows] >= self.settings.min_gain_voxels]
        if len(rows) == 0:
            return Viewpoints.empty(self._clusters)
        z = np.full(len(rows), self.caster.sensor.mount_height_m)
        return Viewpoints(np.column_stack([pool.xy[rows], z]), pool.yaw_rad[rows].astype(float),
                          pool.gain[rows].astype(np.int64), pool.owner[rows].astype(np.int64), self._clusters,
                          pool.fresh[rows].copy())

    def _sample(self, clusters: list[Cluster], new: list[int], boundary: Boundary, stand: StandGrid,
                before: dict[tuple, list]) -> dict[int, _Candidates]:
        """Return the poses of the new cluster versions (indices ``new``): rings around each centroid where
        the robot can stand, plus, as bounds, the poses of the tile's old cluster it grew from (see the
        class doc); ``before`` holds each old tile's (centroid, old pool index)."""
        if not new:
            return {}
        s = self.settings
        offsets = ring_samples((0.0, 0.0), s.sample_radii_m, s.sample_directions)
        centres = np.asarray([clusters[k].centroid[:2] for k in new], dtype=float)
        rings = centres[:, None, :] + offsets[None, :, :]  # (clusters, samples, 2), tested in one batch
        flat = rings.reshape(-1, 2)
        ok = (stand.contains(flat) & boundary.contains_xy(flat)).reshape(len(new), -1)
        old_inside = None  # which old poses lie in the boundary (computed once, if any cluster carries)
        out = {}
        for row, k in enumerate(new):
            xy = rings[row][ok[row]]
            old_k = _carried(clusters[k], before.get(clusters[k].tile, []))
            if old_k is None:
                self.cast_clusters += 1
                out[k] = _Candidates.uncast(_spread(xy, s.max_candidates_per_cluster))
                continue
            if old_inside is None:
                old_inside = boundary.contains_xy(self._pool.xy)
            out[k] = self._grown(self._pool.cluster(old_k, old_inside), xy)
        return out

    def _grown(self, carried: _Candidates, xy: np.ndarray) -> _Candidates:
        """Return a grown cluster's poses: the old cluster's (``carried``, now stale bounds) and the ring
        samples ``xy`` not already held (within SAME_POSE_M), up to the cap."""
        if len(carried.xy) and len(xy):
            d = np.hypot(xy[:, None, 0] - carried.xy[None, :, 0], xy[:, None, 1] - carried.xy[None, :, 1])
            xy = xy[d.min(axis=1) > SAME_POSE_M]
        room = max(0, self.settings.max_candidates_per_cluster - len(carried.xy))
        new = _Candidates.uncast(_spread(xy, room))
        return _Candidates(np.concatenate([carried.xy, new.xy]),
                           np.concatenate([carried.yaw_rad, new.yaw_rad]),
                           np.concatenate([carried.gain, new.gain]),
                           np.concatenate([np.zeros(len(carried.xy), dtype=bool), new.fresh]))


def _carried(c: Cluster, before: list) -> int | None:
    """Return the old pool index of the old cluster (of ``before``: (centroid, index) of its tile) nearest
    ``c``'s centroid within CARRY_POSES_M, or None."""
    best, best_d = None, CARRY_POSES_M
    for centroid, k in before:
        d = math.hypot(centroid[0] - c.centroid[0], centroid[1] - c.centroid[1])
        if d <= best_d:
            best, best_d = k, d
    return best


def _spread(xy: np.ndarray, count: int) -> np.ndarray:
    """Return at most ``count`` of the points, spread evenly over their order."""
    if len(xy) <= count:
        return xy
    if count <= 0:
        return xy[:0]
    pick = np.linspace(0, len(xy) - 1, count).round().astype(np.int64)
    return xy[np.unique(pick)]


def ring_samples(centre_xy: tuple[float, float], radii_m: tuple[float, ...], directions: int) -> np.ndarray:
    """Return (len(radii) * directions, 2) points on rings around ``centre_xy``; each ring is turned by
    half a step against the one before, so that the rings do not line up."""
    step = 2.0 * math.pi / directions
    out = []
    for i, r in enumerate(radii_m):
        a = np.arange(directions) * step + (i % 2) * 0.5 * step
        out.append(np.column_stack([centre_xy[0] + r * np.cos(a), centre_xy[1] + r * np.sin(a)]))
    return np.concatenate(out)


def _matches(goals: GoalSet, xy: np.ndarray) -> np.ndarray:
    """Return a bool per point: does it match a goal of the set."""
    kept = goals.filter(xy)
    if len(kept) == len(xy):
        return np.zeros(len(xy), dtype=bool)
    return np.array([goals.contains(p) for p in xy], dtype=bool)


def find_viewpoints(
    vmap: VoxelMap,
    boundary: Boundary,
    unreachable: GoalSet,
    stand: StandGrid,
    sensor: SensorSpec | None = None,
    settings: ViewpointSettings | None = None,
) -> Viewpoints:
    """Return the viewpoints of ``vmap`` over ``boundary`` from scratch (see the module doc); ``sensor``
    and ``settings`` default to SensorSpec() and ViewpointSettings()."""
    finder = ViewpointFinder(sensor or SensorSpec(), settings or ViewpointSettings())
    return finder.find(vmap, boundary, unreachable, stand)
