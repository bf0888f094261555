"""The compiled min-makespan search: valid routes, the same routes on every solve, the exact optimum on
small instances (brute force by Held-Karp), and no worse than OR-Tools' own descent to a local optimum
on fleet-sized ones."""

from __future__ import annotations

import numpy as np
import pytest
from ortools.constraint_solver import routing_enums_pb2

import shared.routing.ortools_routing as ortools_routing
from shared.routing.makespan_search import search_min_makespan_routes
from shared.routing.ortools_routing import (
    RoutingSettings,
    RoutingSolver,
    _exact_min_makespan,
    min_makespan_routes,
    route_costs,
)

SPEED_MPS, YAW_RATE_RADPS = 0.4, 1.2
# Small instances: the search's makespan equals the exact one on at least this share of the seeds, and
# is never more than EXACT_GAP above it (measured: 28 of 30 equal, the worst 1.2 % above).
EXACT_SHARE, EXACT_GAP = 0.9, 1.05
# Fleet-sized instances: no worse than OR-Tools' greedy descent (a deterministic local optimum, about ten
# times the time) summed, and at most this factor above it on any one (measured: 1.2 % on one of six).
DESCENT_GAP = 1.03


def _instance(robots: int, viewpoints: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Return (start costs (R, V), costs (V, V)): drive time over 20 x 20 m plus the turn to each yaw."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 20.0, (viewpoints, 2))
    yaw = rng.uniform(-np.pi, np.pi, viewpoints)
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    heading = np.arctan2(xy[None, :, 1] - xy[:, None, 1], xy[None, :, 0] - xy[:, None, 0])
    cost = d / SPEED_MPS + np.abs((heading - yaw[:, None] + np.pi) % (2 * np.pi) - np.pi) / YAW_RATE_RADPS
    np.fill_diagonal(cost, 0.0)
    starts = rng.uniform(0.0, 20.0, (robots, 2))
    start_m = np.hypot(starts[:, None, 0] - xy[None, :, 0], starts[:, None, 1] - xy[None, :, 1])
    return start_m / SPEED_MPS, cost


def _makespan(routes: list[list[int]], sc: np.ndarray, c: np.ndarray) -> float:
    return max(route_costs(routes, sc, c))


@pytest.mark.parametrize(("robots", "viewpoints"), [(1, 9), (2, 12), (3, 40), (8, 40)])
def test_routes_cover_every_viewpoint_once_and_repeat(robots, viewpoints):
    sc, c = _instance(robots, viewpoints, 1)
    routes = search_min_makespan_routes(sc, c)
    assert len(routes) == robots
    assert sorted(v for r in routes for v in r) == list(range(viewpoints))
    assert search_min_makespan_routes(sc, c) == routes  # a fixed amount of work: the same every time


def test_small_instances_reach_the_exact_optimum():
    gaps = []
    for seed in range(30):
        sc, c = _instance(3, 6, seed)
        exact = _makespan(_exact_min_makespan(sc, c), sc, c)
        gaps.append(_makespan(search_min_makespan_routes(sc, c), sc, c) / exact)
    gaps = np.asarray(gaps)
    assert gaps.min() >= 1.0 - 1e-9  # the exact one is a lower bound: a smaller makespan is a wrong cost
    assert np.mean(gaps <= 1.0 + 1e-9) >= EXACT_SHARE, gaps
    assert gaps.max() <= EXACT_GAP, gaps


@pytest.fixture
def ortools_descent(monkeypatch):
    """OR-Tools with greedy descent to its local optimum (no time limit reached: deterministic)."""
    plain = ortools_routing._search_parameters

    def descent(time_limit_s: float):
        p = plain(60.0)
        p.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
        return p

    monkeypatch.setattr(ortools_routing, "_search_parameters", descent)
    return lambda sc, c: min_makespan_routes(sc, c, RoutingSettings(solver=RoutingSolver.ORTOOLS)).routes


def test_fleet_sized_instances_are_no_worse_than_ortools_descent(ortools_descent):
    ours, theirs = [], []
    for robots, seed in [(2, 0), (3, 0), (3, 1), (4, 2), (8, 0), (8, 1)]:
        sc, c = _instance(robots, 30 if robots == 2 else 40, seed)
        ours.append(_makespan(search_min_makespan_routes(sc, c), sc, c))
        theirs.append(_makespan(ortools_descent(sc, c), sc, c))
    ratio = np.asarray(ours) / np.asarray(theirs)
    assert sum(ours) <= sum(theirs), ratio
    assert ratio.max() <= DESCENT_GAP, ratio


def test_min_makespan_routes_uses_the_search_when_asked():
    sc, c = _instance(3, 20, 4)
    c[2, 5] = np.inf  # no path: priced as a very long arc, as for OR-Tools
    got = min_makespan_routes(sc, c, RoutingSettings(solver=RoutingSolver.SEARCH))
    clamped = np.where(np.isfinite(c), c, ortools_routing.UNREACHABLE_COST_S)
    assert got.routes == search_min_makespan_routes(sc, clamped)
    assert got.route_costs_s == pytest.approx(route_costs(got.routes, sc, clamped))
    small = min_makespan_routes(sc[:, :5], c[:5, :5], RoutingSettings(solver=RoutingSolver.SEARCH))
    assert small.routes == _exact_min_makespan(sc[:, :5], c[:5, :5])  # small ones stay exact
