"""A* on an 8-connected grid: numba-jitted, binary heap, octile heuristic, no diagonal corner-cutting."""

from __future__ import annotations

import math

import numba
import numpy as np

SQRT2 = math.sqrt(2.0)
_DX = np.array([1, -1, 0, 0, 1, 1, -1, -1], dtype=np.int64)
_DY = np.array([0, 0, 1, -1, 1, -1, 1, -1], dtype=np.int64)


@numba.njit(cache=True, inline="always")
def _less(a: int, b: int, f: np.ndarray, g: np.ndarray) -> bool:
    """Heap order: lower f first, deeper g on ties."""
    return f[a] < f[b] or (f[a] == f[b] and g[a] > g[b])


@numba.njit(cache=True)
def _sift_up(heap: np.ndarray, pos: np.ndarray, i: int, f: np.ndarray, g: np.ndarray) -> None:
    """Move heap[i] up to its place."""
    node = heap[i]
    while i > 0:
        parent = (i - 1) >> 1
        if not _less(node, heap[parent], f, g):
            break
        heap[i] = heap[parent]
        pos[heap[i]] = i
        i = parent
    heap[i] = node
    pos[node] = i


@numba.njit(cache=True)
def _pop(heap: np.ndarray, pos: np.ndarray, size: int, f: np.ndarray, g: np.ndarray) -> int:
    """Remove and return the heap's top node; the caller shrinks size by one."""
    top = heap[0]
    pos[top] = -1
    size -= 1
    if size == 0:
        return top
    node = heap[size]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and _less(heap[child + 1], heap[child], f, g):
            child += 1
        if not _less(heap[child], node, f, g):
            break
        heap[i] = heap[child]
        pos[heap[i]] = i
        i = child
    heap[i] = node
    pos[node] = i
    return top


@numba.njit(cache=True)
def _octile(ax: int, ay: int, bx: int, by: int) -> float:
    """Return the octile distance in cells."""
    dx, dy = abs(ax - bx), abs(ay - by)
    return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)


@numba.njit(cache=True)
def _astar_kernel(
    blocked: np.ndarray, sx: int, sy: int, tx: int, ty: int, extra: np.ndarray, use_extra: bool
) -> np.ndarray:
    """Return the (L, 2) cell path from (sx, sy) to (tx, ty), or an empty (0, 2) array when none exists."""
    nx, ny = blocked.shape
    n = nx * ny
    g = np.full(n, np.inf)
    f = np.full(n, np.inf)
    parent = np.full(n, -1, dtype=np.int64)
    pos = np.full(n, -1, dtype=np.int64)
    closed = np.zeros(n, dtype=np.bool_)
    heap = np.empty(n, dtype=np.int64)
    start, goal = sx * ny + sy, tx * ny + ty
    g[start] = 0.0
    f[start] = _octile(sx, sy, tx, ty)
    heap[0] = start
    pos[start] = 0
    size = 1
    while size > 0:
        cur = _pop(heap, pos, size, f, g)
        size -= 1
        if cur == goal:
            break
        closed[cur] = True
        cx, cy = cur // ny, cur % ny
        for k in range(8):
            x, y = cx + _DX[k], cy + _DY[k]
            if x < 0 or y < 0 or x >= nx or y >= ny or blocked[x, y]:
                continue
            if k >= 4 and (blocked[x, cy] or blocked[cx, y]):
                continue
            nb = x * ny + y
            if closed[nb]:
                continue
            step = 1.0 if k < 4 else SQRT2
            if use_extra:
                step *= 1.0 + extra[x, y]
            cand = g[cur] + step
            if cand >= g[nb]:
                continue
            g[nb] = cand
            f[nb] = cand + _octile(x, y, tx, ty)
            parent[nb] = cur
            if pos[nb] < 0:
                heap[size] = nb
                pos[nb] = size
                size += 1
            _sift_up(heap, pos, pos[nb], f, g)
    if parent[goal] < 0:
        return np.empty((0, 2), dtype=np.int64)
    length = 1
    node = goal
    while node != start:
        node = parent[node]
        length += 1
    out = np.empty((length, 2), dtype=np.int64)
    node = goal
    for i in range(length - 1, -1, -1):
        out[i, 0], out[i, 1] = node // ny, node % ny
        node = parent[node]
    return out


def astar(
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    extra_cost: np.ndarray | None = None,
) -> list[tuple[int, int]] | None:
    """Return the cheapest 8-connected cell path start..goal, or None when there is none.

    A step costs its length in cells (1 or sqrt 2) times (1 + extra_cost of the cell entered). Diagonal
    steps need both side cells free. Start or goal outside the grid or blocked gives None; start == goal
    gives [start].
    """
    blocked = np.ascontiguousarray(blocked, dtype=np.bool_)
    nx, ny = blocked.shape
    (sx, sy), (tx, ty) = (int(start[0]), int(start[1])), (int(goal[0]), int(goal[1]))
    if not (0 <= sx < nx and 0 <= sy < ny and 0 <= tx < nx and 0 <= ty < ny):
        return None
    if (sx, sy) == (tx, ty):
        return [(sx, sy)]
    if blocked[sx, sy] or blocked[tx, ty]:
        return None
    use_extra = extra_cost is not None
    extra = np.ascontiguousarray(extra_cost, dtype=np.float32) if use_extra else np.zeros((1, 1), np.float32)
    if use_extra and extra.shape != blocked.shape:
        raise ValueError(f"extra_cost shape {extra.shape} != blocked shape {blocked.shape}")
    if use_extra and extra.min() < 0.0:
        raise ValueError("extra_cost must be >= 0 (the octile heuristic relies on it)")
    cells = _astar_kernel(blocked, sx, sy, tx, ty, extra, use_extra)
    if len(cells) == 0:
        return None
    return [(int(x), int(y)) for x, y in cells]


def path_cost(cells: list[tuple[int, int]], extra_cost: np.ndarray | None = None) -> float:
    """Return a cell path's cost under astar's step-cost rule."""
    total = 0.0
    for (ax, ay), (bx, by) in zip(cells[:-1], cells[1:], strict=True):
        step = SQRT2 if ax != bx and ay != by else 1.0
        total += step * (1.0 + (float(extra_cost[bx, by]) if extra_cost is not None else 0.0))
    return total
