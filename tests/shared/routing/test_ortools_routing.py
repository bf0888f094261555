"""The routing solvers against exhaustive search on small instances."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from shared.routing.ortools_routing import (
    RoutingSettings,
    min_makespan_routes,
    open_path_cost,
    open_tsp_order,
    route_costs,
)

# OR-Tools is given this budget (s) in tests, so that guided local search can finish small instances.
TEST_LIMIT_S = 0.5
SOLVER = RoutingSettings(time_limit_s=TEST_LIMIT_S, exact_small=False)


def _asymmetric(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    c = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    return c + rng.uniform(0, 2, size=(n, n)) * (1 - np.eye(n))  # turn time differs by direction


def _best_open_path(c: np.ndarray, start: int) -> float:
    rest = [i for i in range(len(c)) if i != start]
    return min(open_path_cost([start, *p], c) for p in itertools.permutations(rest))


@pytest.mark.parametrize("seed", range(4))
def test_open_tsp_matches_exhaustive_search(seed: int) -> None:
    c = _asymmetric(8, seed)
    order = open_tsp_order(c, start=2, settings=SOLVER)
    assert order[0] == 2 and sorted(order) == list(range(8))
    assert open_path_cost(order, c) == pytest.approx(_best_open_path(c, 2), rel=1e-6)


def test_open_tsp_exact_path_for_small_instances() -> None:
    c = _asymmetric(6, 9)
    order = open_tsp_order(c, start=0)
    assert open_path_cost(order, c) == pytest.approx(_best_open_path(c, 0))


def test_open_tsp_uses_the_asymmetry() -> None:
    # 0 -> 1 -> 2 is cheap one way only; the reverse order costs far more.
    c = np.array([[0, 1, 9], [9, 0, 1], [1, 9, 0]], dtype=float)
    assert open_tsp_order(c, 0, SOLVER) == [0, 1, 2]
    assert open_tsp_order(c, 2, SOLVER) == [2, 0, 1]


def _brute_makespan(sc: np.ndarray, c: np.ndarray) -> float:
    n_r, n_v = sc.shape
    best = np.inf
    for assign in itertools.product(range(n_r), repeat=n_v):
        worst = 0.0
        for r in range(n_r):
            mine = [v for v in range(n_v) if assign[v] == r]
            if mine:
                worst = max(
                    worst,
                    min(sc[r, p[0]] + open_path_cost(list(p), c) for p in itertools.permutations(mine)),
                )
        best = min(best, worst)
    return float(best)


@pytest.mark.parametrize("seed", range(3))
def test_makespan_search_path_gives_valid_routes_no_worse_than_one_robot(seed: int) -> None:
    # Beyond the exact range OR-Tools' search is a heuristic under a time limit: it must return a valid
    # split whose makespan is no worse than one robot doing everything (the split it starts from can be).
    full = _asymmetric(14, seed + 50)
    sc, c = full[:3, 3:], full[3:, 3:]
    routes = min_makespan_routes(sc, c, SOLVER)
    assert sorted(v for r in routes.routes for v in r) == list(range(11))
    assert routes.route_costs_s == pytest.approx(route_costs(routes.routes, sc, c))
    alone = min(min_makespan_routes(sc[[r]], c, SOLVER).makespan_s for r in range(3))
    assert routes.makespan_s <= alone + 1e-6


@pytest.mark.parametrize("seed", range(4))
def test_makespan_exact_path_matches_brute_force_three_robots_six_viewpoints(seed: int) -> None:
    full = _asymmetric(9, seed + 70)
    sc, c = full[:3, 3:], full[3:, 3:]
    routes = min_makespan_routes(sc, c)  # 6 viewpoints: the exact subset DP, as the coordinator gets it
    assert sorted(v for r in routes.routes for v in r) == list(range(6))
    assert routes.route_costs_s == pytest.approx(route_costs(routes.routes, sc, c))
    assert routes.makespan_s == pytest.approx(_brute_makespan(sc, c))


def test_makespan_exact_path_for_two_robots() -> None:
    full = _asymmetric(6, 3)
    sc, c = full[:2, 2:], full[2:, 2:]
    assert min_makespan_routes(sc, c).makespan_s == pytest.approx(_brute_makespan(sc, c))


def test_makespan_splits_work_instead_of_sending_the_nearest_robot_everywhere() -> None:
    # Two clusters of viewpoints at either end of a corridor; one robot starts at the left end, one midway.
    # The nearer robot to everything is the left one, yet sending it alone doubles the makespan.
    xs = np.array([0.0, 1.0, 20.0, 21.0])
    c = np.abs(xs[:, None] - xs[None, :])
    sc = np.abs(np.array([[0.0], [9.0]]) - xs[None, :])
    routes = min_makespan_routes(sc, c, SOLVER)
    owners = {v: r for r, route in enumerate(routes.routes) for v in route}
    assert owners[0] == owners[1] != owners[2] == owners[3]


def test_bad_input_is_refused() -> None:
    with pytest.raises(ValueError, match="square"):
        open_tsp_order(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="non-negative"):
        open_tsp_order(-np.ones((3, 3)))
    with pytest.raises(ValueError, match="start"):
        open_tsp_order(np.zeros((3, 3)), start=5)
    with pytest.raises(ValueError, match="time_limit_s"):
        RoutingSettings(time_limit_s=float("nan"))
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        min_makespan_routes(np.zeros((1, 2)), np.zeros((3, 3)))


def test_unreachable_arcs_are_avoided() -> None:
    c = np.array([[0, 1, np.inf], [np.inf, 0, 1], [1, np.inf, 0]])
    assert open_tsp_order(c, 0, SOLVER) == [0, 1, 2]


def test_empty_instances() -> None:
    assert open_tsp_order(np.zeros((1, 1))) == [0]
    assert min_makespan_routes(np.zeros((2, 0)), np.zeros((0, 0))).routes == [[], []]
