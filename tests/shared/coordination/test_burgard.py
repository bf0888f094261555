"""Burgard et al.'s coordinated assignment: the visibility discount and the greedy choice."""

from __future__ import annotations

import numpy as np
import pytest

from shared.coordination.burgard_coordinator import greedy_assignment, visibility_discount
from shared.coordination.coordinator import make_coordinator


def test_discount_is_one_minus_distance_over_range_within_range() -> None:
    """P(d) = 1 − d/range for d < range, else 0; the target itself loses all its utility."""
    t = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, 3.0], [4.0, 0.0]])
    assert visibility_discount(t, 0, 3.0) == pytest.approx([1.0, 0.5, 0.0, 0.0])


def test_discount_sends_the_second_robot_elsewhere() -> None:
    """Two robots near a pair of close targets: without the discount both go there; with it one goes to
    the far target."""
    targets = np.array([[2.0, 0.0], [2.1, 0.0], [-3.0, 0.0]])
    robots = np.array([[0.0, 0.0], [0.0, 0.5]])
    assert sorted(greedy_assignment(targets, robots, 1.0, 1e-6)) == [0, 1]
    assert sorted(greedy_assignment(targets, robots, 1.0, 3.0)) == [0, 2]


def test_the_cheapest_pair_is_assigned_first() -> None:
    """The first pick is the robot-target pair with the lowest travel cost."""
    targets = np.array([[1.0, 0.0], [5.0, 0.0]])
    robots = np.array([[4.5, 0.0], [0.0, 0.0]])
    assert greedy_assignment(targets, robots, 1.0, 3.0) == [1, 0]


def test_coordinator_contract() -> None:
    """Registered as "burgard": one goal per robot, None for all when there is no target; goals under a
    robot rank last."""
    c = make_coordinator("burgard")
    robots = {"r1": (0.0, 0.0), "r2": (4.0, 0.0)}
    assert c.assign(np.zeros((0, 3)), robots) == {"r1": None, "r2": None}
    goals = np.array([[0.3, 0.0, 0.25], [2.0, 0.0, 0.25], [6.0, 0.0, 0.25]])
    out = c.assign(goals, robots)
    assert set(out) == {"r1", "r2"}
    assert out["r1"].tolist() == [2.0, 0.0, 0.25]


def _walk_toward(c, goals: np.ndarray, start: tuple[float, float], other: tuple[float, float]) -> list:
    """Step robot r1 from ``start`` toward its first target in 0.1 m steps (r2 stays at ``other``); return
    r1's target at every step."""
    xy = np.array(start, dtype=float)
    first = c.assign(goals, {"r1": tuple(xy), "r2": other})["r1"]
    seen = []
    for _ in range(40):
        step = first[:2] - xy
        if np.hypot(*step) < 0.1:
            break
        xy = xy + 0.1 * step / np.hypot(*step)
        seen.append(c.assign(goals, {"r1": (float(xy[0]), float(xy[1])), "r2": other})["r1"].tolist())
    return seen


def test_a_robot_keeps_its_target_as_it_drives_there() -> None:
    """Table I gives a target only to a robot without one. Without goal keeping, r1's pick flips as it nears
    its target: inside ``min_goal_distance_m`` that target ranks last and the robot never arrives."""
    goals = np.array([[2.0, 0.0, 0.1], [-3.0, 0.0, 0.1], [8.0, 0.0, 0.1]])
    kept = _walk_toward(make_coordinator("burgard"), goals, (0.0, 0.0), (9.0, 0.0))
    assert kept and all(g == [2.0, 0.0, 0.1] for g in kept)
    flips = _walk_toward(make_coordinator("burgard", {"keep_goals": "false"}), goals, (0.0, 0.0), (9.0, 0.0))
    assert any(g != [2.0, 0.0, 0.1] for g in flips)


def test_a_kept_target_is_discounted_before_the_others_choose() -> None:
    """r1 keeps a target beside r2: r2 is then sent away from it (its neighbour lost utility), though it
    lies nearest to r2."""
    targets = np.array([[2.0, 0.0], [2.2, 0.0], [-3.0, 0.0]])
    robots = np.array([[-2.5, 0.0], [1.5, 0.0]])
    assert greedy_assignment(targets, robots, 1.0, 3.0) == [2, 0]
    assert greedy_assignment(targets, robots, 1.0, 3.0, kept={0: 0}) == [0, 2]


def test_a_target_that_left_the_candidates_is_not_kept() -> None:
    """Once a robot's target is gone (reached and reported, or explored), it gets a new one."""
    c = make_coordinator("burgard")
    robots = {"r1": (0.0, 0.0), "r2": (9.0, 0.0)}
    goals = np.array([[2.0, 0.0, 0.1], [-2.0, 0.0, 0.1], [8.0, 0.0, 0.1]])
    assert c.assign(goals, robots)["r1"].tolist() == [2.0, 0.0, 0.1]
    assert c.assign(goals[1:], robots)["r1"].tolist() == [-2.0, 0.0, 0.1]
    assert c.assign(np.zeros((0, 3)), robots) == {"r1": None, "r2": None}
    assert c.current == {}
