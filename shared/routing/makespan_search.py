"""A compiled min-makespan routing search: split viewpoints among robots as open routes so that the last
robot is done as early as possible (ties: the least total travel), the same problem as OR-Tools' model in
shared/routing/ortools_routing.py.

Why not OR-Tools here: the routing coordinator solves about once a second on the server, with a wall-time
budget of 40 ms. OR-Tools' guided search stops at that budget, so its routes depended on the machine's
load (the same seed gave a 2-robot thesis-multi episode 126, 146 and 161 s), and in 40 ms, calling back
into Python for every arc, it went little past its first solution (a 40-viewpoint, 8-robot instance: a
makespan of 225 s, against 41 s after 3 s of its search). This search has a fixed amount of work, so it
gives the same routes on every machine:

- start: cheapest insertion (each step inserts the viewpoint, robot and position of least (makespan,
  total)), then a descent to a local optimum;
- descent: relocate a viewpoint to another robot's route, swap two viewpoints between routes, and 2-opt /
  or-opt inside each route (shared/routing/local_search.py); the first move in a fixed order that lowers
  (makespan, total) by more than ``MIN_GAIN`` is taken;
- then ``LNS_ROUNDS`` rounds of ruin and recreate: take out a viewpoint and its nearest others (a seeded
  generator picks them), insert them again in a random order, each where it adds least, descend, and
  keep the result unless it is worse.
"""

from __future__ import annotations

import numba
import numpy as np

from shared.routing.local_search import MIN_GAIN, _improve

# Rounds of ruin and recreate after the first descent (fixed, so the work and the result are too).
LNS_ROUNDS = 60
# A round takes out 1 to this fraction of the viewpoints, but up to at least MIN_RUIN and at most MAX_RUIN,
# and puts them back in a random order, each where it adds least.
RUIN_FRACTION = 0.4
MIN_RUIN = 4
MAX_RUIN = 10
# Moves per descent at most (a cap a local optimum of a few dozen viewpoints never reaches).
MAX_MOVES = 10_000
# The generator's seed: the same instance gets the same routes on every solve.
SEED = 12345


@numba.njit(cache=True)
def _arc(sc: np.ndarray, c: np.ndarray, r: int, a: int, b: int) -> float:
    """Return the travel time from node a (-1: robot r's start) to viewpoint b."""
    return sc[r, b] if a < 0 else c[a, b]


@numba.njit(cache=True)
def _route_cost(sc: np.ndarray, c: np.ndarray, routes: np.ndarray, ln: np.ndarray, r: int) -> float:
    """Return robot r's open-route cost."""
    if ln[r] == 0:
        return 0.0
    t = sc[r, routes[r, 0]]
    for k in range(1, ln[r]):
        t += c[routes[r, k - 1], routes[r, k]]
    return t


@numba.njit(cache=True)
def _better(ms: float, tot: float, ms0: float, tot0: float) -> bool:
    """Return True when (ms, tot) is lower than (ms0, tot0) by more than MIN_GAIN, makespan first."""
    return ms < ms0 - MIN_GAIN or (ms <= ms0 + MIN_GAIN and tot < tot0 - MIN_GAIN)


@numba.njit(cache=True)
def _max_other(cost: np.ndarray, a: int, b: int) -> float:
    """Return the largest route cost but those of routes a and b."""
    m = 0.0
    for r in range(len(cost)):
        if r != a and r != b and cost[r] > m:
            m = cost[r]
    return m


@numba.njit(cache=True)
def _insert(routes: np.ndarray, ln: np.ndarray, r: int, j: int, v: int) -> None:
    for k in range(ln[r], j, -1):
        routes[r, k] = routes[r, k - 1]
    routes[r, j] = v
    ln[r] += 1


@numba.njit(cache=True)
def _remove(routes: np.ndarray, ln: np.ndarray, r: int, i: int) -> None:
    for k in range(i, ln[r] - 1):
        routes[r, k] = routes[r, k + 1]
    ln[r] -= 1


@numba.njit(cache=True)
def _removal_delta(sc, c, routes, ln, a: int, i: int) -> float:
    """Return the change of route a's cost when its i-th viewpoint is taken out."""
    v = routes[a, i]
    p = routes[a, i - 1] if i > 0 else -1
    n = routes[a, i + 1] if i + 1 < ln[a] else -1
    d = -_arc(sc, c, a, p, v)
    if n >= 0:
        d += _arc(sc, c, a, p, n) - c[v, n]
    return d


