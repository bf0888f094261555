"""Sticky 2D obstacle memory for navigation.

OctoMap's probabilistic updates let grazing rays erode the surface voxels of round or thin obstacles, so a
sphere seen once as a wall can later look free in the 3D map. For driving, a column that has been hit in the
robot's height band in ``min_hits`` separate frames stays an obstacle. Other robots never enter it: their
returns are split off before integration. The 3D map keeps its OctoMap semantics untouched.
"""

from __future__ import annotations

import numpy as np

CHUNK_CELLS = 64


class ObstacleMemory:
    """Per-column hit counts on an auto-growing 2D grid aligned to ``cell_m``."""

    def __init__(self, cell_m: float, z_lo_m: float, z_hi_m: float, min_hits: int = 2) -> None:
        self.cell_m = cell_m
        self.z_lo_m, self.z_hi_m = z_lo_m, z_hi_m
        self.min_hits = min_hits
        self._lo = np.zeros(2, dtype=np.int64)
        self._hits = np.zeros((0, 0), dtype=np.int16)

    def add_hits(self, hits: np.ndarray) -> None:
        """Count each column hit by this frame's returns within the height band once."""
        if len(hits) == 0:
            return
        band = hits[(hits[:, 2] >= self.z_lo_m) & (hits[:, 2] <= self.z_hi_m)]
        if len(band) == 0:
            return
        idx = np.unique(np.floor(band[:, :2] / self.cell_m).astype(np.int64), axis=0)
        self._grow(idx.min(axis=0), idx.max(axis=0) + 1)
        i = idx - self._lo
        cur = self._hits[i[:, 0], i[:, 1]]
        self._hits[i[:, 0], i[:, 1]] = np.minimum(cur + 1, np.iinfo(np.int16).max)

    def obstacle_at(self, xy: np.ndarray) -> np.ndarray:
        """Return a bool mask: which (N, 2) points lie in remembered obstacle columns."""
        idx = np.floor(np.asarray(xy)[:, :2] / self.cell_m).astype(np.int64) - self._lo
        ok = np.all((idx >= 0) & (idx < self._hits.shape), axis=1)
        out = np.zeros(len(idx), dtype=bool)
        out[ok] = self._hits[idx[ok, 0], idx[ok, 1]] >= self.min_hits
        return out

    def block(self, origin_xy: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """Return the obstacle mask of a grid of ``shape`` whose cell [0,0] lower corner is ``origin_xy``."""
        lo = np.round(np.asarray(origin_xy) / self.cell_m).astype(np.int64)
        out = np.zeros(shape, dtype=bool)
        a = np.maximum(lo, self._lo)
        b = np.minimum(lo + np.asarray(shape), self._lo + self._hits.shape)
        if np.all(b > a):
            src = self._hits[a[0] - self._lo[0] : b[0] - self._lo[0], a[1] - self._lo[1] : b[1] - self._lo[1]]
            out[a[0] - lo[0] : b[0] - lo[0], a[1] - lo[1] : b[1] - lo[1]] = src >= self.min_hits
        return out

    def _grow(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Enlarge the grid in whole chunks so it holds indices [lo, hi)."""
        cur_hi = self._lo + self._hits.shape
        if self._hits.size and np.all(lo >= self._lo) and np.all(hi <= cur_hi):
            return
        new_lo = (
            np.floor_divide(np.minimum(lo, self._lo) if self._hits.size else lo, CHUNK_CELLS) * CHUNK_CELLS
        )
        top = np.maximum(hi, cur_hi) if self._hits.size else hi
        new_hi = -np.floor_divide(-top, CHUNK_CELLS) * CHUNK_CELLS
        grid = np.zeros(tuple(new_hi - new_lo), dtype=np.int16)
        if self._hits.size:
            o = self._lo - new_lo
            grid[o[0] : o[0] + self._hits.shape[0], o[1] : o[1] + self._hits.shape[1]] = self._hits
        self._lo, self._hits = new_lo, grid
