"""Path conversion: drop intermediate cells on straight runs, map cells to metres, optional shortcuts."""

from __future__ import annotations

import numpy as np

from shared.planning.grid import OccupancyGrid2D


def simplify_path(cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Return the path keeping the first and last cell and every cell where the step direction changes."""
    if len(cells) <= 2:
        return list(cells)
    out = [cells[0]]
    for prev, cur, nxt in zip(cells[:-2], cells[1:-1], cells[2:], strict=True):
        if (cur[0] - prev[0], cur[1] - prev[1]) != (nxt[0] - cur[0], nxt[1] - cur[1]):
            out.append(cur)
    out.append(cells[-1])
    return out


def cells_to_waypoints(grid: OccupancyGrid2D, cells: list[tuple[int, int]]) -> list[tuple[float, float]]:
    """Return the cell centres in metres."""
    return [grid.cell_to_world(ix, iy) for ix, iy in cells]


def line_is_clear(
    blocked: np.ndarray,
    a: tuple[int, int],
    b: tuple[int, int],
    clearance_m: np.ndarray | None = None,
    min_clearance_m: float = -np.inf,
) -> bool:
    """Return True when the Bresenham line a..b crosses no blocked cell, cuts no blocked corner and, given
    ``clearance_m`` (per cell, metres to the blocked zone), keeps at least ``min_clearance_m`` of it."""
    (x, y), (x1, y1) = a, b
    dx, dy = abs(x1 - x), -abs(y1 - y)
    sx, sy = (1 if x1 > x else -1), (1 if y1 > y else -1)
    err = dx + dy
    while True:
        if blocked[x, y] or (clearance_m is not None and clearance_m[x, y] < min_clearance_m):
            return False
        if (x, y) == (x1, y1):
            return True
        e2 = 2 * err
        step_x, step_y = e2 >= dy, e2 <= dx
        if step_x and step_y and (blocked[x + sx, y] or blocked[x, y + sy]):
            return False
        if step_x:
            err += dy
            x += sx
        if step_y:
            err += dx
            y += sy


def line_min_clearance_m(clearance_m: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> float:
    """Return the least clearance (metres) over the cells of the Bresenham line a..b."""
    (x, y), (x1, y1) = a, b
    dx, dy = abs(x1 - x), -abs(y1 - y)
    sx, sy = (1 if x1 > x else -1), (1 if y1 > y else -1)
    err, least = dx + dy, float(clearance_m[x, y])
    while (x, y) != (x1, y1):
        e2 = 2 * err
        if e2 >= dy:
            err += dy
            x += sx
        if e2 <= dx:
            err += dx
            y += sy
        least = min(least, float(clearance_m[x, y]))
    return least


def shortcut_path(
    blocked: np.ndarray,
    cells: list[tuple[int, int]],
    clearance_m: np.ndarray | None = None,
    slack_m: float = 0.0,
) -> list[tuple[int, int]]:
    """Return the path with each kept cell joined to the farthest later cell it has a clear line to.

    Given ``clearance_m`` (per cell, metres to the blocked zone), a shortcut must also keep the clearance of
    the path it replaces, less ``slack_m``: a line of sight alone would pull every bend around an obstacle
    onto the inflated zone's edge, where the searched path (with its clearance cost) kept away from it."""
    if len(cells) <= 2:
        return list(cells)
    seg = None
    if clearance_m is not None:  # the least clearance of each straight run of the given path
        seg = [line_min_clearance_m(clearance_m, a, b) for a, b in zip(cells[:-1], cells[1:], strict=True)]
    out = [cells[0]]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not _shortcut_ok(blocked, cells, i, j, clearance_m, seg, slack_m):
            j -= 1
        out.append(cells[j])
        i = j
    return out


def _shortcut_ok(blocked, cells, i, j, clearance_m, seg, slack_m) -> bool:
    """Return True when cells[i] may be joined straight to cells[j] (see ``shortcut_path``)."""
    if seg is None:
        return line_is_clear(blocked, cells[i], cells[j])
    return line_is_clear(blocked, cells[i], cells[j], clearance_m, min(seg[i:j]) - slack_m)
