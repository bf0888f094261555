"""Numba kernels that integrate one depth scan into a dense log-odds grid with OctoMap's update rules.

Conventions shared with OctoMap (OcTreeBaseImpl / OccupancyOcTreeBase): voxel index i = floor(x * (1/res))
along each axis (OctoMap key = i + 32768), voxel centre (i + 0.5) * res. The grid holds float32 log-odds,
NaN for never-observed voxels. Each voxel gets at most one update per scan without building OctoMap's key
sets: a byte mask over the scan's box collects what the rays hit and pass, then applies it once (``stamp``,
the id of the last scan that updated each voxel, deduplicates the rare voxel outside that box).

Argument bundles: ``grid_lo`` is the (x, y, z) global index of grid voxel [0, 0, 0]; ``model`` is the
float32 log-odds (hit, miss, clamp_lo, clamp_hi); points are (x, y, z) tuples in metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# Bits of the per-scan byte mask: a voxel some ray ends in (occupied), a voxel some ray passes (free), and
# (one ray per end voxel) the end voxel of a ray already walked.
MARK_HIT = np.uint8(2)
MARK_MISS = np.uint8(1)
MARK_WALKED = np.uint8(4)
MARK_UPDATE = MARK_HIT | MARK_MISS
# Voxels of margin around the scan's reach in the mask: a walk may step past its end voxel by rounding.
MARK_MARGIN_VOXELS = 2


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
def _clear_ray(logodds, stamp, scan_id, grid_lo, res, start, end, model, mark, mark_lo):
    """Mark every voxel the segment start->end traverses, the end voxel excluded (computeRayKeys), as missed.

    Voxels inside the scan's mark box only get their MISS bit (applied later, once per voxel); a voxel
    outside it (the box has a margin, so only a walk that rounding sent astray) is miss-updated at once,
    deduplicated by ``stamp``. Voxels off the grid (outside the z range) are skipped.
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
    mx, my, mz = mark_lo
    mnx, mny, mnz = mark.shape
    # The walk in mask-local indices (the end voxel too): three subtractions fewer per voxel.
    lx, ly, lz = kx - mx, ky - my, kz - mz
    lex, ley, lez = end_x - mx, end_y - my, end_z - mz
    while True:
        # The per-voxel work stays inline: a call taking the arrays costs refcounting on every voxel.
        if 0 <= lx < mnx and 0 <= ly < mny and 0 <= lz < mnz:
            mark[lx, ly, lz] |= MARK_MISS
        else:
            _miss_update_now(logodds, stamp, scan_id, grid_lo, lx + mx, ly + my, lz + mz, model)
        dim = _nearest_border_axis(t_x, t_y, t_z)
        if dim == 0:
            lx += step_x
            t_x += dt_x
        elif dim == 1:
            ly += step_y
            t_y += dt_y
        else:
            lz += step_z
            t_z += dt_z
        if lx == lex and ly == ley and lz == lez:
            return
        # Rounding can make the walk miss the end voxel; stop once past the segment's length.
        if min(t_x, t_y, t_z) > length:
            return


@numba.njit(cache=True)
def _miss_update_now(logodds, stamp, scan_id, grid_lo, kx, ky, kz, model):
    """Miss-update global voxel (kx, ky, kz) unless it is off the grid or this scan updated it already."""
    x, y, z = kx - grid_lo[0], ky - grid_lo[1], kz - grid_lo[2]
    nx, ny, nz = logodds.shape
    if 0 <= x < nx and 0 <= y < ny and 0 <= z < nz and stamp[x, y, z] != scan_id:
        stamp[x, y, z] = scan_id
        logodds[x, y, z] = _updated_logodds(logodds[x, y, z], model[1], model)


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
def scan_index_box(origin, res, hits, max_range_ends, max_range):
    """Return the lowest and highest global voxel index (each an (x, y, z) tuple) that the scan's rays reach,
    cut at ``max_range``, the origin included."""
    start = (origin[0], origin[1], origin[2])
    ox, oy, oz = _voxel_index(start, res)
    lo_x, lo_y, lo_z, hi_x, hi_y, hi_z = ox, oy, oz, ox, oy, oz
    for rays in (hits, max_range_ends):
        for i in range(rays.shape[0]):
            end = _cut_at_max_range(start, (rays[i, 0], rays[i, 1], rays[i, 2]), max_range)
            ex, ey, ez = _voxel_index(end, res)
            lo_x, lo_y, lo_z = min(lo_x, ex), min(lo_y, ey), min(lo_z, ez)
            hi_x, hi_y, hi_z = max(hi_x, ex), max(hi_y, ey), max(hi_z, ez)
    return (lo_x, lo_y, lo_z), (hi_x, hi_y, hi_z)


