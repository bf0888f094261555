"""Open asymmetric TSP and min-makespan vehicle routing over travel-time matrices, with OR-Tools.

OR-Tools (Apache-2.0) is the well-kept solver here; LKH-based packages carry a non-commercial licence.
Costs are seconds (any non-negative unit works); they are scaled to integer milliseconds for the solver.
Both solvers are deterministic for the same input: first solution by cheapest arc, then guided local
search until the time limit, and small instances (where the limit could cut the search short) are
solved exactly instead.
"""

from __future__ import annotations

import enum
import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np
from ortools.constraint_solver import pywrapcp, routing_enums_pb2

# Costs are scaled to integers: one solver unit is a millisecond of travel.
COST_SCALE = 1000.0
# Arcs costlier than this (s) are "no path": the solver avoids them when it can.
UNREACHABLE_COST_S = 1e6
# Exhaustive search below this many nodes (open TSP: (n-1)! orders; 7! = 5040 is instant).
EXACT_TSP_MAX_NODES = 8
# Exact makespan routing up to this many viewpoints: Held-Karp per robot (2^V V^2), then a subset DP over
# the robots (R 3^V), in Python: 6 viewpoints for 8 robots take a few ms, 8 take ~0.3 s. OR-Tools'
# time-limited search misses the optimum on such small instances, and its result depends on the load.
EXACT_VRP_MAX_VIEWPOINTS = 6
# Costs compared to this many decimals (s) when ranking exhaustive solutions, so float noise is no tie-break.
COST_DIGITS = 9


class RoutingSolver(enum.Enum):
    """Who solves instances past the exact sizes: OR-Tools' guided search (until ``time_limit_s``: its
    result depends on the machine's load), or the compiled search of a fixed amount of work
    (shared/routing/makespan_search.py; one robot: shared/routing/local_search.py)."""

    ORTOOLS = "ortools"
    SEARCH = "search"


@dataclass(frozen=True)
class RoutingSettings:
    """Solver budget: wall time per solve (s), whether small instances are solved exactly, and the solver
    of the others."""

    time_limit_s: float = 0.05
    exact_small: bool = True
    solver: RoutingSolver = RoutingSolver.ORTOOLS

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_limit_s) and self.time_limit_s > 0):
            raise ValueError(f"time_limit_s must be > 0, got {self.time_limit_s}")


def _check_square(cost: np.ndarray) -> np.ndarray:
    """Return ``cost`` as float (n, n) with inf/NaN set to UNREACHABLE_COST_S; raise on a bad shape."""
    c = np.asarray(cost, dtype=float)
    if c.ndim != 2 or c.shape[0] != c.shape[1]:
        raise ValueError(f"cost must be a square matrix, got shape {c.shape}")
    if np.any(c < 0):
        raise ValueError("cost must be non-negative")
    return np.where(np.isfinite(c), np.minimum(c, UNREACHABLE_COST_S), UNREACHABLE_COST_S)


def _int_costs(c: np.ndarray) -> list[list[int]]:
    return np.rint(c * COST_SCALE).astype(np.int64).tolist()


def _search_parameters(time_limit_s: float) -> pywrapcp.DefaultRoutingSearchParameters:
    p = pywrapcp.DefaultRoutingSearchParameters()
    p.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    p.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    p.time_limit.FromMilliseconds(max(1, int(round(time_limit_s * 1000))))
    return p


def open_path_cost(order: list[int], cost: np.ndarray) -> float:
    """Return the cost of the open path visiting ``order``."""
    c = np.asarray(cost, dtype=float)
    return float(sum(c[a, b] for a, b in itertools.pairwise(order)))


@functools.lru_cache(maxsize=EXACT_TSP_MAX_NODES)
def _permutations(m: int) -> np.ndarray:
    """Return every permutation of range(m) as rows (m!, m), in itertools order."""
    return np.asarray(list(itertools.permutations(range(m))), dtype=np.int64).reshape(-1, m)


def _exact_open_tsp(c: np.ndarray, start: int) -> list[int]:
    rest = np.asarray([i for i in range(len(c)) if i != start], dtype=np.int64)
    perms = rest[_permutations(len(rest))]
    cost = c[start, perms[:, 0]]
    for k in range(1, perms.shape[1]):  # summed leg by leg, in the order open_path_cost sums them
        cost = cost + c[perms[:, k - 1], perms[:, k]]
    # The first permutation (itertools order) of least cost at COST_DIGITS, as a scan would keep it.
    best = int(np.argmin(np.round(cost, COST_DIGITS)))
    return [start, *perms[best].tolist()]


