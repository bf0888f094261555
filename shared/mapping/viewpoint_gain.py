"""Viewpoint gain by ray casting: how many unknown voxels a depth sensor would see from a pose.

A viewpoint's gain (FUEL's idea, not its code) is the number of distinct UNKNOWN voxels the sensor's rays
cross before they stop: at the first OCCUPIED voxel or at the sensor's maximum range. Unknown space is
taken as see-through (it may be free). A ray whose first obstacle lies nearer than the minimum range gives
no reading on the real sensor, so it counts nothing. Rays walk a dense int8 state grid (FREE / OCCUPIED /
UNKNOWN, shared/mapping) voxel by voxel (Amanatides-Woo 3D DDA); voxels outside the grid count nothing
and do not stop a ray.

To choose a yaw, the rays are a full circle of azimuths (``circle_directions``) binned by azimuth; each
voxel counts once per pose, in the bin of the first ray that crosses it. The gain at yaw θ is the sum of
the bins within the sensor's horizontal field of view around θ (``window_gains``).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from shared.mapping import OCCUPIED, UNKNOWN

# Guard on a ray's voxel walk: a 3 m ray at 5 cm crosses at most ~3 * 60 + 3 voxels.
_MAX_STEPS_PER_M_VOXELS = 4.0
# Visit marks are int32; a workspace starts its marks again from zero before they reach this.
_MARK_LIMIT = 2**31 - 1


def circle_directions(
    azimuth_bins: int, elevations_rad: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Return (unit directions (A*E, 3), azimuth bin of each (A*E,)): bin a's centre is at a * 2π/A rad,
    one ray per elevation (radians above the horizontal)."""
    if azimuth_bins < 1:
        raise ValueError("azimuth_bins must be >= 1")
    az = np.arange(azimuth_bins) * (2.0 * math.pi / azimuth_bins)
    el = np.asarray(elevations_rad, dtype=np.float64).reshape(-1)
    aa, ee = np.meshgrid(az, el, indexing="ij")
    dirs = np.stack([np.cos(ee) * np.cos(aa), np.cos(ee) * np.sin(aa), np.sin(ee)], axis=-1).reshape(-1, 3)
    bins = np.repeat(np.arange(azimuth_bins, dtype=np.int64), len(el))
    return np.ascontiguousarray(dirs), bins


def sensor_elevations_rad(vfov_deg: float, count: int) -> np.ndarray:
    """Return ``count`` elevations spread evenly over the vertical field of view (centres of equal parts)."""
    half = math.radians(vfov_deg) / 2.0
    return ((np.arange(count) + 0.5) / count * 2.0 - 1.0) * half


@numba.njit(cache=True)
def _axis(o, d, lo, res):
    """Return (voxel index, step, t to the next border, t per voxel) of the DDA along one axis; metres."""
    k = math.floor((o - lo) / res)
    if d > 0.0:
        return k, 1, ((k + 1) * res + lo - o) / d, res / d
    if d < 0.0:
        return k, -1, (k * res + lo - o) / d, -res / d
    return k, 0, np.inf, np.inf


@numba.njit(cache=True)
def _ray_unknowns(states, lo_m, res, ox, oy, oz, d, min_range_m, max_range_m, buf):
    """Walk one ray (DDA) and put the UNKNOWN voxels it crosses in ``buf``; return their count, or -1 when
    the ray hits an obstacle closer than ``min_range_m`` (the sensor returns nothing: the ray counts none)."""
    nx, ny, nz = states.shape
    x, sx, tx, ddx = _axis(ox, d[0], lo_m[0], res)
    y, sy, ty, ddy = _axis(oy, d[1], lo_m[1], res)
    z, sz, tz, ddz = _axis(oz, d[2], lo_m[2], res)
    t_in = 0.0  # where the ray enters the current voxel (m)
    n = 0
    entered = False  # a straight ray that has left the (convex) box never comes back into it
    for _ in range(buf.shape[0]):
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz:
            entered = True
            s = states[x, y, z]
            if s == OCCUPIED:
                return n if t_in >= min_range_m else -1
            if s == UNKNOWN:
                buf[n, 0], buf[n, 1], buf[n, 2] = x, y, z
                n += 1
        elif entered:
            break
        if tx < ty and tx < tz:
            t_in, x, tx = tx, x + sx, tx + ddx
        elif ty < tz:
            t_in, y, ty = ty, y + sy, ty + ddy
        else:
            t_in, z, tz = tz, z + sz, tz + ddz
        if t_in > max_range_m:
            break
    return n


@numba.njit(cache=True)
def _cast_gains(states, lo_m, res, origins, dirs, bins, n_bins, min_range_m, max_range_m, out, seen, base,
                buf):
    """Fill ``out`` (P, n_bins) with each pose's unknown voxels per azimuth bin (see the module doc); pose p
    marks the voxels it counted in ``seen`` with ``base + p + 1``."""
    for p in range(origins.shape[0]):
        mark = base + p + 1
        for r in range(dirs.shape[0]):
            n = _ray_unknowns(
                states, lo_m, res, origins[p, 0], origins[p, 1], origins[p, 2], dirs[r], min_range_m,
                max_range_m, buf,
            )
            b = bins[r]
            for i in range(n):
                vx, vy, vz = buf[i, 0], buf[i, 1], buf[i, 2]
                if seen[vx, vy, vz] != mark:
                    seen[vx, vy, vz] = mark
                    out[p, b] += 1


