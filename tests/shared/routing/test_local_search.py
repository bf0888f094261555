"""The compiled open-path descent: valid orders, the exhaustive optimum on small instances, the same on
every solve, and within a percent of OR-Tools' guided local search."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from shared.routing.local_search import local_search_open_tsp_order
from shared.routing.ortools_routing import RoutingSettings, open_path_cost, open_tsp_order

# Its tours may cost this factor more than OR-Tools' guided local search's, summed over many instances
# (0.15 % more on the test's; from the nearest-neighbour start alone it was 2.1 %).
GLS_GAP = 1.01


def _asymmetric(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    c = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    return c + rng.uniform(0, 2, size=(n, n)) * (1 - np.eye(n))  # turn time differs by direction


def _best_open_path(c: np.ndarray, start: int) -> float:
    rest = [i for i in range(len(c)) if i != start]
    return min(open_path_cost([start, *p], c) for p in itertools.permutations(rest))


@pytest.mark.parametrize("seed", range(12))
def test_the_exhaustive_optimum_on_nine_nodes(seed: int) -> None:
    """Nine nodes: a valid order from the start, as cheap as the best of all 8! orders (from the
    nearest-neighbour start alone, seed 8 came out 2.8 % dearer)."""
    c = _asymmetric(9, seed)
    order = local_search_open_tsp_order(c, start=3)
    assert order[0] == 3 and sorted(order) == list(range(9))
    assert open_path_cost(order, c) == pytest.approx(_best_open_path(c, 3), rel=1e-12)


def test_the_same_order_on_every_solve() -> None:
    c = _asymmetric(24, 5)
    first = local_search_open_tsp_order(c, start=0)
    assert all(local_search_open_tsp_order(c, start=0) == first for _ in range(3))


def test_the_sweep_along_a_corridor() -> None:
    """Stops along a line, the start in the middle: to the nearer end first, then back past the start;
    the order the stops are listed in does not matter."""
    xs = np.array([0.0, 1.0, 2.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 3.5])
    perm = np.concatenate([[10], np.random.default_rng(1).permutation(10)])
    c = np.abs(xs[perm][:, None] - xs[perm][None, :])
    order = local_search_open_tsp_order(c, start=0)
    assert xs[perm][order].tolist() == [3.5, 2.0, 1.0, 0.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0]


def test_it_uses_the_asymmetry() -> None:
    c = np.array([[0, 1, 9], [9, 0, 1], [1, 9, 0]], dtype=float)
    assert local_search_open_tsp_order(c, 0) == [0, 1, 2]
    assert local_search_open_tsp_order(c, 2) == [2, 0, 1]


def test_close_to_or_tools_guided_search_on_twenty_instances() -> None:
    """Summed over 20 instances of 9-25 nodes, its tours cost at most GLS_GAP more than OR-Tools' guided
    local search given 0.2 s a solve, at about a millisecond a solve."""
    rng = np.random.default_rng(3)
    ours = theirs = 0.0
    gls = RoutingSettings(time_limit_s=0.2, exact_small=False)
    for k in range(20):
        c = _asymmetric(int(rng.integers(9, 26)), 100 + k)
        ours += open_path_cost(local_search_open_tsp_order(c, 0), c)
        theirs += open_path_cost(open_tsp_order(c, 0, gls), c)
    assert ours <= GLS_GAP * theirs


def test_unreachable_arcs_are_avoided_and_bad_input_refused() -> None:
    c = np.array([[0, 1, np.inf, 5], [1, 0, 1, np.inf], [np.inf, 1, 0, 1], [5, np.inf, 1, 0]], dtype=float)
    order = local_search_open_tsp_order(c, 0)
    assert np.isfinite(open_path_cost(order, c))
    assert local_search_open_tsp_order(np.zeros((1, 1)), 0) == [0]
    with pytest.raises(ValueError):
        local_search_open_tsp_order(np.zeros((2, 3)), 0)
    with pytest.raises(ValueError):
        local_search_open_tsp_order(-np.ones((3, 3)), 0)
    with pytest.raises(ValueError):
        local_search_open_tsp_order(np.zeros((3, 3)), 5)