def open_tsp_order(cost: np.ndarray, start: int = 0, settings: RoutingSettings | None = None) -> list[int]:
    """Return the order (starting at ``start``) that visits every node once with least open-path cost.

    ``cost[i, j]`` is the (asymmetric) travel time from i to j; the path ends anywhere."""
    s = settings or RoutingSettings()
    c = _check_square(cost)
    n = len(c)
    if not 0 <= start < max(n, 1):
        raise ValueError(f"start {start} is not a node of a {n}-node matrix")
    if n <= 2:
        return [start] + [i for i in range(n) if i != start]
    if s.exact_small and n <= EXACT_TSP_MAX_NODES:
        return _exact_open_tsp(c, start)
    # Open path: a dummy end node, free to reach from anywhere and free to leave to the start.
    ext = np.zeros((n + 1, n + 1))
    ext[:n, :n] = c
    manager = pywrapcp.RoutingIndexManager(n + 1, 1, [start], [n])
    routing = pywrapcp.RoutingModel(manager)
    ints = _int_costs(ext)
    cb = routing.RegisterTransitCallback(
        lambda i, j: ints[manager.IndexToNode(i)][manager.IndexToNode(j)]
    )
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    sol = routing.SolveWithParameters(_search_parameters(s.time_limit_s))
    if sol is None:
        return [start] + [i for i in range(n) if i != start]
    order, idx = [], routing.Start(0)
    while not routing.IsEnd(idx):
        order.append(manager.IndexToNode(idx))
        idx = sol.Value(routing.NextVar(idx))
    return order


@dataclass(frozen=True)
class Routes:
    """Per-robot routes: ``routes[r]`` lists viewpoint indices in visiting order; costs in seconds."""

    routes: list[list[int]]
    route_costs_s: list[float]

    @property
    def makespan_s(self) -> float:
        """Return the longest route's cost."""
        return max(self.route_costs_s, default=0.0)


def route_costs(routes: list[list[int]], start_cost: np.ndarray, cost: np.ndarray) -> list[float]:
    """Return each robot's open-route cost: start to first viewpoint, then along the route."""
    out = []
    for r, route in enumerate(routes):
        if not route:
            out.append(0.0)
            continue
        out.append(float(start_cost[r, route[0]]) + open_path_cost(route, cost))
    return out


