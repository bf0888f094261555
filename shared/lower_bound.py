"""A provable lower bound on exploration time (docs/lower-bound.md): each voxel's earliest-see time.

For every voxel of the explorable volume, the least time in which any robot could stand where its sensor
sees the voxel: a lower bound on the shortest floor path from the robots' starts to such a place, over the
robots' top speed. Every choice is generous, so the time never exceeds the true earliest-see time:

* the travel distance is an 8-connected grid distance over a floor wider than the true one, divided by the
  grid metric's worst overestimate of the Euclidean length (``OCTILE_OVERESTIMATE``), less the snaps of
  both ends to their cells (``floor_distance_lb_m``);
* the sensor may face any yaw, sees in every azimuth, to its full range plus a slack, within its vertical
  field of view taken at its widest, and regardless of its minimum range;
* occlusion counts only obstacles that certainly block a ray: a solid prism whose height covers every
  height the ray passes between the sensor and the voxel, shrunk by the voxel's half-diagonal (any point
  of the voxel may be the one seen), and only beyond its farthest point in a whole sector of azimuths;
* the robot's possible positions are sampled (sectors and radial steps), and every sample takes the least
  distance of any floor place within the sampling's reach (``origin_distance_field``), so sampling can
  only lower a time.

``lower_bound_s(p)`` is the p-quantile of those times: no fleet can have explored p of the volume sooner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from shared.sensor import SensorSpec
from shared.world import Box, Cylinder, Obstacle, Sphere

# The 8-connected grid (octile) distance exceeds the Euclidean one by at most this factor (at 22.5 deg).
OCTILE_OVERESTIMATE = math.sqrt(4.0 - 2.0 * math.sqrt(2.0))
NEVER = np.inf  # the earliest-see time of a voxel no sample reaches
EDGE_ROUNDING = 1e-6  # a vertex this close (in sectors) to a sector edge counts in both sectors


@dataclass(frozen=True)
class LowerBoundSettings:
    """How finely the bound samples; lengths in metres. Coarser is faster and looser, never invalid."""

    sectors: int = 180  # azimuth sectors around each voxel column (2 deg each)
    sample_step_m: float = 0.05  # radial step of the samples along a sector's middle ray
    # The floor counted as reachable: the robot centre's clearance may be this much below the body's radius
    # (contact with an obstacle, the floor grid's cells) without the bound losing a path.
    floor_margin_m: float = 0.05
    disc_sides: int = 16  # sides of the polygon inscribed in a round obstacle's shrunk footprint
    range_slack_m: float = 0.001  # added to the sensor's range (float32 rounding of the map's points)

    def __post_init__(self) -> None:
        if self.sectors < 8 or self.sample_step_m <= 0 or self.floor_margin_m < 0 or self.disc_sides < 3:
            raise ValueError(f"bad lower-bound settings: {self}")


@dataclass(frozen=True)
class Prism:
    """A solid that certainly blocks: a convex footprint (K, 2) counter-clockwise, over heights [lo, hi] m."""

    footprint: np.ndarray
    z_lo_m: float
    z_hi_m: float


@dataclass(frozen=True)
class LowerBound:
    """The earliest-see times (seconds, ascending) of every explorable voxel; ``unwitnessed`` had none."""

    times_s: np.ndarray
    unwitnessed: int = 0
    tour_s: float = 0.0  # seeing all of it takes at least this (shared/tour_bound.py; 0: not computed)
    tour_sets: int = 0  # the disjoint seeing sets that bound used

    def lower_bound_s(self, fraction: float) -> float:
        """Return the least time by which ``fraction`` (0..1] of the explorable volume can have been seen;
        for all of it, also no sooner than the tour over disjoint seeing sets."""
        n = len(self.times_s)
        if n == 0:
            return 0.0
        if not 0.0 < fraction <= 1.0:
            raise ValueError(f"a lower bound needs a fraction in (0, 1], got {fraction}")
        k = max(1, math.ceil(fraction * n - 1e-9 * n))  # the k-th earliest voxel must have been seen
        quantile = float(self.times_s[min(k, n) - 1])
        return max(quantile, self.tour_s) if k >= n else quantile


def box_prism(center, size, yaw_deg: float, shrink_m: float) -> Prism | None:
    """Return a box's footprint shrunk by ``shrink_m`` on every side (None when nothing is left)."""
    hx, hy = size[0] / 2 - shrink_m, size[1] / 2 - shrink_m
    if hx <= 0 or hy <= 0:
        return None
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    xy = local @ np.array([[c, s], [-s, c]]) + np.array(center[:2])
    return Prism(xy, center[2] - size[2] / 2, center[2] + size[2] / 2)


