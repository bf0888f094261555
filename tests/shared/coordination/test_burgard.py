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
