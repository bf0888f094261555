"""A compiled open-path TSP descent for tours that are solved every planning round.

OR-Tools (shared/routing/ortools_routing.py) builds a model on every solve: about 5 ms for 25 nodes,
before any search. A global tour is ordered at least once a second, within the robot's 50 ms decision
budget, so its order comes from this descent instead. It starts once from every first stop: that stop,
then cheapest arc, then 2-opt (reverse a stretch; the costs are asymmetric, so both directions are summed)
and or-opt (move a run of 1-3 stops elsewhere) to a local optimum; the cheapest of these wins. From the
nearest-neighbour start alone, the first stop (the one the robot drives to) differed from OR-Tools' guided
search's on 12 % of a real episode's tours, and one start per first stop is about 1 ms at 25 stops. Each
move is priced in O(1) from prefix sums; moves are tried in a fixed order and the first that saves more
than ``MIN_GAIN`` is taken, so the order is the same on every solve.
"""

from __future__ import annotations

import numba
import numpy as np

# A move must save more than this (the cost's unit, seconds) to be taken: float noise is no improvement.
MIN_GAIN = 1e-9
# Or-opt moves runs of up to this many consecutive stops.
MAX_RUN = 3


@numba.njit(cache=True)
def _cheapest_arc(c: np.ndarray, start: int, first: int) -> np.ndarray:
    """Return the nearest-neighbour order from ``start`` through ``first`` (the lowest index on ties)."""
    n = c.shape[0]
    order = np.empty(n, dtype=np.int64)
    used = np.zeros(n, dtype=np.bool_)
    order[0], used[start] = start, True
    order[1], used[first] = first, True
    for k in range(2, n):
        last, best, pick = order[k - 1], np.inf, -1
        for j in range(n):
            if not used[j] and c[last, j] < best:
                best, pick = c[last, j], j
        if pick < 0:  # only inf arcs left: take the lowest unused index
            for j in range(n):
                if not used[j]:
                    pick = j
                    break
        order[k], used[pick] = pick, True
    return order


@numba.njit(cache=True)
def _prefix(c: np.ndarray, o: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the forward and backward prefix sums of the arcs along ``o``."""
    n = len(o)
    fwd, bwd = np.zeros(n), np.zeros(n)
    for k in range(1, n):
        fwd[k] = fwd[k - 1] + c[o[k - 1], o[k]]
        bwd[k] = bwd[k - 1] + c[o[k], o[k - 1]]
    return fwd, bwd


@numba.njit(cache=True)
def _two_opt_step(c: np.ndarray, o: np.ndarray) -> bool:
    """Reverse the first stretch o[i..j] (i >= 1) whose reversal saves cost; return True if one was."""
    n = len(o)
    fwd, bwd = _prefix(c, o)
    for i in range(1, n - 1):
        for j in range(i + 1, n):
            old = c[o[i - 1], o[i]] + (fwd[j] - fwd[i])
            new = c[o[i - 1], o[j]] + (bwd[j] - bwd[i])
            if j < n - 1:
                old += c[o[j], o[j + 1]]
                new += c[o[i], o[j + 1]]
            if old - new > MIN_GAIN:
                o[i : j + 1] = o[i : j + 1][::-1].copy()
                return True
    return False


@numba.njit(cache=True)
def _or_opt_step(c: np.ndarray, o: np.ndarray) -> bool:
    """Move the first run o[i:i+L] (L <= MAX_RUN, i >= 1) whose move behind another stop saves cost."""
    n = len(o)
    for run in range(1, MAX_RUN + 1):
        for i in range(1, n - run + 1):
            a, s, e = o[i - 1], o[i], o[i + run - 1]
            b = o[i + run] if i + run < n else -1
            # Taking the run out joins a to b (or leaves a last).
            out_gain = c[a, s] + (c[e, b] if b >= 0 else 0.0) - (c[a, b] if b >= 0 else 0.0)
            for p in range(n):  # insert after o[p], p outside the run and not its predecessor
                if i - 1 <= p <= i + run - 1:
                    continue
                x = o[p]
                y = o[p + 1] if p + 1 < n else -1
                add = c[x, s] + (c[e, y] - c[x, y] if y >= 0 else 0.0)
                if out_gain - add > MIN_GAIN:
                    seg = o[i : i + run].copy()
                    rest = np.concatenate((o[:i], o[i + run :]))
                    q = p if p < i else p - run  # o[p]'s index in rest
                    o[:] = np.concatenate((rest[: q + 1], seg, rest[q + 1 :]))
                    return True
    return False


@numba.njit(cache=True)
def _improve(c: np.ndarray, o: np.ndarray, max_moves: int) -> float:
    """Improve ``o`` in place by 2-opt and or-opt to a local optimum; return its cost."""
    for _ in range(max_moves):
        if not (_two_opt_step(c, o) or _or_opt_step(c, o)):
            break
    total = 0.0
    for k in range(1, len(o)):
        total += c[o[k - 1], o[k]]
    return total


@numba.njit(cache=True)
def _descent(c: np.ndarray, start: int, max_moves: int) -> np.ndarray:
    """Return the cheapest local optimum over one start per first stop; on ties the nearest-neighbour
    start's, then the lowest first stop."""
    n = c.shape[0]
    nearest = -1
    for j in range(n):
        if j != start and (nearest < 0 or c[start, j] < c[start, nearest]):
            nearest = j
    best, best_cost = np.empty(0, dtype=np.int64), np.inf
    for k in range(-1, n):  # the nearest first stop, then every other by index
        first = nearest if k < 0 else k
        if first == start or (k >= 0 and first == nearest):
            continue
        o = _cheapest_arc(c, start, first)
        cost = _improve(c, o, max_moves)
        if best_cost - cost > MIN_GAIN:
            best, best_cost = o, cost
    return best


# Moves per start at most (a cap that a local optimum of a few dozen stops never reaches; it bounds the time).
MAX_MOVES = 10_000


def local_search_open_tsp_order(cost: np.ndarray, start: int = 0) -> list[int]:
    """Return an open-path order from ``start`` over every node: the cheapest of the 2-opt / or-opt local
    optima from each first stop, of ``cost[i, j]`` (asymmetric travel times; inf for no path is priced as
    a very long arc)."""
    c = np.asarray(cost, dtype=float)
    if c.ndim != 2 or c.shape[0] != c.shape[1]:
        raise ValueError(f"cost must be a square matrix, got shape {c.shape}")
    n = len(c)
    if not 0 <= start < max(n, 1):
        raise ValueError(f"start {start} is not a node of a {n}-node matrix")
    if n <= 2:
        return [start] + [i for i in range(n) if i != start]
    from shared.routing.ortools_routing import UNREACHABLE_COST_S

    c = np.where(np.isfinite(c), np.minimum(c, UNREACHABLE_COST_S), UNREACHABLE_COST_S)
    if np.any(c < 0):
        raise ValueError("cost must be non-negative")
    return [int(i) for i in _descent(np.ascontiguousarray(c), int(start), MAX_MOVES)]