@numba.njit(cache=True)
def _mark_seen(states, lo_m, res, origin, dirs, min_range_m, max_range_m, marks, buf):
    """Set ``marks`` on every UNKNOWN voxel the rays from ``origin`` would count (see ``_cast_gains``)."""
    for r in range(dirs.shape[0]):
        n = _ray_unknowns(states, lo_m, res, origin[0], origin[1], origin[2], dirs[r], min_range_m,
                          max_range_m, buf)
        for i in range(n):
            marks[buf[i, 0], buf[i, 1], buf[i, 2]] = True
def seen_voxels(
    states: np.ndarray,
    lo_corner_m: np.ndarray,
    resolution_m: float,
    origin: np.ndarray,
    dirs: np.ndarray,
    min_range_m: float,
    max_range_m: float,
) -> np.ndarray:
    """Return the bool mask (states' shape) of the UNKNOWN voxels that the rays ``dirs`` from ``origin``
    (metres) would count as gain."""
    states = np.ascontiguousarray(states, dtype=np.int8)
    marks = np.zeros(states.shape, dtype=np.bool_)
    if states.size == 0 or len(dirs) == 0:
        return marks
    steps = int(math.ceil(_MAX_STEPS_PER_M_VOXELS * max_range_m / resolution_m)) + 4
    buf = np.empty((steps, 3), dtype=np.int64)
    lo = np.asarray(lo_corner_m, dtype=np.float64).reshape(3)
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    d = np.ascontiguousarray(np.asarray(dirs, dtype=np.float64).reshape(-1, 3))
    _mark_seen(states, lo, float(resolution_m), o, d, min_range_m, max_range_m, marks, buf)
    return marks


def binned_gains(
    states: np.ndarray,
    lo_corner_m: np.ndarray,
    resolution_m: float,
    origins: np.ndarray,
    dirs: np.ndarray,
    bins: np.ndarray,
    n_bins: int,
    min_range_m: float,
    max_range_m: float,
    workspace: GainWorkspace | None = None,
) -> np.ndarray:
    """Return (P, n_bins) int64: per sensor origin (P, 3) in metres, the distinct UNKNOWN voxels of
    ``states`` (lower corner ``lo_corner_m``) first crossed by the rays of each bin (see the module doc);
    ``workspace`` keeps the scratch marks between calls."""
    states = np.ascontiguousarray(states, dtype=np.int8)
    origins = np.ascontiguousarray(np.asarray(origins, dtype=np.float64).reshape(-1, 3))
    dirs = np.ascontiguousarray(np.asarray(dirs, dtype=np.float64).reshape(-1, 3))
    bins = np.ascontiguousarray(np.asarray(bins, dtype=np.int64).reshape(-1))
    if len(bins) != len(dirs) or (len(bins) and (bins.min() < 0 or bins.max() >= n_bins)):
        raise ValueError("every ray needs a bin in [0, n_bins)")
    out = np.zeros((len(origins), n_bins), dtype=np.int64)
    if states.size == 0 or len(origins) == 0 or len(dirs) == 0:
        return out
    seen, base = (workspace or GainWorkspace()).marks(states.shape, len(origins))
    steps = int(math.ceil(_MAX_STEPS_PER_M_VOXELS * max_range_m / resolution_m)) + 4
    buf = np.empty((steps, 3), dtype=np.int64)
    lo = np.asarray(lo_corner_m, dtype=np.float64).reshape(3)
    _cast_gains(states, lo, float(resolution_m), origins, dirs, bins, n_bins, min_range_m, max_range_m, out,
                seen, base, buf)
    return out


class GainWorkspace:
    """The visit marks ``binned_gains`` dedupes voxels with, kept between calls: a fresh map-sized array per
    call cost more than the casts of a few poses (6.4 MB zeroed per call on a 20 x 20 m band at 5 cm)."""

    def __init__(self) -> None:
        self._seen = np.zeros((0, 0, 0), dtype=np.int32)
        self._next = 0  # marks up to this one are spent

    def marks(self, shape: tuple[int, ...], poses: int) -> tuple[np.ndarray, int]:
        """Return (mark array of ``shape``, base): marks base + 1 .. base + poses are unused in it."""
        if self._seen.shape != tuple(shape) or self._next + poses >= _MARK_LIMIT:
            self._seen = np.zeros(tuple(shape), dtype=np.int32)
            self._next = 0
        base = self._next
        self._next += poses
        return self._seen, base


def window_gains(binned: np.ndarray, window_bins: int) -> np.ndarray:
    """Return (P, A): the sum of ``window_bins`` consecutive azimuth bins centred on each bin (circular)."""
    b = np.asarray(binned)
    n = b.shape[1]
    w = max(1, min(int(window_bins), n))
    start = -(w // 2)
    total = np.zeros(b.shape, dtype=np.int64)
    for k in range(start, start + w):
        total += np.roll(b, -k, axis=1)
    return total
