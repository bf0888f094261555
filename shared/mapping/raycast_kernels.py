"""Numba kernels that integrate one depth scan into a dense log-odds grid with OctoMap's update rules.

Conventions shared with OctoMap (OcTreeBaseImpl / OccupancyOcTreeBase): voxel index i = floor(x * (1/res))
along each axis (OctoMap key = i + 32768), voxel centre (i + 0.5) * res. The grid holds float32 log-odds,
NaN for never-observed voxels. ``stamp`` records the id of the last scan that updated each voxel, which is
how each voxel gets at most one update per scan without building OctoMap's key sets.

Argument bundles: ``grid_lo`` is the (x, y, z) global index of grid voxel [0, 0, 0]; ``model`` is the
float32 log-odds (hit, miss, clamp_lo, clamp_hi); points are (x, y, z) tuples in metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _updated_logodds(value, delta, model):
    """Return a voxel's log-odds after one update; NaN (unobserved) starts at 0 like a new OctoMap node."""
    if np.isnan(value):
        value = np.float32(0.0)
    return min(max(value + delta, model[2]), model[3])


@numba.njit(cache=True)
def _voxel_index(point, res):
    """Return the global voxel index of a point, as OctoMap's coordToKey: floor(x * (1/res))."""
    inv_res = 1.0 / res
    return math.floor(point[0] * inv_res), math.floor(point[1] * inv_res), math.floor(point[2] * inv_res)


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
def _clear_ray(logodds, stamp, scan_id, grid_lo, res, start, end, model):
    """Miss-update every voxel the segment start->end traverses, the end voxel excluded (computeRayKeys).

    Voxels off the grid (outside the z range) are skipped; voxels already updated this scan are left alone.
    """
    kx, ky, kz = _voxel_index(start, res)
    end_x, end_y, end_z = _voxel_index(end, res)
    if kx == end_x and ky == end_y and kz == end_z:
        return
    # OctoMap forms the direction in single precision (point3d); doing the same keeps rays that end a hair
    # from a voxel border walking the same voxels as OctoMap's.
    dx = np.float32(end[0]) - np.float32(start[0])
    dy = np.float32(end[1]) - np.float32(start[1])
    dz = np.float32(end[2]) - np.float32(start[2])
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    norm = np.float32(length)
    step_x, t_x, dt_x = _axis_setup(start[0], dx / norm, kx, res)
    step_y, t_y, dt_y = _axis_setup(start[1], dy / norm, ky, res)
    step_z, t_z, dt_z = _axis_setup(start[2], dz / norm, kz, res)
    gx, gy, gz = grid_lo
    nx, ny, nz = logodds.shape
    while True:
        # The per-voxel update stays inline: a call taking the arrays costs refcounting on every voxel.
        x, y, z = kx - gx, ky - gy, kz - gz
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and stamp[x, y, z] != scan_id:
            stamp[x, y, z] = scan_id
            logodds[x, y, z] = _updated_logodds(logodds[x, y, z], model[1], model)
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
def _beyond_range(start, end, max_range):
    """Return whether end lies further than max_range metres from start (max_range < 0: no limit)."""
    dx, dy, dz = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    return max_range >= 0.0 and math.sqrt(dx * dx + dy * dy + dz * dz) > max_range


@numba.njit(cache=True)
def _cut_at_max_range(start, end, max_range):
    """Return end, pulled in to max_range metres from start when it lies further."""
    if not _beyond_range(start, end, max_range):
        return end
    dx, dy, dz = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    scale = max_range / math.sqrt(dx * dx + dy * dy + dz * dz)
    return (start[0] + dx * scale, start[1] + dy * scale, start[2] + dz * scale)


@numba.njit(cache=True)
def integrate_scan(logodds, stamp, scan_id, grid_lo, res, origin, hits, max_range_ends, max_range, model):
    """Integrate one scan like OctoMap's insertPointCloud(cloud, origin, max_range, False, False).

    Hits within ``max_range`` (metres, < 0 for unlimited) mark their end voxel occupied and the voxels before
    it free; longer hits and all ``max_range_ends`` only clear, cut at ``max_range``. Each voxel is updated at
    most once and an occupied end voxel wins over free space, because hits are applied before any clearing.
    """
    start = (origin[0], origin[1], origin[2])
    gx, gy, gz = grid_lo
    nx, ny, nz = logodds.shape
    for i in range(hits.shape[0]):
        end = (hits[i, 0], hits[i, 1], hits[i, 2])
        if _beyond_range(start, end, max_range):
            continue
        kx, ky, kz = _voxel_index(end, res)
        x, y, z = kx - gx, ky - gy, kz - gz
        if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and stamp[x, y, z] != scan_id:
            stamp[x, y, z] = scan_id
            logodds[x, y, z] = _updated_logodds(logodds[x, y, z], model[0], model)
    for rays in (hits, max_range_ends):
        for i in range(rays.shape[0]):
            end = _cut_at_max_range(start, (rays[i, 0], rays[i, 1], rays[i, 2]), max_range)
            _clear_ray(logodds, stamp, scan_id, grid_lo, res, start, end, model)