@numba.njit(cache=True)
def _mark_box(box_lo, box_hi):
    """Return the lowest global voxel index and the shape of the scan's voxel box (``scan_index_box``) with
    MARK_MARGIN_VOXELS of margin."""
    m = MARK_MARGIN_VOXELS
    lo = (box_lo[0] - m, box_lo[1] - m, box_lo[2] - m)
    span = 1 + 2 * m
    shape = (box_hi[0] - box_lo[0] + span, box_hi[1] - box_lo[1] + span, box_hi[2] - box_lo[2] + span)
    return lo, shape


@numba.njit(cache=True)
def integrate_scan(
    logodds, stamp, scan_id, grid_lo, res, origin, hits, max_range_ends, max_range, model, box,
    one_ray_per_voxel,
):
    """Integrate one scan like OctoMap's insertPointCloud(cloud, origin, max_range, False, False).

    Hits within ``max_range`` (metres, < 0 for unlimited) mark their end voxel occupied and the voxels before
    it free; longer hits and all ``max_range_ends`` only clear, cut at ``max_range``. Each voxel is updated at
    most once and an occupied end voxel wins over free space.

    Two passes over a byte mask of the scan's box: the walks set HIT and MISS bits, then every marked voxel
    on the grid is updated once (HIT wins). The result does not depend on the order of the updates, so it is
    the one-pass walk's (update as visited, deduplicated by ``stamp``), with the walks touching a small mask
    instead of the whole grid.

    ``box``: the scan's (lowest, highest) voxel index, as ``scan_index_box`` returns it.
    ``one_ray_per_voxel``: walk only the first ray (hits first, then the ends, in order) that ends in each
    voxel (its end cut at ``max_range``); every in-range hit still marks its voxel.
    """
    start = (origin[0], origin[1], origin[2])
    mark_lo, mark_shape = _mark_box(box[0], box[1])
    mark = np.zeros(mark_shape, dtype=np.uint8)
    mx, my, mz = mark_lo
    for i in range(hits.shape[0]):
        end = (hits[i, 0], hits[i, 1], hits[i, 2])
        if _beyond_range(start, end, max_range):
            continue
        kx, ky, kz = _voxel_index(end, res)
        mark[kx - mx, ky - my, kz - mz] = MARK_HIT
    for rays in (hits, max_range_ends):
        for i in range(rays.shape[0]):
            end = _cut_at_max_range(start, (rays[i, 0], rays[i, 1], rays[i, 2]), max_range)
            if one_ray_per_voxel:
                kx, ky, kz = _voxel_index(end, res)
                if mark[kx - mx, ky - my, kz - mz] & MARK_WALKED:
                    continue
                mark[kx - mx, ky - my, kz - mz] |= MARK_WALKED
            _clear_ray(logodds, stamp, scan_id, grid_lo, res, start, end, model, mark, mark_lo)
    _apply_marks(logodds, grid_lo, mark, mark_lo, model)


@numba.njit(cache=True)
def _apply_marks(logodds, grid_lo, mark, mark_lo, model):
    """Update every marked voxel of the mask that lies on the grid once: hit if HIT is set, else miss."""
    gx, gy, gz = grid_lo
    mx, my, mz = mark_lo
    nx, ny, nz = logodds.shape
    x0, x1 = max(mx - gx, 0), min(mx + mark.shape[0] - gx, nx)
    y0, y1 = max(my - gy, 0), min(my + mark.shape[1] - gy, ny)
    z0, z1 = max(mz - gz, 0), min(mz + mark.shape[2] - gz, nz)
    for x in range(x0, x1):
        for y in range(y0, y1):
            for z in range(z0, z1):
                m = mark[x + gx - mx, y + gy - my, z + gz - mz]
                if m & MARK_UPDATE:
                    delta = model[0] if m & MARK_HIT else model[1]
                    logodds[x, y, z] = _updated_logodds(logodds[x, y, z], delta, model)


@numba.njit(cache=True)
def classify_into(values, threshold, unknown, free, occupied, out):
    """Write each float32 log-odds value's state into ``out`` (same size, int8): NaN unknown, >= threshold
    occupied (OctoMap's isNodeOccupied), else free."""
    for i in range(values.size):
        v = values[i]
        if np.isnan(v):
            out[i] = unknown
        elif v >= threshold:
            out[i] = occupied
        else:
            out[i] = free


@numba.njit(cache=True)
def project_columns_into(logodds, threshold, unknown, free, occupied, out):
    """Write each (x, y) column's state of ``logodds`` (nx, ny, nz float32) into ``out`` (nx, ny int8):
    occupied if any voxel is (>= threshold), else free if any voxel is known, else unknown."""
    nx, ny, nz = logodds.shape
    for i in range(nx):
        for j in range(ny):
            state = unknown
            for k in range(nz):
                v = logodds[i, j, k]
                if v >= threshold:  # False for NaN
                    state = occupied
                    break
                if not np.isnan(v):
                    state = free
            out[i, j] = state