@numba.njit(cache=True)
def _insertion_delta(sc, c, routes, ln, b: int, j: int, v: int) -> float:
    """Return the change of route b's cost when viewpoint v goes in at position j."""
    q = routes[b, j - 1] if j > 0 else -1
    n = routes[b, j] if j < ln[b] else -1
    d = _arc(sc, c, b, q, v)
    if n >= 0:
        d += c[v, n] - _arc(sc, c, b, q, n)
    return d


@numba.njit(cache=True)
def _relocate_step(sc, c, routes, ln, cost) -> bool:
    """Move the first viewpoint to another route whose move lowers (makespan, total); return True if one."""
    n_r = len(ln)
    ms0, tot0 = cost.max(), cost.sum()
    for a in range(n_r):
        for i in range(ln[a]):
            v = routes[a, i]
            ca = cost[a] + _removal_delta(sc, c, routes, ln, a, i)
            for b in range(n_r):
                if b == a:
                    continue
                rest = _max_other(cost, a, b)
                for j in range(ln[b] + 1):
                    cb = cost[b] + _insertion_delta(sc, c, routes, ln, b, j, v)
                    ms = max(rest, max(ca, cb))
                    if _better(ms, tot0 - cost[a] - cost[b] + ca + cb, ms0, tot0):
                        _remove(routes, ln, a, i)
                        _insert(routes, ln, b, j, v)
                        cost[a] = _route_cost(sc, c, routes, ln, a)
                        cost[b] = _route_cost(sc, c, routes, ln, b)
                        return True
    return False


@numba.njit(cache=True)
def _swap_delta(sc, c, routes, ln, a: int, i: int, w: int) -> float:
    """Return the change of route a's cost when its i-th viewpoint is replaced by w."""
    v = routes[a, i]
    p = routes[a, i - 1] if i > 0 else -1
    n = routes[a, i + 1] if i + 1 < ln[a] else -1
    d = _arc(sc, c, a, p, w) - _arc(sc, c, a, p, v)
    if n >= 0:
        d += c[w, n] - c[v, n]
    return d


@numba.njit(cache=True)
def _swap_step(sc, c, routes, ln, cost) -> bool:
    """Swap the first two viewpoints of different routes whose swap lowers (makespan, total)."""
    n_r = len(ln)
    ms0, tot0 = cost.max(), cost.sum()
    for a in range(n_r):
        for b in range(a + 1, n_r):
            rest = _max_other(cost, a, b)
            for i in range(ln[a]):
                for j in range(ln[b]):
                    v, w = routes[a, i], routes[b, j]
                    ca = cost[a] + _swap_delta(sc, c, routes, ln, a, i, w)
                    cb = cost[b] + _swap_delta(sc, c, routes, ln, b, j, v)
                    if _better(max(rest, max(ca, cb)), tot0 - cost[a] - cost[b] + ca + cb, ms0, tot0):
                        routes[a, i], routes[b, j] = w, v
                        cost[a] = _route_cost(sc, c, routes, ln, a)
                        cost[b] = _route_cost(sc, c, routes, ln, b)
                        return True
    return False


@numba.njit(cache=True)
def _intra_step(sc, c, routes, ln, cost) -> bool:
    """Order each route by 2-opt / or-opt from its robot's start; return True if one got cheaper."""
    improved = False
    for r in range(len(ln)):
        m = ln[r]
        if m < 2:
            continue
        sub = np.full((m + 1, m + 1), 1e12)  # node 0: the robot's start, never entered
        for k in range(m):
            sub[0, k + 1] = sc[r, routes[r, k]]
            for q in range(m):
                sub[k + 1, q + 1] = c[routes[r, k], routes[r, q]]
        o = np.arange(m + 1)
        new = _improve(sub, o, MAX_MOVES)
        if new < cost[r] - MIN_GAIN:
            nodes = routes[r, :m].copy()
            for k in range(m):
                routes[r, k] = nodes[o[k + 1] - 1]
            cost[r] = _route_cost(sc, c, routes, ln, r)
            improved = True
    return improved


@numba.njit(cache=True)
def _descend(sc, c, routes, ln, cost) -> None:
    """Improve the routes in place to a local optimum of relocate, swap and the routes' own orders."""
    for _ in range(MAX_MOVES):
        if not (_relocate_step(sc, c, routes, ln, cost) or _swap_step(sc, c, routes, ln, cost)
                or _intra_step(sc, c, routes, ln, cost)):
            break


