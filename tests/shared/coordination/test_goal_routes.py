"""GoalRoutes: a goal's way is planned once, kept while the goal stays put, planned again when it moves."""

from __future__ import annotations

import numpy as np

from shared.coordination.goal_routes import SAME_GOAL_M, GoalRoutes


class _Planning:
    """Stands in for MergedMapPlanning.route: a straight way, or none; counts its calls."""

    def __init__(self, points: int = 2, reachable: bool = True, narrow: bool = False) -> None:
        self.calls, self.points, self.reachable = 0, points, reachable
        self.narrow = narrow  # the grid's margin, as MergedMapPlanning.narrow

    def route(self, start_xy, goal_xy):
        self.calls += 1
        if not self.reachable:
            return None
        return np.linspace(start_xy, goal_xy, self.points)


def test_a_way_is_kept_while_the_goal_moves_less_than_the_same_goal_distance():
    routes, planning = GoalRoutes(), _Planning()
    first = routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning)
    assert np.allclose(first[-1], (3.0, 0.0))
    again = routes.route("r1", (1.0, 0.0), np.array([3.0 + 0.9 * SAME_GOAL_M, 0.0, 0.2]), planning)
    assert again is first and planning.calls == 1
    moved = routes.route("r1", (1.0, 0.0), np.array([3.0, 2.0, 0.2]), planning)
    assert planning.calls == 2 and np.allclose(moved[0], (1.0, 0.0))


def test_robots_keep_their_own_ways_and_a_forgotten_one_is_planned_again():
    routes, planning = GoalRoutes(), _Planning()
    routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning)
    routes.route("r2", (0.0, 1.0), np.array([3.0, 0.0, 0.2]), planning)
    assert planning.calls == 2
    routes.forget("r1")
    routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning)
    assert planning.calls == 3 and routes.planned == 3


def test_no_way_and_a_way_too_long_for_the_wire_are_not_sent_nor_planned_again():
    planning = _Planning(reachable=False)
    routes = GoalRoutes()
    assert routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning) is None
    assert routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning) is None and planning.calls == 1
    long = GoalRoutes(max_points=5)
    assert long.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), _Planning(points=6)) is None
    assert long.route("r2", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), _Planning(points=5)) is not None


def test_a_way_planned_at_the_narrow_margin_stays_marked_narrow_while_kept():
    routes, planning = GoalRoutes(), _Planning(narrow=True)
    routes.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), planning)
    planning.narrow = False  # a later cycle at the full margin: the kept way was still planned narrow
    routes.route("r1", (0.5, 0.0), np.array([3.0, 0.0, 0.2]), planning)
    assert routes.narrow("r1") and not routes.narrow("r2") and planning.calls == 1
    routes.route("r1", (0.5, 0.0), np.array([3.0, 2.0, 0.2]), planning)  # a new goal, planned at the full one
    assert not routes.narrow("r1")
    unreachable = GoalRoutes()
    unreachable.route("r1", (0.0, 0.0), np.array([3.0, 0.0, 0.2]), _Planning(reachable=False, narrow=True))
    assert not unreachable.narrow("r1")  # no way: nothing marked
