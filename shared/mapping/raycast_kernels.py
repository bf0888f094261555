"""Numba kernels that integrate one depth scan into a dense log-odds grid with OctoMap's update rules.

Conventions shared with OctoMap (OcTreeBaseImpl / OccupancyOcTreeBase): voxel index i = floor(x * (1/res))
along each axis (OctoMap key = i + 32768), voxel centre (i + 0.5) * res. The grid holds float32 log-odds,
NaN for never-observed voxels. ``stamp`` records the id of the last scan that updated each voxel, which is
how each voxel gets at most one update per scan without building OctoMap's key sets.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _updated_logodds(value, delta, clamp_lo, clamp_hi):
    """Return a voxel's log-odds after one update; NaN (unobserved) starts at 0 like a new OctoMap node."""
    if np.isnan(value):
        value = np.float32(0.0)
    return min(max(value + delta, clamp_lo), clamp_hi)


@numba.njit(cache=True)
def _axis_setup(o, d, k, res):
    """Return (step, t_max, t_delta) of the 3D DDA along one axis, as OctoMap's computeRayKeys sets them."""
    if d > 0.0:
        return 1, ((k + 0.5) * res + 0.5 * res - o) / d, res / d
    if d < 0.0:
        return -1, ((k + 0.5) * res - 0.5 * res - o) / d, -res / d
    return 0, np.inf, np.inf


@numba.njit(cache=True)
def _nearest_border_axis(t_x, t_y, t_z):
    """Return the axis whose voxel border the ray crosses next; ties go to the later axis, as in OctoMap."""
    if t_x < t_y:
        return 0 if t_x < t_z else 2
    return 1 if t_y < t_z else 2


@numba.njit(cache=True)
def _clear_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res,
               ox, oy, oz, ex, ey, ez, miss, clamp_lo, clamp_hi):
    """Miss-update every voxel the segment o->e traverses, the end voxel excluded (computeRayKeys's walk).

    Voxels off the grid (outside the z range) are skipped; voxels already updated this scan are left alone.
    """
    kx = math.floor(ox * inv_res)
    ky = math.floor(oy * inv_res)
    kz = math.floor(oz * inv_res)
    end_x = math.floor(ex * inv_res)
    end_y = math.floor(ey * inv_res)
    end_z = math.floor(ez * inv_res)
    if kx == end_x and ky == end_y and kz == end_z:
        return
    # OctoMap forms the direction in single precision (point3d); doing the same keeps rays that end a hair
    # from a voxel border walking the same voxels as OctoMap's.
    dx = np.float32(ex) - np.float32(ox)
    dy = np.float32(ey) - np.float32(oy)
    dz = np.float32(ez) - np.float32(oz)
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    norm = np.float32(length)
    step_x, t_x, dt_x = _axis_setup(ox, dx / norm, kx, res)
    step_y, t_y, dt_y = _axis_setup(oy, dy / norm, ky, res)
    step_z, t_z, dt_z = _axis_setup(oz, dz / norm, kz, res)
    nx, ny, nz = logodds.shape
    while True:
        # The per-voxel update stays inline: a call taking the arrays costs refcounting on every voxel.
        x, y, z = kx - gx, ky - gy, kz - gz
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and stamp[x, y, z] != scan_id:
            stamp[x, y, z] = scan_id
            logodds[x, y, z] = _updated_logodds(logodds[x, y, z], miss, clamp_lo, clamp_hi)
        dim = _nearest_border_axis(t_x, t_y, t_z)
        if dim == 0:
            kx += step_x
            t_x += dt_x
        elif dim == 1:
            ky += step_y
            t_y += dt_y
        else:
            kz += step_z
            t_z += dt_z
        if kx == end_x and ky == end_y and kz == end_z:
            return
        # Rounding can make the walk miss the end voxel; stop once past the segment's length.
        if min(t_x, t_y, t_z) > length:
            return


@numba.njit(cache=True)
def _clear_cut_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res, ox, oy, oz, end, max_range,
                   miss, clamp_lo, clamp_hi):
    """Clear the ray towards ``end``, cut at ``max_range`` metres from the origin when it is longer."""
    dx = end[0] - ox
    dy = end[1] - oy
    dz = end[2] - oz
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    scale = 1.0
    if max_range >= 0.0 and length > max_range:
        scale = max_range / length
    _clear_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res,
               ox, oy, oz, ox + dx * scale, oy + dy * scale, oz + dz * scale, miss, clamp_lo, clamp_hi)


@numba.njit(cache=True)
def integrate_scan(logodds, stamp, scan_id, grid_lo, res, origin, hits, max_range_ends, max_range,
                   hit, miss, clamp_lo, clamp_hi):
    """Integrate one scan like OctoMap's insertPointCloud(cloud, origin, max_range, False, False).

    Hits within ``max_range`` (metres, < 0 for unlimited) mark their end voxel occupied and the voxels before
    it free; longer hits and all ``max_range_ends`` only clear, cut at ``max_range``. Each voxel is updated at
    most once and an occupied end voxel wins over free space, because hits are applied before any clearing.
    """
    gx, gy, gz = grid_lo[0], grid_lo[1], grid_lo[2]
    inv_res = 1.0 / res
    ox, oy, oz = origin[0], origin[1], origin[2]
    nx, ny, nz = logodds.shape
    n_hits = hits.shape[0]
    is_hit = np.empty(n_hits, dtype=np.bool_)
    for i in range(n_hits):
        dx = hits[i, 0] - ox
        dy = hits[i, 1] - oy
        dz = hits[i, 2] - oz
        is_hit[i] = max_range < 0.0 or math.sqrt(dx * dx + dy * dy + dz * dz) <= max_range
        x = math.floor(hits[i, 0] * inv_res) - gx
        y = math.floor(hits[i, 1] * inv_res) - gy
        z = math.floor(hits[i, 2] * inv_res) - gz
        if is_hit[i] and 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and stamp[x, y, z] != scan_id:
            stamp[x, y, z] = scan_id
            logodds[x, y, z] = _updated_logodds(logodds[x, y, z], hit, clamp_lo, clamp_hi)
    for i in range(n_hits):
        if is_hit[i]:
            _clear_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res,
                       ox, oy, oz, hits[i, 0], hits[i, 1], hits[i, 2], miss, clamp_lo, clamp_hi)
        else:
            _clear_cut_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res,
                           ox, oy, oz, hits[i], max_range, miss, clamp_lo, clamp_hi)
    for i in range(max_range_ends.shape[0]):
        _clear_cut_ray(logodds, stamp, scan_id, gx, gy, gz, inv_res, res,
                       ox, oy, oz, max_range_ends[i], max_range, miss, clamp_lo, clamp_hi)