def disc_prism(cx: float, cy: float, radius_m: float, z_lo: float, z_hi: float, sides: int) -> Prism | None:
    """Return the polygon inscribed in a disc (inside it, so it blocks no more than the disc)."""
    if radius_m <= 0 or z_hi < z_lo:
        return None
    a = np.arange(sides) * (2.0 * math.pi / sides)
    return Prism(np.column_stack([cx + radius_m * np.cos(a), cy + radius_m * np.sin(a)]), z_lo, z_hi)


def obstacle_prisms(
    obstacles: list[Obstacle] | tuple[Obstacle, ...],
    layer_intervals: list[tuple[float, float]],
    shrink_m: float,
    round_scale: float,
    sides: int,
) -> list[Prism]:
    """Return the prisms that certainly block: every obstacle's footprint shrunk by ``shrink_m``.

    Round obstacles first scale their radius by ``round_scale`` (the renderer's polygons lie inside the
    true circle). A sphere's solid over a height interval is a disc only as wide as its chord at the
    interval's farther end, so a sphere gives one prism per interval of ``layer_intervals``."""
    out: list[Prism | None] = []
    for ob in obstacles:
        if isinstance(ob, Box):
            out.append(box_prism(ob.center, ob.size, ob.yaw_deg, shrink_m))
        elif isinstance(ob, Cylinder):
            cx, cy, cz = ob.center
            r = ob.radius * round_scale - shrink_m
            out.append(disc_prism(cx, cy, r, cz - ob.height / 2, cz + ob.height / 2, sides))
        elif isinstance(ob, Sphere):
            cx, cy, cz = ob.center
            r = ob.radius * round_scale * round_scale  # a latitude-longitude mesh sags in both angles
            for lo, hi in layer_intervals:
                m = max(abs(lo - cz), abs(hi - cz))
                if m < r:
                    out.append(disc_prism(cx, cy, math.sqrt(r * r - m * m) - shrink_m, lo, hi, sides))
    return [p for p in out if p is not None]


class FloorGraph:
    """The 8-connected graph of a floor's cells, built once for many distance fields."""

    def __init__(self, free: np.ndarray, cell_m: float) -> None:
        self.free, self.cell_m = free, cell_m
        nx, ny = free.shape
        idx = np.full((nx + 2, ny + 2), -1, dtype=np.int64)  # padded by one cell of nothing on every side
        idx[1:-1, 1:-1][free] = np.arange(int(free.sum()))
        self.index = idx[1:-1, 1:-1]
        rows, cols, w = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            there = idx[1 + di : 1 + di + nx, 1 + dj : 1 + dj + ny]
            both = (self.index >= 0) & (there >= 0)
            rows.append(self.index[both])
            cols.append(there[both])
            w.append(np.full(int(both.sum()), math.hypot(di, dj) * cell_m))
        n = int(free.sum())
        edges = (np.concatenate(rows), np.concatenate(cols))
        self.graph = coo_matrix((np.concatenate(w), edges), shape=(n, n)).tocsr()

    def distance_lb_m(self, sources: list[tuple[int, int]] | np.ndarray) -> np.ndarray:
        """Return ``floor_distance_lb_m`` from the (K, 2) source cells (off-floor ones ignored)."""
        nx, ny = self.free.shape
        on = [(int(i), int(j)) for i, j in sources if 0 <= i < nx and 0 <= j < ny]
        src = [int(self.index[i, j]) for i, j in on if self.index[i, j] >= 0]
        out = np.full(self.free.shape, np.inf)
        if not src:
            return out
        d = dijkstra(self.graph, directed=False, indices=src, min_only=True)
        snap_m = math.sqrt(2.0) * self.cell_m  # each end: within half a cell diagonal of its cell's centre
        out[self.free] = np.maximum(d / OCTILE_OVERESTIMATE - snap_m, 0.0)
        return out


def floor_distance_lb_m(free: np.ndarray, cell_m: float, sources: list[tuple[int, int]]) -> np.ndarray:
    """Return, per floor cell, a lower bound (m) on the shortest path length from the nearest source point.

    ``free`` is the (wider than true) floor; the 8-connected grid distance between cell centres is divided
    by ``OCTILE_OVERESTIMATE`` and less the snap of both ends to their cell centres; inf off the floor."""
    return FloorGraph(free, cell_m).distance_lb_m(sources)


