"""Algorithm 4 (nearest_goal.py): goals ordered nearest first in the plane, too-close goals last."""

from __future__ import annotations

import numpy as np

from shared.exploration.nearest_goal import TOO_CLOSE_PENALTY_M, observable_distance, order_nearest_observable


def test_orders_by_planar_distance_and_ignores_z():
    goals = np.array([[3.0, 0.0, 0.0], [0.0, 2.0, 9.0], [-2.5, 0.0, -5.0], [0.0, -1.0, 100.0]])
    got = order_nearest_observable(goals, 0.0, 0.0, 0.0)
    np.testing.assert_array_equal(got, goals[[3, 1, 2, 0]])


def test_distance_is_from_the_given_point():
    goals = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [4.0, 5.0, 0.0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 5.0, 4.0, 0.0), goals[[1, 2, 0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 4.0, 6.0, 0.0), goals[[2, 1, 0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 1.0, 4.0, 0.0), goals[[2, 0, 1]])


def test_too_close_goals_go_last_nearest_of_them_first():
    goals = np.array(
        [
            [0.5, 0.0, 0.0],  # too close (0.5)
            [3.0, 0.0, 0.0],  # 3.0
            [0.0, 0.2, 0.0],  # too close (0.2)
            [0.0, 1.5, 0.0],  # 1.5
            [0.0, 0.0, 7.0],  # too close (0.0): z does not help
        ]
    )
    got = order_nearest_observable(goals, 0.0, 0.0, 0.8)
    np.testing.assert_array_equal(got, goals[[3, 1, 4, 2, 0]])


def test_a_goal_at_exactly_the_minimum_distance_is_observable():
    goals = np.array([[2.0, 0.0, 0.0], [0.8, 0.0, 0.0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 0.0, 0.0, 0.8), goals[[1, 0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 0.0, 0.0, 0.81), goals[[0, 1]])


def test_a_far_goal_still_ranks_before_a_too_close_one():
    goals = np.array([[0.1, 0.0, 0.0], [5e5, 0.0, 0.0]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 0.0, 0.0, 0.8), goals[[1, 0]])


def test_ties_keep_input_order():
    goals = np.array([[1.0, 0.0, 1.0], [-1.0, 0.0, 2.0], [0.0, 1.0, 3.0], [0.0, -1.0, 4.0]])
    got = order_nearest_observable(goals, 0.0, 0.0, 0.0)
    np.testing.assert_array_equal(got, goals)
    reversed_in = goals[::-1]
    np.testing.assert_array_equal(order_nearest_observable(reversed_in, 0.0, 0.0, 0.0), reversed_in)


def test_ties_among_too_close_goals_keep_input_order():
    goals = np.array([[0.3, 0.0, 1.0], [2.0, 0.0, 0.0], [-0.3, 0.0, 2.0], [0.0, 0.3, 3.0]])
    got = order_nearest_observable(goals, 0.0, 0.0, 1.0)
    np.testing.assert_array_equal(got, goals[[1, 0, 2, 3]])


def test_stable_for_many_equal_keys():
    # An unstable sort (quicksort) reorders equal keys on arrays this long; the input order must hold.
    rng = np.random.default_rng(3)
    radius = rng.integers(1, 4, 300).astype(float)  # exactly 1, 2 or 3 m away, along an axis
    axis = rng.integers(0, 2, 300)
    goals = np.column_stack([radius * (axis == 0), -radius * (axis == 1), np.arange(300.0)])
    got = order_nearest_observable(goals, 0.0, 0.0, 0.0)
    expected = sorted(range(300), key=lambda i: (radius[i], i))
    np.testing.assert_array_equal(got[:, 2], expected)


def test_empty_input():
    empty = np.zeros((0, 3))
    got = order_nearest_observable(empty, 1.0, 2.0, 0.8)
    assert got.shape == (0, 3)


def test_single_goal():
    goals = np.array([[0.1, 0.1, 0.3]])
    np.testing.assert_array_equal(order_nearest_observable(goals, 0.0, 0.0, 0.8), goals)


def test_input_is_not_modified():
    goals = np.array([[3.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    before = goals.copy()
    order_nearest_observable(goals, 0.0, 0.0, 0.5)
    np.testing.assert_array_equal(goals, before)


def test_observable_distance():
    d = np.array([0.0, 0.5, 0.8, 1.2])
    got = observable_distance(d, 0.8)
    np.testing.assert_allclose(got, [TOO_CLOSE_PENALTY_M, 0.5 + TOO_CLOSE_PENALTY_M, 0.8, 1.2])
    np.testing.assert_array_equal(observable_distance(d, 0.0), d)
    assert TOO_CLOSE_PENALTY_M >= 1e5  # larger than any distance in an exploration area
