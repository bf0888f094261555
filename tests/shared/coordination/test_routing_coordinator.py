"""The ``routing`` coordinator: min-makespan assignment against brute force, hysteresis, re-solve on a
robot joining or dropping, yaws, and the widened interface leaving the other coordinators alone."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from shared.coordination.coordinator import Assignment, CoordinationContext, GoalSource, make_coordinator
from shared.coordination.routing_coordinator import RoutingCoordinator, RoutingCoordinatorSettings
from shared.planning.path_costs import GridTravelTimes
from shared.routing import ortools_routing

SPEED_MPS = 0.5


def euclid_times(from_xy, from_yaw, to_xy, to_yaw):
    """Straight-line travel times without turns (a stand-in for the server's grid)."""
    d = to_xy[None, :, :2] - from_xy[:, None, :2]
    return np.hypot(d[..., 0], d[..., 1]) / SPEED_MPS


def brute_force_makespan(robots_xy: np.ndarray, goals_xy: np.ndarray) -> float:
    """Return the least makespan over every split of the goals and every visiting order."""
    start = euclid_times(robots_xy, None, goals_xy, None)
    cost = euclid_times(goals_xy, None, goals_xy, None)
    best = math.inf
    for owner in itertools.product(range(len(robots_xy)), repeat=len(goals_xy)):
        worst = 0.0
        for r in range(len(robots_xy)):
            mine = [v for v, o in enumerate(owner) if o == r]
            if not mine:
                continue
            worst = max(
                worst,
                min(
                    start[r, p[0]] + sum(cost[a, b] for a, b in itertools.pairwise(p))
                    for p in itertools.permutations(mine)
                ),
            )
            if worst >= best:
                break
        best = min(best, worst)
    return best


@pytest.mark.parametrize("seed", range(3))
def test_makespan_matches_brute_force_for_3_robots_and_6_viewpoints(seed, monkeypatch):
    # The shared solver's guided local search misses the optimum on some such instances (measured in
    # docs/results/routing/FINDINGS.md); this checks what the coordinator adds (nodes, costs, first stops)
    # with the solver's exhaustive path opened to this size.
    monkeypatch.setattr(ortools_routing, "EXACT_VRP_MAX_ASSIGNMENTS", 3**6 * math.factorial(6))
    rng = np.random.default_rng(seed)
    robots_xy = rng.uniform(-4, 4, (3, 2))
    goals = np.column_stack([rng.uniform(-4, 4, (6, 2)), np.full(6, 0.3)])
    coord = RoutingCoordinator()
    robots = {f"r{i}": tuple(p) for i, p in enumerate(robots_xy)}
    out = coord.plan(goals, robots, CoordinationContext(travel_times=euclid_times))
    assert coord.last_routes is not None
    assert sorted(v for route in coord.last_routes.routes for v in route) == list(range(6))
    assert coord.last_routes.makespan_s == pytest.approx(
        brute_force_makespan(robots_xy, goals[:, :2]), rel=1e-6
    )
    for r, name in enumerate(sorted(robots)):  # each robot's goal is the first stop of its route
        route = coord.last_routes.routes[r]
        want = None if not route else goals[coord.last_nodes[route[0]]]
        assert (out.goals[name] is None) == (want is None)
        if want is not None:
            np.testing.assert_array_equal(out.goals[name], want)


def test_two_equal_goals_do_not_flap():
    goals = np.array([[2.0, 0.0, 0.3], [-2.0, 0.0, 0.3]])
    ctx = CoordinationContext(travel_times=euclid_times)
    coord = RoutingCoordinator()
    picks = []
    for step in range(12):  # the robot wobbles about the middle: either goal is the nearer in turn
        ctx.now_s = float(step)
        wobble = 0.05 if step % 2 else -0.05
        picks.append(tuple(coord.plan(goals, {"r1": (wobble, 0.0)}, ctx).goals["r1"]))
    assert len(set(picks)) == 1
    # Without hysteresis the same wobble flips the goal: the test can fail.
    loose = RoutingCoordinator(RoutingCoordinatorSettings(keep_fraction=0.0, keep_s=0.0))
    flips = set()
    for step in range(12):
        ctx.now_s = float(step)
        wobble = 0.05 if step % 2 else -0.05
        flips.add(tuple(loose.plan(goals, {"r1": (wobble, 0.0)}, ctx).goals["r1"]))
    assert len(flips) == 2


def test_a_robot_joining_or_dropping_triggers_a_solve_at_once():
    goals = np.array([[3.0, 0.0, 0.3], [-3.0, 0.0, 0.3], [0.0, 3.0, 0.3]])
    coord = RoutingCoordinator(RoutingCoordinatorSettings(solve_period_s=10.0))
    ctx = CoordinationContext(travel_times=euclid_times, now_s=0.0)
    coord.plan(goals, {"r1": (0.0, 0.0)}, ctx)
    assert coord.solves == 1
    ctx.now_s = 0.5
    coord.plan(goals, {"r1": (0.1, 0.0)}, ctx)
    assert coord.solves == 1  # not due yet: the goal is kept
    ctx.now_s = 0.6
    out = coord.plan(goals, {"r1": (0.1, 0.0), "r2": (-2.5, 0.0)}, ctx)
    assert coord.solves == 2
    assert out.goals["r2"] is not None
    ctx.now_s = 0.7
    out = coord.plan(goals, {"r2": (-2.5, 0.0)}, ctx)
    assert coord.solves == 3
    assert set(out.goals) == {"r2"}


def test_a_goal_that_vanished_triggers_a_solve():
    goals = np.array([[3.0, 0.0, 0.3], [-3.0, 0.0, 0.3]])
    coord = RoutingCoordinator(RoutingCoordinatorSettings(solve_period_s=10.0))
    ctx = CoordinationContext(travel_times=euclid_times, now_s=0.0)
    first = coord.plan(goals, {"r1": (1.0, 0.0)}, ctx).goals["r1"]
    np.testing.assert_array_equal(first, goals[0])
    ctx.now_s = 1.0
    out = coord.plan(goals[1:], {"r1": (2.9, 0.0)}, ctx)  # goal 0 was seen
    assert coord.solves == 2
    np.testing.assert_array_equal(out.goals["r1"], goals[1])


def test_one_viewpoint_per_cluster_with_its_yaw():
    goals = np.array([[2.0, 0.0, 0.3], [2.2, 0.3, 0.3], [-2.0, 0.0, 0.3]])
    ctx = CoordinationContext(
        travel_times=euclid_times,
        goal_yaw_rad=np.array([0.1, 0.2, 0.3]),
        goal_gain=np.array([10, 50, 5]),
        goal_cluster=np.array([0, 0, 1]),
        robot_yaw_rad={"r1": 0.0, "r2": math.pi},
    )
    coord = RoutingCoordinator()
    out = coord.plan(goals, {"r1": (1.0, 0.0), "r2": (-1.0, 0.0)}, ctx)
    assert sorted(coord.last_nodes.tolist()) == [1, 2]  # cluster 0 is represented by its best viewpoint
    np.testing.assert_array_equal(out.goals["r1"], goals[1])
    np.testing.assert_array_equal(out.goals["r2"], goals[2])
    assert out.yaw_rad == {"r1": 0.2, "r2": 0.3}


def test_grid_costs_route_around_a_wall():
    # A wall just ahead of the robot, open only at its far end: the goal behind it is near in a straight
    # line but far by path, so the route visits the other goal first.
    res = 0.1
    free = np.ones((80, 40), dtype=bool)
    free[45, 0:35] = False
    times = GridTravelTimes(free, res, (0.0, 0.0), SPEED_MPS, 1.0)
    goals = np.array([[5.0, 0.5, 0.3], [1.0, 0.5, 0.3]])
    robots = {"r1": (4.0, 0.5)}
    straight = RoutingCoordinator().assign(goals, robots)
    routed = RoutingCoordinator().plan(goals, robots, CoordinationContext(travel_times=times))
    np.testing.assert_array_equal(straight["r1"], goals[0])
    np.testing.assert_array_equal(routed.goals["r1"], goals[1])


def test_routing_solve_for_8_robots_is_fast():
    import time

    rng = np.random.default_rng(5)
    goals = np.column_stack([rng.uniform(-9, 9, (30, 2)), np.full(30, 0.3)])
    robots = {f"r{i}": tuple(p) for i, p in enumerate(rng.uniform(-9, 9, (8, 2)))}
    coord = RoutingCoordinator()
    coord.plan(goals, robots, CoordinationContext(travel_times=euclid_times))
    t0 = time.perf_counter()
    coord.plan(
        goals,
        {n: (x + 0.3, y) for n, (x, y) in robots.items()},
        CoordinationContext(travel_times=euclid_times, now_s=1.0),
    )
    assert coord.solves == 2
    assert time.perf_counter() - t0 < 0.5  # budget 0.05 s; generous for a loaded CI machine


def test_other_coordinators_keep_their_interface():
    goals = np.array([[2.0, 0.0, 0.3], [-2.0, 0.0, 0.3]])
    robots = {"r1": (1.0, 0.0), "r2": (-1.0, 0.0)}
    for name in ("voronoi", "burgard"):
        c = make_coordinator(name)
        assert c.goal_source is GoalSource.CLUSTERS and not c.uses_context
        planned = c.plan(goals, robots, CoordinationContext())
        assert isinstance(planned, Assignment) and planned.yaw_rad == {}
        fresh = make_coordinator(name).assign(goals, robots)
        assert {n: tuple(g) for n, g in planned.goals.items()} == {n: tuple(g) for n, g in fresh.items()}
    assert make_coordinator("routing").goal_source is GoalSource.VIEWPOINTS
