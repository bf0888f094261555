"""An unbounded 2D grid of small counters, aligned to ``cell_m`` (cell index = floor(x / cell_m)), that grows
in whole chunks as cells are touched. Used for sticky obstacle memory and for the floor a robot has swept."""

from __future__ import annotations

import numpy as np

CHUNK_CELLS = 64
COUNT_MAX = np.iinfo(np.int16).max


class CountGrid:
    """Per-cell counts on an auto-growing 2D grid."""

    def __init__(self, cell_m: float) -> None:
        self.cell_m = cell_m
        self._lo = np.zeros(2, dtype=np.int64)
        self._counts = np.zeros((0, 0), dtype=np.int16)

    def cells_of(self, xy: np.ndarray) -> np.ndarray:
        """Return the (N, 2) integer cell indices of metre points."""
        return np.floor(np.asarray(xy, dtype=np.float64)[:, :2] / self.cell_m).astype(np.int64)

    def increment(self, cells: np.ndarray) -> None:
        """Add one to each of the given distinct cells (N, 2)."""
        if len(cells) == 0:
            return
        self._grow(cells.min(axis=0), cells.max(axis=0) + 1)
        i = cells - self._lo
        cur = self._counts[i[:, 0], i[:, 1]].astype(np.int32)
        self._counts[i[:, 0], i[:, 1]] = np.minimum(cur + 1, COUNT_MAX)

    def counts_at(self, xy: np.ndarray) -> np.ndarray:
        """Return the count of the cell holding each (N, 2) point (0 outside the grid)."""
        idx = self.cells_of(xy) - self._lo
        ok = np.all((idx >= 0) & (idx < self._counts.shape), axis=1)
        out = np.zeros(len(idx), dtype=np.int16)
        out[ok] = self._counts[idx[ok, 0], idx[ok, 1]]
        return out

    def clear_within(self, xy: np.ndarray, radius_m: float) -> int:
        """Zero every cell whose centre lies within ``radius_m`` of one of the (N, 2) points; return how many
        non-zero cells were cleared."""
        pts = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        if len(pts) == 0 or self._counts.size == 0:
            return 0
        reach = int(np.ceil(radius_m / self.cell_m))
        offsets = np.arange(-reach, reach + 1)
        ox, oy = np.meshgrid(offsets, offsets, indexing="ij")
        around = np.stack([ox.ravel(), oy.ravel()], axis=1)
        cells = (self.cells_of(pts)[:, None, :] + around[None]).reshape(-1, 2)
        centres = (cells + 0.5) * self.cell_m
        near = np.hypot(*(centres - np.repeat(pts, len(around), axis=0)).T) <= radius_m
        idx = np.unique(cells[near], axis=0) - self._lo
        idx = idx[np.all((idx >= 0) & (idx < self._counts.shape), axis=1)]
        cleared = int(np.count_nonzero(self._counts[idx[:, 0], idx[:, 1]]))
        self._counts[idx[:, 0], idx[:, 1]] = 0
        return cleared

    def block(self, origin_xy: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """Return the counts of a grid of ``shape`` whose cell [0,0] lower corner is ``origin_xy``."""
        lo = np.round(np.asarray(origin_xy, dtype=np.float64) / self.cell_m).astype(np.int64)
        out = np.zeros(shape, dtype=np.int16)
        a = np.maximum(lo, self._lo)
        b = np.minimum(lo + np.asarray(shape), self._lo + self._counts.shape)
        if np.all(b > a):
            o = a - self._lo
            src = self._counts[o[0] : o[0] + (b - a)[0], o[1] : o[1] + (b - a)[1]]
            out[a[0] - lo[0] : b[0] - lo[0], a[1] - lo[1] : b[1] - lo[1]] = src
        return out

    def _grow(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Enlarge the grid in whole chunks so it holds indices [lo, hi)."""
        empty = self._counts.size == 0
        cur_hi = self._lo + self._counts.shape
        if not empty and np.all(lo >= self._lo) and np.all(hi <= cur_hi):
            return
        new_lo = np.floor_divide(lo if empty else np.minimum(lo, self._lo), CHUNK_CELLS) * CHUNK_CELLS
        top = hi if empty else np.maximum(hi, cur_hi)
        new_hi = -np.floor_divide(-top, CHUNK_CELLS) * CHUNK_CELLS
        grid = np.zeros(tuple(new_hi - new_lo), dtype=np.int16)
        if not empty:
            o = self._lo - new_lo
            grid[o[0] : o[0] + self._counts.shape[0], o[1] : o[1] + self._counts.shape[1]] = self._counts
        self._lo, self._counts = new_lo, grid