def _subset_paths(first_cost: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """Held-Karp over subsets: each subset's least open-path cost from a start, and that path."""
    n_v = len(first_cost)
    full = 1 << n_v
    g = np.full((full, n_v), math.inf)  # g[S, j]: least cost covering S, ending at j
    back = np.full((full, n_v), -1, dtype=np.int64)
    for j in range(n_v):
        g[1 << j, j] = first_cost[j]
    for mask in range(1, full):
        for j in range(n_v):
            if not mask >> j & 1 or mask == 1 << j:
                continue
            prev = mask ^ (1 << j)
            cand = g[prev] + cost[:, j]
            i = int(np.argmin(cand))
            g[mask, j], back[mask, j] = cand[i], i
    best = g.min(axis=1)
    best[0] = 0.0
    paths: list[list[int]] = [[]]
    for mask in range(1, full):
        j, m, path = int(np.argmin(g[mask])), mask, []
        while j >= 0:
            path.append(j)
            j, m = int(back[m, j]), m ^ (1 << j)
        paths.append(path[::-1])
    return best, paths


def _exact_min_makespan(start_cost: np.ndarray, cost: np.ndarray) -> list[list[int]]:
    """Exact: each robot's best path per subset (Held-Karp), then the partition of least (makespan, total)."""
    n_r, n_v = start_cost.shape
    full = 1 << n_v
    per_robot = [_subset_paths(start_cost[r], cost) for r in range(n_r)]
    # h[S]: best (makespan, total) covering S with the robots so far, and the subset the last robot took.
    h: list[tuple[float, float]] = [(0.0, 0.0)] + [(math.inf, math.inf)] * (full - 1)
    choices: list[list[int]] = []
    for r in range(n_r):
        cost_r = per_robot[r][0]
        nh: list[tuple[float, float]] = [(math.inf, math.inf)] * full
        pick = [0] * full
        for mask in range(full):
            sub = mask
            while True:  # every submask (the robot's share), including the empty one
                rest = h[mask ^ sub]
                key = (
                    round(max(rest[0], float(cost_r[sub])), COST_DIGITS),
                    round(rest[1] + float(cost_r[sub]), COST_DIGITS),
                )
                if key < nh[mask]:
                    nh[mask], pick[mask] = key, sub
                if sub == 0:
                    break
                sub = (sub - 1) & mask
        h = nh
        choices.append(pick)
    routes: list[list[int]] = [[] for _ in range(n_r)]
    mask = full - 1
    for r in range(n_r - 1, -1, -1):
        sub = choices[r][mask]
        routes[r] = per_robot[r][1][sub] if sub else []
        mask ^= sub
    return routes


def min_makespan_routes(
    start_cost: np.ndarray, cost: np.ndarray, settings: RoutingSettings | None = None
) -> Routes:
    """Split viewpoints among robots as open routes that minimise the longest route (the makespan).

    ``start_cost[r, v]`` is robot r's travel time from its pose to viewpoint v; ``cost[u, v]`` between
    viewpoints. Ties in makespan go to the least total time. Every viewpoint is on exactly one route."""
    s = settings or RoutingSettings()
    sc = np.asarray(start_cost, dtype=float)
    if sc.ndim != 2:
        raise ValueError(f"start_cost must be (robots, viewpoints), got shape {sc.shape}")
    c = _check_square(cost) if sc.shape[1] else np.zeros((0, 0))
    n_r, n_v = sc.shape
    if c.shape != (n_v, n_v):
        raise ValueError(f"cost must be ({n_v}, {n_v}), got {c.shape}")
    if np.any(sc < 0):
        raise ValueError("start_cost must be non-negative")
    sc = np.where(np.isfinite(sc), np.minimum(sc, UNREACHABLE_COST_S), UNREACHABLE_COST_S)
    if n_r == 0 or n_v == 0:
        return Routes([[] for _ in range(n_r)], [0.0] * n_r)
    if s.solver is RoutingSolver.SEARCH and not (s.exact_small and n_v <= EXACT_VRP_MAX_VIEWPOINTS):
        from shared.routing.makespan_search import search_min_makespan_routes

        routes = search_min_makespan_routes(sc, c)
        return Routes(routes, route_costs(routes, sc, c))
    if n_r == 1:
        full = np.zeros((n_v + 1, n_v + 1))
        full[0, 1:] = sc[0]
        full[1:, 1:] = c
        full[1:, 0] = UNREACHABLE_COST_S
        order = [v - 1 for v in open_tsp_order(full, 0, s)[1:]]
        return Routes([order], route_costs([order], sc, c))
    if s.exact_small and n_v <= EXACT_VRP_MAX_VIEWPOINTS:
        routes = _exact_min_makespan(sc, c)
        return Routes(routes, route_costs(routes, sc, c))
    routes = _solve_vrp(sc, c, s)
    return Routes(routes, route_costs(routes, sc, c))


def _solve_vrp(sc: np.ndarray, c: np.ndarray, s: RoutingSettings) -> list[list[int]]:
    """Nodes: robots' starts 0..R-1, viewpoints R..R+V-1, one shared free end R+V."""
    n_r, n_v = sc.shape
    n = n_r + n_v + 1
    end = n - 1
    full = np.full((n, n), UNREACHABLE_COST_S)
    full[:n_r, n_r:end] = sc
    full[n_r:end, n_r:end] = c
    full[:, end] = 0.0
    np.fill_diagonal(full, 0.0)
    ints = _int_costs(full)
    manager = pywrapcp.RoutingIndexManager(n, n_r, list(range(n_r)), [end] * n_r)
    routing = pywrapcp.RoutingModel(manager)
    cb = routing.RegisterTransitCallback(
        lambda i, j: ints[manager.IndexToNode(i)][manager.IndexToNode(j)]
    )
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    horizon = int(min(np.sum(np.minimum(full, UNREACHABLE_COST_S)) * COST_SCALE, 2**62))
    routing.AddDimension(cb, 0, max(horizon, 1), True, "time")
    # The makespan term dominates the sum of arc costs (the tie-break toward less total travel).
    routing.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(100)
    sol = routing.SolveWithParameters(_search_parameters(s.time_limit_s))
    if sol is None:  # no solution in the budget: nearest robot per viewpoint, in index order
        owner = np.argmin(sc, axis=0)
        return [[int(v) for v in range(n_v) if owner[v] == r] for r in range(n_r)]
    routes = []
    for r in range(n_r):
        idx, route = sol.Value(routing.NextVar(routing.Start(r))), []
        while not routing.IsEnd(idx):
            route.append(manager.IndexToNode(idx) - n_r)
            idx = sol.Value(routing.NextVar(idx))
        routes.append(route)
    return routes
