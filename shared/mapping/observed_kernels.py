"""Numba kernels that mark which voxels many depth frames observe, without their log-odds.

A voxel is observed (known) once any frame updates it, as a hit or as a miss; the value does not matter. This
is what the ground truth's explorable volume needs (``sim/truth.py``), for tens of thousands of frames.
``mark_scans`` turns each frame's ranges into points as ``shared.sensor.ranges_to_points`` and the truth
sweep always did (float64, then rounded to float32 as ``VoxelMap`` rounds them), and walks every ray with the
same DDA as ``raycast_kernels._clear_ray`` (the same helpers, steps and stops), so it marks exactly the voxels
``VoxelMap.insert_scan`` would make known, but:

* it marks a bool grid over one box of global voxel indices and skips the rest;
* it stops a ray as soon as the ray has left the box in its direction of travel (each index moves one way
  along a ray, so no later voxel can be inside the box);
* it takes the frames of many poses in one call, and ``pack_rays`` builds their rays for one cast.

Conventions as in ``raycast_kernels``: voxel index i = floor(x * (1/res)).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from shared.mapping.raycast_kernels import _axis_setup, _voxel_index


@numba.njit(cache=True)
def _steps_inside(k, step, lo, hi):
    """Return how many steps of ``step`` index ``k`` takes before it leaves [lo, hi) for good (-1: never).

    0 when it can never again lie inside: it is outside and moving away, or outside and not moving."""
    if step > 0:
        return max(hi - k, 0)
    if step < 0:
        return max(k - lo + 1, 0)
    return -1 if lo <= k < hi else 0


@numba.njit(cache=True)
def _mark_ray(known, lo, hi, res, start, end):
    """Mark the voxels of [lo, hi) that the segment start->end traverses, the end voxel excluded.

    The walk is ``raycast_kernels._clear_ray``'s: the same set-up, the same axis choice, and it ends where
    that one ends (at the end voxel, or once past the segment's length), or earlier, once the walk has left
    the box for good. Cheaper checks, each exact:

    * per axis, a count of the steps left before the index leaves the box (indices move one way only), so a
      walk that starts inside the box needs no test of the box on each voxel;
    * the end voxel can only be reached after exactly |dx| + |dy| + |dz| steps (index differences), since
      every step moves one index by one, each in a fixed direction; it is compared only then;
    * past the length means every axis's next border is past it; each axis's border moves one way, so a
      count of the axes past it is kept (the stepped axis's border was the nearest, so not past it).

    ``lo`` and ``hi`` are the box's (x, y, z) index bounds as tuples: the per-voxel work stays inline and
    takes no arrays but ``known`` (an array argument costs reference counting on every call)."""
    kx, ky, kz = _voxel_index(start, res)
    end_x, end_y, end_z = _voxel_index(end, res)
    if kx == end_x and ky == end_y and kz == end_z:
        return
    dx = np.float32(end[0]) - np.float32(start[0])
    dy = np.float32(end[1]) - np.float32(start[1])
    dz = np.float32(end[2]) - np.float32(start[2])
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    norm = np.float32(length)
    step_x, t_x, dt_x = _axis_setup(start[0], dx / norm, kx, res)
    step_y, t_y, dt_y = _axis_setup(start[1], dy / norm, ky, res)
    step_z, t_z, dt_z = _axis_setup(start[2], dz / norm, kz, res)
    lx, ly, lz = lo
    hx, hy, hz = hi
    left_x = _steps_inside(kx, step_x, lx, hx)
    left_y = _steps_inside(ky, step_y, ly, hy)
    left_z = _steps_inside(kz, step_z, lz, hz)
    if left_x == 0 or left_y == 0 or left_z == 0:
        return
    inside = lx <= kx < hx and ly <= ky < hy and lz <= kz < hz
    over = (t_x > length) + (t_y > length) + (t_z > length)
    if over == 3:  # the first step already ends the walk: only the start voxel
        if inside:
            known[kx - lx, ky - ly, kz - lz] = True
        return
    to_end = abs(end_x - kx) + abs(end_y - ky) + abs(end_z - kz)
    if not inside:
        _walk_into_box(known, lo, hi, kx, ky, kz, end_x, end_y, end_z, length, to_end,
                       step_x, t_x, dt_x, step_y, t_y, dt_y, step_z, t_z, dt_z, left_x, left_y, left_z)
        return
    # Inside, and the walk stops as soon as it leaves: every voxel it visits lies in the box.
    ox, oy, oz = kx - lx, ky - ly, kz - lz
    ex, ey, ez = end_x - lx, end_y - ly, end_z - lz
    while True:
        known[ox, oy, oz] = True
        # _nearest_border_axis, spelt out: ties go to the later axis.
        if t_x < t_y and t_x < t_z:
            ox += step_x
            t_x += dt_x
            left_x -= 1
            if left_x == 0:
                return
            if t_x > length:
                over += 1
        elif not t_x < t_y and t_y < t_z:
            oy += step_y
            t_y += dt_y
            left_y -= 1
            if left_y == 0:
                return
            if t_y > length:
                over += 1
        else:
            oz += step_z
            t_z += dt_z
            left_z -= 1
            if left_z == 0:
                return
            if t_z > length:
                over += 1
        to_end -= 1
        if to_end == 0 and ox == ex and oy == ey and oz == ez:
            return
        if over == 3:
            return


@numba.njit(cache=True)
def _walk_into_box(known, lo, hi, kx, ky, kz, end_x, end_y, end_z, length, to_end,
                   step_x, t_x, dt_x, step_y, t_y, dt_y, step_z, t_z, dt_z, left_x, left_y, left_z):
    """``_mark_ray``'s walk for a segment that starts outside the box: each voxel is tested against it."""
    lx, ly, lz = lo
    hx, hy, hz = hi
    while True:
        if lx <= kx < hx and ly <= ky < hy and lz <= kz < hz:
            known[kx - lx, ky - ly, kz - lz] = True
        if t_x < t_y and t_x < t_z:
            kx += step_x
            t_x += dt_x
            left_x -= 1
            if left_x == 0:
                return
        elif not t_x < t_y and t_y < t_z:
            ky += step_y
            t_y += dt_y
            left_y -= 1
            if left_y == 0:
                return
        else:
            kz += step_z
            t_z += dt_z
            left_z -= 1
            if left_z == 0:
                return
        to_end -= 1
        if to_end == 0 and kx == end_x and ky == end_y and kz == end_z:
            return
        if min(t_x, t_y, t_z) > length:
            return


@numba.njit(cache=True, nogil=True)
def _rotated(c, s, dirs, j):
    """Return sensor-frame ray ``j`` turned by the yaw whose cosine and sine are (c, s), in float64."""
    return c * dirs[j, 0] - s * dirs[j, 1], s * dirs[j, 0] + c * dirs[j, 1], dirs[j, 2]


@numba.njit(cache=True, nogil=True)
def pack_rays(origins, cos_yaw, sin_yaw, dirs, rays):
    """Fill ``rays`` (P * n, 6) float32 with every pose's origin and its n rays turned by the pose's yaw.

    Pose k's rays are rows k * n .. k * n + n - 1, in the order of ``dirs`` (n, 3), the sensor frame."""
    n = dirs.shape[0]
    for k in range(origins.shape[0]):
        for j in range(n):
            wx, wy, wz = _rotated(cos_yaw[k], sin_yaw[k], dirs, j)
            row = k * n + j
            rays[row, 0] = origins[k, 0]
            rays[row, 1] = origins[k, 1]
            rays[row, 2] = origins[k, 2]
            rays[row, 3] = wx
            rays[row, 4] = wy
            rays[row, 5] = wz


@numba.njit(cache=True, nogil=True)
def mark_scans(known, box_lo, box_hi, res, origins, cos_yaw, sin_yaw, dirs, t_hit, min_range, max_range):
    """Mark the voxels noise-free depth frames observe, as ``VoxelMap.insert_scan`` would make them known.

    Pose k's sensor sits at ``origins[k]`` turned by the yaw (``cos_yaw[k]``, ``sin_yaw[k]``); ``t_hit[k, j]``
    is the distance along its ray j (``dirs[j]``, the sensor frame) to the first hit, inf for none. As in
    ``shared.sensor.ranges_to_points``: a range in [min_range, max_range) is a hit, a larger one (or none)
    clears up to max_range, a shorter one is dropped. Points are rounded to float32 like the map's."""
    lo = (box_lo[0], box_lo[1], box_lo[2])
    hi = (box_hi[0], box_hi[1], box_hi[2])
    for k in range(origins.shape[0]):
        ox, oy, oz = origins[k, 0], origins[k, 1], origins[k, 2]
        start = (_f32(ox), _f32(oy), _f32(oz))
        for j in range(dirs.shape[0]):
            r = np.float64(t_hit[k, j])
            hit = min_range <= r < max_range
            if not hit and not r >= max_range:
                continue
            reach = r if hit else max_range
            wx, wy, wz = _rotated(cos_yaw[k], sin_yaw[k], dirs, j)
            end = (_f32(ox + wx * reach), _f32(oy + wy * reach), _f32(oz + wz * reach))
            if hit:
                kx, ky, kz = _voxel_index(end, res)
                if lo[0] <= kx < hi[0] and lo[1] <= ky < hi[1] and lo[2] <= kz < hi[2]:
                    known[kx - lo[0], ky - lo[1], kz - lo[2]] = True
            _mark_ray(known, lo, hi, res, start, end)


@numba.njit(cache=True, nogil=True)
def _f32(x):
    """Return x rounded to float32, as float64."""
    return np.float64(np.float32(x))