def origin_distance_field(distance_m: np.ndarray, cell_m: float, reach_m: float) -> np.ndarray:
    """Return per cell the least ``distance_m`` of the cells whose centres lie within ``reach_m`` of it."""
    r = int(math.ceil(reach_m / cell_m))
    ii, jj = np.mgrid[-r : r + 1, -r : r + 1]
    footprint = np.hypot(ii, jj) * cell_m <= reach_m + 1e-9
    return ndimage.minimum_filter(distance_m, footprint=footprint, mode="constant", cval=np.inf)


@dataclass(frozen=True)
class Layers:
    """Per voxel layer: the height interval a ray must cross, and the horizontal reach (m) of the sensor."""

    cover_lo: np.ndarray
    cover_hi: np.ndarray
    reach_lo_m: np.ndarray
    reach_hi_m: np.ndarray


def layer_reach(
    z_lo: np.ndarray, z_hi: np.ndarray, sensor: SensorSpec, shrink_m: float, slack_m: float
) -> Layers:
    """Return each layer's covering interval and where (horizontally, from its voxel centre) a seeing sensor
    can stand: within the range less the height difference, outside the steepest ray's cone."""
    h = sensor.mount_height_m
    dz = np.maximum.reduce([np.zeros_like(z_lo), z_lo - h, h - z_hi])  # nearest height difference
    rng = sensor.max_range_m + slack_m
    tan_v = math.tan(math.radians(sensor.vfov_deg) / 2.0)  # steepest ray of any column of the image
    hi = np.where(dz <= rng, np.sqrt(np.maximum(rng * rng - dz * dz, 0.0)) + shrink_m, -1.0)
    lo = np.maximum(dz / tan_v - shrink_m, 0.0)
    return Layers(np.minimum(h, z_lo), np.maximum(h, z_hi), lo, hi)


