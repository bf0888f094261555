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
  frontier clusters (updated over the changed region only) and casts all the candidate poses of a
  cluster only when the cluster changed; of an unchanged cluster, only its best poses within sensor range
  of the changed region are cast again. Every returned gain is therefore current, but an unchanged
  cluster's ranking of its other candidates may be older than a fresh search's.

Gains are counts of ray-sampled voxels (``azimuth_bins`` x ``elevation_rays`` rays around the circle),
not volumes: a denser ray set counts more of the same space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from shared.boundary import Boundary
from shared.exploration.frontier_clusters import Cluster, FrontierClusters, FrontierSettings
from shared.exploration.goal_set import GoalSet
from shared.mapping import FREE
from shared.mapping.viewpoint_gain import (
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


@dataclass(frozen=True)
class _Candidates:
    """The ray-cast poses of one cluster version: xy (N, 2), best yaw (N,), gain (N,)."""

    xy: np.ndarray
    yaw_rad: np.ndarray
    gain: np.ndarray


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

    def gains(self, frontier: FrontierClusters, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return (best yaw (N,), its gain (N,)) of poses at ``xy`` (N, 2) on the frontier's state copy."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(xy) == 0:
            return np.zeros(0), np.zeros(0, dtype=np.int64)
        origins = np.column_stack([xy, np.full(len(xy), self.sensor.mount_height_m)])
        s = self.sensor
        binned = binned_gains(
            frontier.gain_states, frontier.lo_corner_m, frontier.resolution_m, origins, self.dirs,
            self.ray_bins, self.bins, s.min_range_m, s.max_range_m,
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
            self.ray_bins, self.bins, s.min_range_m, s.max_range_m,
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
    """``find_viewpoints`` with a memory: frontier clusters kept up to date incrementally and each
    cluster's candidate poses cast again only when the cluster changed (its tile was recomputed)."""

    def __init__(self, sensor: SensorSpec, settings: ViewpointSettings = ViewpointSettings()) -> None:
        self.settings = settings
        self.frontier = FrontierClusters(settings.frontier)
        self.caster = GainCaster(sensor, settings)
        self._cache: dict[tuple, _Candidates] = {}
        self.cast_clusters = 0  # clusters whose candidates the last call ray-cast
        # The x/y box that ``refresh`` changed since the last ``find``: its poses are cast again there.
        self._pending_box: tuple | None = None

    def find(
        self, vmap: VoxelMap, boundary: Boundary, unreachable: GoalSet, stand: StandGrid
    ) -> Viewpoints:
        """Return the viewpoints of ``vmap`` over ``boundary`` (see the module doc)."""
        self.frontier.update(vmap, boundary)
        clusters = self.frontier.clusters()
        s = self.settings
        cache: dict[tuple, _Candidates] = {}
        xyz, yaw, gain, owner = [], [], [], []
        self.cast_clusters = 0
        changed = _box_union(self._pending_box, self.frontier.changed_box_m)
        self._pending_box = None
        for k, c in enumerate(clusters):
            key = (c.tile, c.version, c.centroid)
            cand = self._cache.get(key)
            if cand is None:
                cand = self._cast(c, boundary, stand)
                self.cast_clusters += 1
            elif changed is not None:
                cand = self._recast_near(cand, changed)
            cache[key] = cand
            ok = (cand.gain >= s.min_gain_voxels) & stand.contains(cand.xy)
            if len(unreachable) and ok.any():
                ok &= ~_matches(unreachable, cand.xy)
            idx = np.flatnonzero(ok)
            idx = idx[np.argsort(-cand.gain[idx], kind="stable")][: s.keep_per_cluster]
            for i in idx:
                xyz.append((cand.xy[i, 0], cand.xy[i, 1], self.caster.sensor.mount_height_m))
                yaw.append(cand.yaw_rad[i])
                gain.append(cand.gain[i])
                owner.append(k)
        self._cache = cache
        if not gain:
            return Viewpoints.empty(clusters)
        return Viewpoints(
            np.asarray(xyz, dtype=float), np.asarray(yaw, dtype=float), np.asarray(gain, dtype=np.int64),
            np.asarray(owner, dtype=np.int64), clusters,
        )

    def refresh(self, vmap: VoxelMap, boundary: Boundary) -> None:
        """Bring the frontier up to date with ``vmap`` now, so that ``gain_at`` counts the latest frames;
        the next ``find`` still casts again the poses that see into what this changed."""
        self.frontier.update(vmap, boundary)
        self._pending_box = _box_union(self._pending_box, self.frontier.changed_box_m)

    def gain_at(self, x: float, y: float, yaw_rad: float) -> int:
        """Return the gain of one pose on the map as of the last ``find`` or ``refresh``."""
        return self.caster.gain_at(self.frontier, x, y, yaw_rad)

    def give_up_seen(self, x: float, y: float, yaw_rad: float) -> int:
        """The robot looked from pose (x, y, yaw): give up on the frontier voxels it should have seen there
        and did not (they count no gain from now on); return how many. Only the frontier: the unknown
        behind it was never in plain view, and giving it up too ended a cluttered hall at 94.8 %."""
        seen = self.caster.seen(self.frontier, x, y, yaw_rad)
        return self.frontier.give_up(seen & self.frontier.frontier)

    def _recast_near(self, cand: _Candidates, box: tuple) -> _Candidates:
        """Cast again the best poses (those that could be returned) that see into the changed ``box``: the
        cluster did not change, but what they see may have."""
        reach = self.caster.sensor.max_range_m
        (x0, y0), (x1, y1) = box
        xy = cand.xy
        near = (xy[:, 0] > x0 - reach) & (xy[:, 0] < x1 + reach)
        near &= (xy[:, 1] > y0 - reach) & (xy[:, 1] < y1 + reach)
        yaw, gain = cand.yaw_rad, cand.gain
        fresh = ~near  # poses out of reach of the change keep their gain
        while True:  # until the best poses are all current (a recast pose may drop out of the best)
            top = np.argsort(-gain, kind="stable")[: self.settings.keep_per_cluster]
            again = top[~fresh[top]]
            if len(again) == 0:
                return _Candidates(xy, yaw, gain)
            yaw, gain = yaw.copy(), gain.copy()
            yaw[again], gain[again] = self.caster.gains(self.frontier, xy[again])
            fresh[again] = True

    def _cast(self, c: Cluster, boundary: Boundary, stand: StandGrid) -> _Candidates:
        """Sample poses on rings around the cluster where the robot can stand, and cast their gains."""
        s = self.settings
        xy = ring_samples(c.centroid[:2], s.sample_radii_m, s.sample_directions)
        xy = xy[stand.contains(xy) & boundary.contains_xy(xy)]
        if len(xy) > s.max_candidates_per_cluster:  # spread the cast poses evenly over the samples
            pick = np.linspace(0, len(xy) - 1, s.max_candidates_per_cluster).round().astype(np.int64)
            xy = xy[np.unique(pick)]
        yaw, gain = self.caster.gains(self.frontier, xy)
        return _Candidates(xy, yaw, gain)


def ring_samples(centre_xy: tuple[float, float], radii_m: tuple[float, ...], directions: int) -> np.ndarray:
    """Return (len(radii) * directions, 2) points on rings around ``centre_xy``; each ring is turned by
    half a step against the one before, so that the rings do not line up."""
    step = 2.0 * math.pi / directions
    out = []
    for i, r in enumerate(radii_m):
        a = np.arange(directions) * step + (i % 2) * 0.5 * step
        out.append(np.column_stack([centre_xy[0] + r * np.cos(a), centre_xy[1] + r * np.sin(a)]))
    return np.concatenate(out)


def _box_union(a: tuple | None, b: tuple | None) -> tuple | None:
    """Return the x/y box ((x0, y0), (x1, y1)) holding both boxes; None stands for no box."""
    if a is None or b is None:
        return a if b is None else b
    (ax0, ay0), (ax1, ay1) = a
    (bx0, by0), (bx1, by1) = b
    return (min(ax0, bx0), min(ay0, by0)), (max(ax1, bx1), max(ay1, by1))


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