@numba.njit(cache=True)
def _recreate(sc, c, routes, ln, cost, pending: np.ndarray, in_order: bool) -> None:
    """Insert the ``pending`` viewpoints one at a time where they add the least (makespan, added time):
    each step the viewpoint whose insertion is least, or with ``in_order`` each in ``pending``'s order."""
    n_r = len(ln)
    left = np.ones(len(pending), dtype=np.bool_)
    for step in range(len(pending)):
        best_ms, best_add, pick, pick_r, pick_j = np.inf, np.inf, -1, -1, -1
        for k in range(len(pending)):
            if not left[k] or (in_order and k != step):
                continue
            v = pending[k]
            for b in range(n_r):
                rest = _max_other(cost, b, b)
                for j in range(ln[b] + 1):
                    add = _insertion_delta(sc, c, routes, ln, b, j, v)
                    ms = max(rest, cost[b] + add)
                    if ms < best_ms - MIN_GAIN or (ms <= best_ms + MIN_GAIN and add < best_add - MIN_GAIN):
                        best_ms, best_add, pick, pick_r, pick_j = ms, add, k, b, j
        left[pick] = False
        _insert(routes, ln, pick_r, pick_j, pending[pick])
        cost[pick_r] = _route_cost(sc, c, routes, ln, pick_r)


@numba.njit(cache=True)
def _ruin(c, routes, ln, cost, sc, count: int) -> np.ndarray:
    """Take out ``count`` viewpoints and return them: a random one and its nearest others, or (every other
    round, at random) viewpoints drawn at random, half of them from the longest route."""
    n_r = len(ln)
    n_v = c.shape[0]
    taken = np.zeros(n_v, dtype=np.bool_)
    if np.random.randint(2) == 0:
        seed = np.random.randint(n_v)
        d = np.empty(n_v)
        for v in range(n_v):
            d[v] = min(c[seed, v], c[v, seed])
        d[seed] = -1.0
        taken[np.argsort(d, kind="mergesort")[:count]] = True
    else:
        longest = int(np.argmax(cost))
        for _ in range(min(ln[longest], (count + 1) // 2)):
            taken[routes[longest, np.random.randint(ln[longest])]] = True
        while taken.sum() < count:
            taken[np.random.randint(n_v)] = True
    for r in range(n_r):
        k = 0
        for i in range(ln[r]):
            if not taken[routes[r, i]]:
                routes[r, k] = routes[r, i]
                k += 1
        ln[r] = k
        cost[r] = _route_cost(sc, c, routes, ln, r)
    return np.flatnonzero(taken)


@numba.njit(cache=True)
def _solve(sc: np.ndarray, c: np.ndarray, rounds: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (routes (R, V), lengths (R,)): cheapest insertion, a descent, then ruin-and-recreate rounds."""
    np.random.seed(seed)
    n_r, n_v = sc.shape
    routes = np.zeros((n_r, n_v), dtype=np.int64)
    ln = np.zeros(n_r, dtype=np.int64)
    cost = np.zeros(n_r)
    _recreate(sc, c, routes, ln, cost, np.arange(n_v), False)
    _descend(sc, c, routes, ln, cost)
    best_routes, best_ln, best_cost = routes.copy(), ln.copy(), cost.copy()
    most = min(n_v, max(MIN_RUIN, min(MAX_RUIN, int(np.ceil(RUIN_FRACTION * n_v)))))
    for _ in range(rounds):
        routes[:], ln[:], cost[:] = best_routes, best_ln, best_cost
        count = 1 + np.random.randint(most)
        pending = _ruin(c, routes, ln, cost, sc, count)
        np.random.shuffle(pending)
        _recreate(sc, c, routes, ln, cost, pending, True)
        _descend(sc, c, routes, ln, cost)
        if not _better(best_cost.max(), best_cost.sum(), cost.max(), cost.sum()):  # no worse: kept
            best_routes, best_ln, best_cost = routes.copy(), ln.copy(), cost.copy()
    return best_routes, best_ln


def search_min_makespan_routes(start_cost: np.ndarray, cost: np.ndarray, rounds: int = LNS_ROUNDS
                               ) -> list[list[int]]:
    """Return one open route per robot over every viewpoint, of low (makespan, total): ``start_cost[r, v]``
    robot r's travel time to viewpoint v, ``cost[u, v]`` between viewpoints (finite, non-negative)."""
    sc = np.ascontiguousarray(start_cost, dtype=float)
    c = np.ascontiguousarray(cost, dtype=float)
    n_r, n_v = sc.shape
    if n_r == 0 or n_v == 0:
        return [[] for _ in range(n_r)]
    routes, ln = _solve(sc, c, int(rounds), SEED)
    return [[int(v) for v in routes[r, : ln[r]]] for r in range(n_r)]
