"""Travel-time costs on a planning grid: exact 8-connected path lengths (the distances A* finds without a
clearance cost) from a few sources to every cell or to a set of targets, and travel times that add the
turns a rotate-then-drive robot makes.

API
- ``grid_distances_m(free, sources_ij, resolution_m) -> (S, nx, ny)``: metres along 8-connected paths
  (steps of 1 and sqrt 2 cells, no diagonal corner cuts) from each source cell to every cell; inf where
  unreachable or when the source cell itself is not free.
- ``travel_time_matrix(free, resolution_m, origin_xy, from_xy, from_yaw_rad, to_xy, to_yaw_rad,
  max_speed_mps, max_yaw_rate_radps, settings) -> (S, T)`` seconds:
  path length / max_speed_mps
  + |turn from the start yaw to the departure heading| / max_yaw_rate_radps
  + |turn from the arrival heading to the target yaw| / max_yaw_rate_radps.
  The departure heading points from the start cell to the first path cell ``heading_lookahead_m`` along
  the path (or to the target when the path is shorter); the arrival heading points from the last path
  cell ``heading_lookahead_m`` before the target to the target. A None yaw array means "any yaw" (that
  turn costs nothing); a start and target in one cell cost the turn between the two yaws only. A start or
  target on a blocked cell is snapped to the nearest free cell within ``snap_radius_m`` (the snap's
  straight length is added to the path); inf where none is free or no path exists. The search runs on
  the grid pooled to ``pool_to_m`` cells (any free cell frees a pooled cell), so lengths are exact on that
  grid and within about a pooled cell per end of the fine grid's.
- ``free`` is bool (nx, ny) indexed [ix, iy] (the complement of grid.blocked_mask);
  ``origin_xy`` is the lower corner of cell [0, 0] in metres (OccupancyGrid2D.origin_xy).

How: one Dijkstra per source with a bucket queue of width one cell (Dinitz): every step is at least one
cell long, so every node in the lowest bucket is final and the queue costs O(1) per node. It stops once
every target is settled. Compiled with numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from shared.planning.grid import nearest_free_cell

SQRT2 = math.sqrt(2.0)
_MOVES = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))  # axis steps first
_STEP_CELLS = np.array([math.hypot(dx, dy) for dx, dy in _MOVES])
_BUCKETS = 3  # a step adds 1 or sqrt 2 cells, so pushes land at most two buckets ahead of the current one
# Searches a GridTravelTimes keeps: 64 on a 20 x 20 m grid of 0.1 m cells are 64 x 40,804 x 24 B, 63 MB.
MAX_KEPT_SEARCHES = 64


@dataclass(frozen=True)
class PathCostSettings:
    """How far along the path the departure and arrival headings look (m), and how far a blocked start or
    target may be moved to a free cell (m)."""

    heading_lookahead_m: float = 0.5
    snap_radius_m: float = 0.6
    # Travel times are searched on the grid pooled to cells of at least this size (m): a pooled cell is
    # free when any of its cells is, so no passage closes; the inflated obstacles of a planning grid are
    # thicker than two pooled cells, so no wall opens. 0.1 m pooling makes a 5 cm grid's search 4x cheaper.
    pool_to_m: float = 0.1


def move_masks(free: np.ndarray) -> np.ndarray:
    """Return uint8 flat ((nx + 2) * (ny + 2)) over the grid padded by one blocked cell: bit m set when move
    _MOVES[m] from that cell is allowed (both cells free, and for a diagonal both side cells free)."""
    nx, ny = free.shape
    pad = np.zeros((nx + 2, ny + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def shifted(dx: int, dy: int) -> np.ndarray:
        """Return the padded mask seen from each inner cell moved by (dx, dy)."""
        return pad[1 + dx : nx + 1 + dx, 1 + dy : ny + 1 + dy]

    bits = np.zeros((nx, ny), dtype=np.uint8)
    for m, (dx, dy) in enumerate(_MOVES):
        ok = free & shifted(dx, dy)
        if dx and dy:
            ok &= shifted(dx, 0) & shifted(0, dy)
        bits |= ok.astype(np.uint8) << m
    out = np.zeros((nx + 2, ny + 2), dtype=np.uint8)
    out[1:-1, 1:-1] = bits
    return out.reshape(-1)


@numba.njit(cache=True)
def _dijkstra(
    moves: np.ndarray,
    offsets: np.ndarray,
    steps: np.ndarray,
    source: int,
    is_target: np.ndarray,
    n_targets: int,
    dist: np.ndarray,
    parent: np.ndarray,
    buckets: np.ndarray,
) -> float:
    """Fill ``dist`` (cells) and ``parent`` over the padded flat grid from ``source``; stop once the
    ``n_targets`` cells flagged in ``is_target`` are settled (n_targets < 0: never stop early). Return the
    distance below which every cell's ``dist`` and ``parent`` are final: inf when the search ran out.

    A node sits in at most one entry per bucket (it is pushed again only when its bucket changes), so a
    popped entry whose distance no longer floors to the bucket is stale, and any other is final."""
    dist[:] = np.inf
    counts = np.zeros(_BUCKETS, dtype=np.int64)
    dist[source] = 0.0
    parent[source] = source
    buckets[0, 0] = source
    counts[0] = 1
    left = n_targets
    k = 0
    while counts[0] + counts[1] + counts[2] > 0:
        b = k % _BUCKETS
        i = 0
        while i < counts[b]:
            u = buckets[b, i]
            i += 1
            du = dist[u]
            if int(du) != k:
                continue
            if is_target[u]:
                left -= 1
                if left == 0:  # every cell of distance below k + 1 was reached from a final one: final
                    return k + 1.0
            bits = moves[u]
            for m in range(8):
                if not (bits >> m) & 1:
                    continue
                v = u + offsets[m]
                cand = du + steps[m]
                dv = dist[v]
                if cand >= dv:
                    continue
                dist[v] = cand
                parent[v] = u
                nb = int(cand)
                if dv == np.inf or int(dv) != nb:
                    slot = nb % _BUCKETS
                    buckets[slot, counts[slot]] = v
                    counts[slot] += 1
        counts[b] = 0
        k += 1
    return np.inf


def _offsets(ny: int) -> np.ndarray:
    """Return the flat index step of each move on a grid padded to ny + 2 columns."""
    return np.array([dx * (ny + 2) + dy for dx, dy in _MOVES], dtype=np.int64)


@numba.njit(cache=True)
def _distance_fields(moves: np.ndarray, offsets: np.ndarray, steps: np.ndarray, sources: np.ndarray):
    """Return (S, padded cells) distances in cells from each padded flat source (-1: an all-inf row)."""
    n = moves.size
    out = np.full((len(sources), n), np.inf)
    parent = np.empty(n, dtype=np.int64)
    buckets = np.empty((_BUCKETS, n), dtype=np.int64)
    no_target = np.zeros(n, dtype=np.bool_)
    for s in range(len(sources)):
        if sources[s] >= 0:
            _dijkstra(moves, offsets, steps, sources[s], no_target, -1, out[s], parent, buckets)
    return out


@numba.njit(cache=True)
def _heading(nyp: int, a: int, b: int) -> float:
    """Return the direction (rad) from padded flat cell a to padded flat cell b."""
    return math.atan2(b % nyp - a % nyp, b // nyp - a // nyp)


@numba.njit(cache=True)
def _paths_to_targets(
    moves: np.ndarray,
    offsets: np.ndarray,
    steps: np.ndarray,
    nyp: int,
    sources: np.ndarray,
    targets: np.ndarray,
    lookahead_cells: float,
):
    """Return (length in cells, departure heading, arrival heading), each (S, T), from padded flat sources
    to padded flat targets (-1 or unreachable: inf length, NaN headings)."""
    n = moves.size
    S, T = len(sources), len(targets)
    length = np.full((S, T), np.inf)
    depart = np.full((S, T), np.nan)
    arrive = np.full((S, T), np.nan)
    dist = np.empty(n)
    parent = np.empty(n, dtype=np.int64)
    buckets = np.empty((_BUCKETS, n), dtype=np.int64)
    is_target = np.zeros(n, dtype=np.bool_)
    n_targets = 0
    for t in range(T):
        if targets[t] >= 0 and not is_target[targets[t]]:
            is_target[targets[t]] = True
            n_targets += 1
    for s in range(S):
        src = sources[s]
        if src < 0 or n_targets == 0:
            continue
        _dijkstra(moves, offsets, steps, src, is_target, n_targets, dist, parent, buckets)
        for t in range(T):
            goal = targets[t]
            if goal < 0 or dist[goal] == np.inf:
                continue
            g_goal = dist[goal]
            length[s, t] = g_goal
            if goal == src:
                continue
            # Walk back from the goal: the last cell seen with g >= lookahead is the departure point, the
            # first with g <= g_goal - lookahead the arrival point.
            dep, arr = goal, src
            node = goal
            while node != src:
                if dist[node] >= lookahead_cells:
                    dep = node
                if arr == src and dist[node] <= g_goal - lookahead_cells:
                    arr = node
                node = parent[node]
            depart[s, t] = _heading(nyp, src, dep)
            arrive[s, t] = _heading(nyp, arr, goal)
    return length, depart, arrive


@numba.njit(cache=True)
def _walk_paths(dist: np.ndarray, parent: np.ndarray, departure: np.ndarray, src: int, nyp: int,
                targets: np.ndarray, lookahead_cells: float, length: np.ndarray, depart: np.ndarray,
                arrive: np.ndarray) -> None:
    """Fill one source's row of ``_paths_to_targets``'s result (``length``, ``depart``, ``arrive``, each
    (T,), inf and NaN on entry) from its search ``dist``, ``parent``, final at every target.

    The same cells as ``_paths_to_targets``'s walk back, found with less walking: the arrival point lies a
    look-ahead back from the goal, and the departure point (the path's first cell at least a look-ahead
    from the source) is shared by every cell behind it, so ``departure`` (-1: not known yet) keeps it for
    each cell walked, for the targets whose paths share their start."""
    for t in range(len(targets)):
        goal = targets[t]
        if goal < 0 or dist[goal] == np.inf:
            continue
        g_goal = dist[goal]
        length[t] = g_goal
        if goal == src:
            continue
        arr = src
        node = goal
        while node != src:
            if dist[node] <= g_goal - lookahead_cells:
                arr = node
                break
            node = parent[node]
        dep = goal
        if g_goal >= lookahead_cells:
            dep = _departure_cell(dist, parent, departure, goal, lookahead_cells)
        depart[t] = _heading(nyp, src, dep)
        arrive[t] = _heading(nyp, arr, goal)


@numba.njit(cache=True)
def _departure_cell(dist: np.ndarray, parent: np.ndarray, departure: np.ndarray, cell: int,
                    lookahead_cells: float) -> int:
    """Return the first cell at least ``lookahead_cells`` from the source on the path to ``cell`` (itself at
    least that far), and note it in ``departure`` for every cell walked."""
    node = cell
    while departure[node] < 0 and dist[parent[node]] >= lookahead_cells:
        node = parent[node]
    dep = departure[node] if departure[node] >= 0 else node
    node = cell
    while departure[node] < 0:
        departure[node] = dep
        if dist[parent[node]] < lookahead_cells:
            break
        node = parent[node]
    return dep


def _wrap_abs(a_rad: np.ndarray) -> np.ndarray:
    """Return |a| wrapped to [0, pi]."""
    return np.abs((a_rad + np.pi) % (2.0 * np.pi) - np.pi)


def _padded_flat(ij: np.ndarray, ny: int) -> np.ndarray:
    """Return the padded flat index of each (i, j) cell."""
    return (ij[:, 0] + 1) * (ny + 2) + ij[:, 1] + 1


def grid_distances_m(free: np.ndarray, sources_ij: np.ndarray, resolution_m: float) -> np.ndarray:
    """Return (S, nx, ny) metres along 8-connected paths from each source cell (inf where unreachable)."""
    free = np.ascontiguousarray(free, dtype=np.bool_)
    nx, ny = free.shape
    src = np.asarray(sources_ij, dtype=np.int64).reshape(-1, 2)
    ok = (src[:, 0] >= 0) & (src[:, 0] < nx) & (src[:, 1] >= 0) & (src[:, 1] < ny)
    ok[ok] = free[src[ok, 0], src[ok, 1]]
    flat = np.where(ok, _padded_flat(src, ny), -1)
    fields = _distance_fields(move_masks(free), _offsets(ny), _STEP_CELLS, flat)
    return fields.reshape(len(src), nx + 2, ny + 2)[:, 1:-1, 1:-1] * resolution_m


def _snap_cells(
    free: np.ndarray, resolution_m: float, origin_xy: tuple[float, float], xy: np.ndarray, radius_cells: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return (padded flat cell or -1, snap length in metres) of each point: its own cell when free, else
    the nearest free cell within radius_cells."""
    nx, ny = free.shape
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    ij = np.floor((xy - np.asarray(origin_xy, dtype=float)) / resolution_m).astype(np.int64)
    cells = np.full((len(xy), 2), -1, dtype=np.int64)
    snap_m = np.zeros(len(xy))
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < nx) & (ij[:, 1] >= 0) & (ij[:, 1] < ny)
    own = np.zeros(len(xy), dtype=bool)
    own[inside] = free[ij[inside, 0], ij[inside, 1]]
    cells[own] = ij[own]
    blocked = ~free if not own.all() else None
    for k in np.flatnonzero(~own):  # only the points off a free cell search (most stand on one)
        i, j = ij[k]
        cell = nearest_free_cell(blocked, (int(i), int(j)), radius_cells)
        if cell is not None:
            cells[k] = cell
            snap_m[k] = math.hypot(cell[0] - i, cell[1] - j) * resolution_m
    return np.where(cells[:, 0] >= 0, _padded_flat(cells, ny), -1), snap_m


