"""The tour bound's parts on hand-made floors: the spanning tree over sets, the disjoint choice, the ramp."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy.sparse.csgraph import minimum_spanning_tree

from shared.lower_bound import OCTILE_OVERESTIMATE, FloorGraph, ramp_time_s
from shared.tour_bound import (
    Candidate,
    FloorFrame,
    TourBoundSettings,
    disjoint_sets,
    longest_path_lb_m,
    spanning_tree_m,
)

CELL = 0.05


def _square(ci: int, cj: int, half: int) -> np.ndarray:
    """Return the cells of a (2 half + 1)-cell square round (ci, cj)."""
    ii, jj = np.mgrid[ci - half : ci + half + 1, cj - half : cj + half + 1]
    return np.column_stack([ii.ravel(), jj.ravel()])


def test_the_spanning_tree_is_the_euclidean_one_between_the_sets_on_an_open_floor_less_the_grid_slack():
    free = np.ones((200, 60), dtype=bool)
    graph = FloorGraph(free, CELL)
    sets = [_square(40, 30, 4), _square(120, 30, 4), _square(120, 50, 2)]
    start = np.array([[5, 30]])
    tree = spanning_tree_m(graph, sets, start)
    # Gaps between the squares' nearest cells (centre to centre): start -> A 31 cells, A -> B 72, B -> C 14.
    by_hand = (31 + 72 + 14) * CELL
    assert tree <= by_hand
    # The grid bound divides by the octile metric's worst overestimate and takes both ends' snaps off.
    assert tree >= by_hand / OCTILE_OVERESTIMATE - 3 * math.sqrt(2) * CELL - 1e-9


def test_the_spanning_tree_matches_brute_force_over_the_set_distances():
    rng = np.random.default_rng(3)
    free = np.ones((120, 120), dtype=bool)
    graph = FloorGraph(free, CELL)
    centres = rng.integers(10, 110, size=(5, 2))
    sets = [_square(int(i), int(j), 1) for i, j in centres]
    start = np.array([[60, 60]])
    tree = spanning_tree_m(graph, sets, start)
    nodes = [start] + sets
    d = np.zeros((6, 6))
    for a, b in itertools.combinations(range(6), 2):
        field = graph.distance_lb_m(nodes[a])
        d[a, b] = d[b, a] = max(float(np.min(field[nodes[b][:, 0], nodes[b][:, 1]])), 1e-12)
    assert tree == pytest.approx(float(minimum_spanning_tree(d).sum()), abs=1e-6)


def test_a_set_the_starts_cannot_reach_makes_the_tree_infinite():
    free = np.ones((60, 60), dtype=bool)
    free[30, :] = False  # a wall with no gap
    assert spanning_tree_m(FloorGraph(free, CELL), [_square(45, 30, 2)], np.array([[10, 30]])) == math.inf


class _Sets:
    """A stand-in for SeeingSets: each candidate's samples are its set's cells (cell centres)."""

    def __init__(self, free: np.ndarray) -> None:
        self.floor = FloorFrame(free, np.zeros(2), CELL)

    def cells(self, samples: np.ndarray) -> np.ndarray:
        return self.floor.cells_of(samples)


def test_the_sets_chosen_are_pairwise_disjoint_and_the_smallest_first():
    rng = np.random.default_rng(7)
    free = np.ones((100, 100), dtype=bool)
    found = []
    for k in range(40):
        ci, cj, half = *rng.integers(5, 95, size=2), int(rng.integers(1, 6))
        cells = _square(int(ci), int(cj), half)
        cells = cells[(cells >= 0).all(axis=1) & (cells < 100).all(axis=1)]
        found.append(Candidate(0.0, 0.0, k, (cells + 0.5) * CELL))
    chosen, used = disjoint_sets(_Sets(free), found, max_sets=100)
    assert len(chosen) >= 2
    for a, b in itertools.combinations(chosen, 2):
        assert not ({tuple(c) for c in a} & {tuple(c) for c in b})
    smallest = min(range(len(found)), key=lambda v: (len(found[v].samples), v))
    assert used[0] == smallest
    capped, _ = disjoint_sets(_Sets(free), found, max_sets=1)
    assert len(capped) == 1


def test_the_ramp_is_the_time_from_rest_under_the_limits():
    assert ramp_time_s(0.0, 0.4, 0.6) == 0.0
    assert ramp_time_s(0.05, 0.4, 0.6) == pytest.approx(math.sqrt(2 * 0.05 / 0.6))
    assert ramp_time_s(4.0, 0.4, 0.6) == pytest.approx(4.0 / 0.4 + 0.4 / 1.2)


def test_settings_are_checked():
    with pytest.raises(ValueError):
        TourBoundSettings(candidate_spacing_m=0.0)
    with pytest.raises(ValueError):
        TourBoundSettings(max_sets=0)


def _brute_longest_m(d: np.ndarray, robots: int) -> float:
    """Return the least longest path over every split of the sets 1..n between the robots and every order
    (each robot from node 0, the starts), under the distances d."""
    n = len(d) - 1
    best = math.inf
    for owner in itertools.product(range(robots), repeat=n):
        longest = 0.0
        for r in range(robots):
            mine = [v + 1 for v in range(n) if owner[v] == r]
            if mine:
                orders = itertools.permutations(mine)
                ways = [sum(d[a, b] for a, b in itertools.pairwise((0, *o))) for o in orders]
                longest = max(longest, min(ways))
        best = min(best, longest)
    return best


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("robots", [1, 2, 3])
def test_the_longest_path_bound_is_below_brute_force_over_splits_and_orders(seed: int, robots: int):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, 10.0, size=(6, 2))  # node 0 the starts, then five sets
    d = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    bound = longest_path_lb_m(d, robots)
    assert bound <= _brute_longest_m(d, robots) + 1e-9
    assert bound >= float(minimum_spanning_tree(d).sum()) / robots - 1e-9  # never below the joined share


def test_one_robot_in_the_middle_of_a_line_pays_for_the_way_back():
    """Sets at -3 and +3 on a line, the start at 0: the joined tree is 6, but one robot must go 3 + 6."""
    d = np.array([[0.0, 3.0, 3.0], [3.0, 0.0, 6.0], [3.0, 6.0, 0.0]])
    assert longest_path_lb_m(d, 1) == pytest.approx(9.0)
    assert longest_path_lb_m(d, 2) == pytest.approx(3.0)