def pack_prisms(prisms: list[Prism]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (vertices (V, 2), offsets (P + 1), z (P, 2)) for the kernel."""
    if not prisms:
        return np.zeros((0, 2)), np.zeros(1, dtype=np.int64), np.zeros((0, 2))
    verts = np.concatenate([p.footprint for p in prisms]).astype(np.float64)
    offsets = np.concatenate([[0], np.cumsum([len(p.footprint) for p in prisms])]).astype(np.int64)
    z = np.array([[p.z_lo_m, p.z_hi_m] for p in prisms], dtype=np.float64)
    return verts, offsets, z


@dataclass(frozen=True)
class Motion:
    """The robot's limits from rest: top speed and acceleration, linear (m/s, m/s2), yaw (rad/s, rad/s2)."""

    max_speed_mps: float
    max_accel_mps2: float
    max_yaw_rate_radps: float
    max_yaw_accel_radps2: float


def earliest_see_s(
    columns_xy: np.ndarray,
    layers: Layers,
    prisms: list[Prism],
    origin_m: np.ndarray,
    start_yaws_rad: np.ndarray,
    corner_xy: np.ndarray,
    cell_m: float,
    sensor: SensorSpec,
    motion: Motion,
    shrink_m: float,
    s: LowerBoundSettings,
) -> np.ndarray:
    """Return (C, Z) earliest-see times (s): for each voxel column and layer, over the robots (``origin_m``
    (R, nx, ny) their floor distances, ``start_yaws_rad`` (R,) their start headings) and the places that
    could see a point of the voxel, the least of max(time to drive there, time to turn to face it); inf
    where no place could (see the module docstring)."""
    verts, offsets, z = pack_prisms(prisms)
    out = np.full((len(columns_xy), len(layers.cover_lo)), np.inf)
    _columns_kernel(
        np.ascontiguousarray(columns_xy, dtype=np.float64), layers.cover_lo, layers.cover_hi,
        layers.reach_lo_m, layers.reach_hi_m, verts, offsets, z, np.ascontiguousarray(origin_m),
        np.asarray(start_yaws_rad, dtype=np.float64), float(corner_xy[0]), float(corner_xy[1]), cell_m,
        s.sectors, s.sample_step_m, shrink_m, math.radians(sensor.hfov_deg) / 2.0, motion.max_speed_mps,
        motion.max_accel_mps2, motion.max_yaw_rate_radps, motion.max_yaw_accel_radps2, out,
    )
    return out


@numba.njit(cache=True, nogil=True)
def _ray_exit(px, py, ux, uy, verts, a, b):
    """Return the distance at which the ray (p, u) leaves convex polygon verts[a:b] (-1: it misses it)."""
    t_in, t_out = 0.0, np.inf
    n = b - a
    for k in range(n):
        x0, y0 = verts[a + k, 0], verts[a + k, 1]
        x1, y1 = verts[a + (k + 1) % n, 0], verts[a + (k + 1) % n, 1]
        nx, ny = y1 - y0, x0 - x1  # outward normal of a counter-clockwise edge
        num = nx * (x0 - px) + ny * (y0 - py)  # >= 0 when p is inside this edge's half-plane
        den = nx * ux + ny * uy
        if den == 0.0:
            if num < 0.0:
                return -1.0
        else:
            t = num / den
            if den > 0.0:
                t_out = min(t_out, t)
            else:
                t_in = max(t_in, t)
        if t_in > t_out:
            return -1.0
    return t_out


@numba.njit(cache=True, nogil=True)
def _distance(px, py, verts, a, b):
    """Return the distance from p to the boundary of polygon verts[a:b]."""
    n = b - a
    best = np.inf
    for k in range(n):
        x0, y0 = verts[a + k, 0], verts[a + k, 1]
        x1, y1 = verts[a + (k + 1) % n, 0], verts[a + (k + 1) % n, 1]
        dx, dy = x1 - x0, y1 - y0
        t = ((px - x0) * dx + (py - y0) * dy) / max(dx * dx + dy * dy, 1e-300)
        t = min(max(t, 0.0), 1.0)
        best = min(best, math.hypot(x0 + t * dx - px, y0 + t * dy - py))
    return best


@numba.njit(cache=True, nogil=True)
def _inside(px, py, verts, a, b):
    """Return True when p lies in convex polygon verts[a:b] (boundary included)."""
    n = b - a
    for k in range(n):
        x0, y0 = verts[a + k, 0], verts[a + k, 1]
        x1, y1 = verts[a + (k + 1) % n, 0], verts[a + (k + 1) % n, 1]
        if (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0) < 0.0:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def ramp_time_s(x, top, accel):
    """Return the least time (s) to cover ``x`` from rest with speed at most ``top`` and ``accel``."""
    if x <= 0.0:
        return 0.0
    if x >= top * top / (2.0 * accel):
        return x / top + top / (2.0 * accel)
    return math.sqrt(2.0 * x / accel)


@numba.njit(cache=True, nogil=True)
def sector_blocks(px, py, cover_lo, cover_hi, verts, offsets, zr, sectors, reach_max):
    """Return (layers, sectors) distances from the column at (px, py) beyond which a sector is certainly
    hidden by a prism that covers the layer's interval (inf: nothing hides it)."""
    n_layers = cover_lo.shape[0]
    n_prisms = zr.shape[0]
    alpha = 2.0 * math.pi / sectors
    block = np.full((n_layers, sectors), np.inf)
    exit_at = np.empty(sectors + 1)
    far = np.empty(sectors + 1)
    for p in range(n_prisms):
        a, b = offsets[p], offsets[p + 1]
        covers = False
        for k in range(n_layers):
            if zr[p, 0] <= cover_lo[k] and zr[p, 1] >= cover_hi[k]:
                covers = True
        if not covers or _inside(px, py, verts, a, b):
            continue
        if _distance(px, py, verts, a, b) > reach_max:
            continue  # wholly out of reach: it hides nothing a sample could see
        # Only the sector edges within the prism's angular span (under pi: the column is outside) can
        # meet it; ``lo_e`` is the first edge, local index 0.
        cxp, cyp = 0.0, 0.0
        for v in range(a, b):
            cxp += verts[v, 0] / (b - a)
            cyp += verts[v, 1] / (b - a)
        base = math.atan2(cyp - py, cxp - px)
        a_min, a_max = 0.0, 0.0
        for v in range(a, b):
            rel = math.atan2(verts[v, 1] - py, verts[v, 0] - px) - base
            rel = (rel + math.pi) % (2.0 * math.pi) - math.pi
            a_min, a_max = min(a_min, rel), max(a_max, rel)
        lo_e = int(math.floor((base + a_min) / alpha)) - 1
        n_e = min(int(math.ceil((base + a_max) / alpha)) + 1 - lo_e + 1, sectors)
        for q in range(n_e):
            th = (lo_e + q) * alpha
            exit_at[q] = _ray_exit(px, py, math.cos(th), math.sin(th), verts, a, b)
            far[q] = -1.0
        for v in range(a, b):  # a vertex inside a sector may be the sector's farthest point of the prism
            th = math.atan2(verts[v, 1] - py, verts[v, 0] - px)
            dv = math.hypot(verts[v, 0] - px, verts[v, 1] - py)
            pos = th / alpha - lo_e
            pos -= sectors * math.floor(pos / sectors)  # local sector position, in [0, sectors)
            q = int(pos)
            far[q] = max(far[q], dv)
            if pos - q < EDGE_ROUNDING and q > 0:  # on an edge, within rounding: it counts on both sides
                far[q - 1] = max(far[q - 1], dv)
            if q + 1 - pos < EDGE_ROUNDING and q + 1 < n_e:
                far[q + 1] = max(far[q + 1], dv)
        for q in range(n_e - 1):
            if exit_at[q] < 0.0 or exit_at[q + 1] < 0.0:
                continue  # some ray of the sector may pass the prism
            dist = max(exit_at[q], exit_at[q + 1], far[q])
            e = (lo_e + q) % sectors
            for k in range(n_layers):
                if zr[p, 0] <= cover_lo[k] and zr[p, 1] >= cover_hi[k]:
                    block[k, e] = min(block[k, e], dist)
    return block


@numba.njit(cache=True, parallel=True)
def _columns_kernel(cols, cover_lo, cover_hi, reach_lo, reach_hi, verts, offsets, zr, origin, yaw0,
                    cx0, cy0, cell, sectors, step, shrink, half_hfov, v_max, a_lin, w_max, a_ang, out):
    """Fill out[c, k]: see ``earliest_see_m``."""
    n_layers = cover_lo.shape[0]
    alpha = 2.0 * math.pi / sectors
    reach_max = 0.0
    for k in range(n_layers):
        reach_max = max(reach_max, reach_hi[k])
    n_samples = int(math.ceil(reach_max / step)) + 2
    nx, ny = origin.shape[1], origin.shape[2]
    n_robots = origin.shape[0]
    drive_s = np.empty_like(origin)  # the least time to drive each place's distance from rest
    for r in range(n_robots):
        for i in range(nx):
            for jj in range(ny):
                drive_s[r, i, jj] = ramp_time_s(origin[r, i, jj], v_max, a_lin) if origin[r, i, jj] < np.inf \
                    else np.inf
    widen = np.empty(n_samples)  # how far off the sector's bearings a voxel point can lie, per sample
    for j in range(n_samples):
        near_m = j * step - step / 2.0
        widen[j] = math.asin(shrink / near_m) if near_m > shrink else math.pi
    for c in numba.prange(cols.shape[0]):
        px, py = cols[c, 0], cols[c, 1]
        block = sector_blocks(px, py, cover_lo, cover_hi, verts, offsets, zr, sectors, reach_max)
        samples = np.empty(n_samples)
        turn0 = np.empty(n_robots)
        for e in range(sectors):
            th = (e + 0.5) * alpha
            ux, uy = math.cos(th), math.sin(th)
            for r in range(n_robots):
                # The sensor faces the voxel from this sector: its yaw within half the field of view of the
                # bearings back from the sector, widened near the column (the seen point may be off centre).
                off = math.fabs((yaw0[r] - (th + math.pi) + math.pi) % (2.0 * math.pi) - math.pi)
                turn0[r] = max(off - alpha / 2.0, 0.0) - half_hfov
            least = np.inf
            for j in range(n_samples):
                samples[j] = np.inf
                i = int(math.floor((px + j * step * ux - cx0) / cell))
                jj = int(math.floor((py + j * step * uy - cy0) / cell))
                if not (0 <= i < nx and 0 <= jj < ny):
                    continue
                for r in range(n_robots):  # min over robots and places commute: one sample per place
                    t = drive_s[r, i, jj]
                    if t == np.inf:
                        continue
                    turn = turn0[r] - widen[j]
                    if turn > 0.0:
                        t = max(t, ramp_time_s(turn, w_max, a_ang))
                    samples[j] = min(samples[j], t)
                least = min(least, samples[j])
            if least == np.inf:
                continue  # no place of this sector is on the floor
            for k in range(n_layers):
                hi = min(reach_hi[k], block[k, e])
                if hi < reach_lo[k] or out[c, k] <= least:
                    continue
                # A place at distance l has its nearest sample at round(l / step), within step / 2.
                j1 = int(math.floor(reach_lo[k] / step + 0.5))
                j2 = min(int(math.floor(hi / step + 0.5)), n_samples - 1)
                best = out[c, k]
                for j in range(j1, j2 + 1):
                    best = min(best, samples[j])
                out[c, k] = best
    return out