def pool_free(free: np.ndarray, factor: int) -> np.ndarray:
    """Return the bool mask pooled by ``factor`` cells per axis: a pooled cell is free when any cell is."""
    if factor <= 1:
        return free
    nx, ny = free.shape
    px, py = -(-nx // factor) * factor, -(-ny // factor) * factor
    pad = np.zeros((px, py), dtype=bool)
    pad[:nx, :ny] = free
    return pad.reshape(px // factor, factor, py // factor, factor).any(axis=(1, 3))


def travel_time_matrix(
    free: np.ndarray,
    resolution_m: float,
    origin_xy: tuple[float, float],
    from_xy: np.ndarray,
    from_yaw_rad: np.ndarray | None,
    to_xy: np.ndarray,
    to_yaw_rad: np.ndarray | None,
    max_speed_mps: float,
    max_yaw_rate_radps: float,
    settings: PathCostSettings = PathCostSettings(),
) -> np.ndarray:
    """Return (S, T) seconds from each start pose to each target pose (inf when unreachable)."""
    _check_limits(max_speed_mps, max_yaw_rate_radps)
    free, resolution_m = _pooled(free, resolution_m, settings)
    ny = free.shape[1]
    radius_cells = int(settings.snap_radius_m / resolution_m)
    src, src_snap_m = _snap_cells(free, resolution_m, origin_xy, from_xy, radius_cells)
    dst, dst_snap_m = _snap_cells(free, resolution_m, origin_xy, to_xy, radius_cells)
    lookahead = settings.heading_lookahead_m / resolution_m
    args = (move_masks(free), _offsets(ny), _STEP_CELLS, ny + 2)
    reverse = len(dst) < len(src)
    # Fewer searches from the targets: the paths are the same ones reversed, and so are the headings.
    paths = _paths_to_targets(*args, dst, src, lookahead) if reverse else _paths_to_targets(*args, src, dst,
                                                                                             lookahead)
    return _times_of_paths(paths, reverse, resolution_m, src_snap_m, dst_snap_m, from_yaw_rad, to_yaw_rad,
                           max_speed_mps, max_yaw_rate_radps)


def _check_limits(max_speed_mps: float, max_yaw_rate_radps: float) -> None:
    if max_speed_mps <= 0.0 or max_yaw_rate_radps <= 0.0:
        raise ValueError("travel times need a positive max_speed_mps and max_yaw_rate_radps")


def _pooled(free: np.ndarray, resolution_m: float, settings: PathCostSettings) -> tuple[np.ndarray, float]:
    """Return (the free mask pooled to ``settings.pool_to_m``, its cell size in metres)."""
    factor = max(1, int(settings.pool_to_m / resolution_m + 1e-9))
    return np.ascontiguousarray(pool_free(np.asarray(free, dtype=bool), factor)), resolution_m * factor


def _times_of_paths(paths, reverse: bool, resolution_m: float, src_snap_m: np.ndarray, dst_snap_m: np.ndarray,
                    from_yaw_rad, to_yaw_rad, max_speed_mps: float, max_yaw_rate_radps: float) -> np.ndarray:
    """Return (S, T) seconds from the paths' (length, departure, arrival), searched from the targets when
    ``reverse``."""
    length, depart, arrive = paths
    if reverse:
        length, depart, arrive = length.T, arrive.T + np.pi, depart.T + np.pi
    length_m = length * resolution_m + src_snap_m[:, None] + dst_snap_m[None, :]
    turn_rad = np.zeros(length.shape)
    moves = ~np.isnan(depart)  # reachable, and the target lies in another cell
    if from_yaw_rad is not None:
        start_yaw = np.asarray(from_yaw_rad, dtype=float).reshape(-1, 1)
        turn_rad += np.where(moves, _wrap_abs(depart - start_yaw), 0.0)
    if to_yaw_rad is not None:
        goal_yaw = np.asarray(to_yaw_rad, dtype=float).reshape(1, -1)
        turn_rad += np.where(moves, _wrap_abs(goal_yaw - arrive), 0.0)
        if from_yaw_rad is not None:
            turn_rad += np.where(~moves, _wrap_abs(goal_yaw - start_yaw), 0.0)
    return np.where(np.isfinite(length), length_m / max_speed_mps + turn_rad / max_yaw_rate_radps, np.inf)


class GridTravelTimes:
    """``travel_time_matrix`` bound to one grid and one robot's limits: call it with start and target poses
    (the shape of shared/coordination/coordinator.TravelTimes). It keeps the pooled grid and the searches it
    ran (up to ``MAX_KEPT_SEARCHES``), each with how far it is final, so a source asked about again costs
    only the walks back while its targets lie within that; the times are ``travel_time_matrix``'s."""

    def __init__(
        self,
        free: np.ndarray,
        resolution_m: float,
        origin_xy: tuple[float, float],
        max_speed_mps: float,
        max_yaw_rate_radps: float,
        settings: PathCostSettings = PathCostSettings(),
    ) -> None:
        _check_limits(max_speed_mps, max_yaw_rate_radps)
        self.free, self.resolution_m = _pooled(free, resolution_m, settings)  # the grid searched, its cell
        self.origin_xy = (float(origin_xy[0]), float(origin_xy[1]))
        self.max_speed_mps = max_speed_mps
        self.max_yaw_rate_radps = max_yaw_rate_radps
        self.settings = settings
        self._moves = self._buckets = None  # made at the first search
        # Padded flat source -> its last search: (dist, parent, the distance below which they are final, each
        # cell's departure cell or -1, filled by the walks back).
        self._kept: dict[int, tuple[np.ndarray, np.ndarray, float, np.ndarray]] = {}
        self.searches = 0  # searches run; every other source asked about was answered from a kept one

    def __call__(
        self,
        from_xy: np.ndarray,
        from_yaw_rad: np.ndarray | None,
        to_xy: np.ndarray,
        to_yaw_rad: np.ndarray | None,
    ) -> np.ndarray:
        """Return (S, T) seconds (inf where no path)."""
        res, s = self.resolution_m, self.settings
        radius_cells = int(s.snap_radius_m / res)
        src, src_snap_m = _snap_cells(self.free, res, self.origin_xy, from_xy, radius_cells)
        dst, dst_snap_m = _snap_cells(self.free, res, self.origin_xy, to_xy, radius_cells)
        reverse = len(dst) < len(src)  # as travel_time_matrix: the same paths, the same times
        a, b = (dst, src) if reverse else (src, dst)
        paths = self._paths(a, b, s.heading_lookahead_m / res)
        return _times_of_paths(paths, reverse, res, src_snap_m, dst_snap_m, from_yaw_rad, to_yaw_rad,
                               self.max_speed_mps, self.max_yaw_rate_radps)

    def _paths(self, sources: np.ndarray, targets: np.ndarray, lookahead_cells: float):
        """Return ``_paths_to_targets``'s result, from the kept search of a source where it is final at every
        target, else from a new search (kept in its place)."""
        shape = (len(sources), len(targets))
        length, depart, arrive = np.full(shape, np.inf), np.full(shape, np.nan), np.full(shape, np.nan)
        on_grid = targets[targets >= 0]
        if len(on_grid) == 0:  # no target on the grid: nothing to search for
            return length, depart, arrive
        nyp = self.free.shape[1] + 2
        for s, src in enumerate(int(c) for c in sources):
            if src < 0:
                continue
            dist, parent, departure = self._search(src, on_grid)
            _walk_paths(dist, parent, departure, src, nyp, targets, lookahead_cells, length[s], depart[s],
                        arrive[s])
        return length, depart, arrive

    def _search(self, src: int, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return (dist, parent, departure cells) from ``src``, final at every cell of ``targets``: kept, or
        searched anew."""
        kept = self._kept.get(src)
        if kept is not None and (kept[2] == np.inf or bool((kept[0][targets] < kept[2]).all())):
            return kept[0], kept[1], kept[3]
        if self._moves is None:
            self._moves = move_masks(self.free)
            self._buckets = np.empty((_BUCKETS, self._moves.size), dtype=np.int64)
        n = self._moves.size
        is_target = np.zeros(n, dtype=bool)
        is_target[targets] = True
        dist, parent = np.empty(n), np.empty(n, dtype=np.int64)
        final_below = _dijkstra(self._moves, _offsets(self.free.shape[1]), _STEP_CELLS, src, is_target,
                                int(is_target.sum()), dist, parent, self._buckets)
        if len(self._kept) >= MAX_KEPT_SEARCHES:
            self._kept = {}
        departure = np.full(n, -1, dtype=np.int64)
        self._kept[src] = (dist, parent, final_below, departure)
        self.searches += 1
        return dist, parent, departure
