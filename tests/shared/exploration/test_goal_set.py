import numpy as np
import pytest

from shared.exploration.goal_set import GoalSet


def test_tolerance_is_planar_and_inclusive():
    s = GoalSet(0.5)
    assert s.add((1.0, 1.0, 0.25))
    assert s.contains((1.3, 1.4, 5.0))  # planar distance exactly 0.5, z ignored
    assert not s.contains((1.3, 1.41, 0.25))
    assert s.contains((1.0, 1.0))


def test_add_skips_matched_goals():
    s = GoalSet(0.2)
    assert s.add((0.0, 0.0, 0.0))
    assert not s.add((0.1, 0.0, 0.0))
    assert s.add((1.0, 0.0, 0.0))
    assert len(s) == 2


def test_filter_keeps_order_and_unmatched():
    s = GoalSet.from_list([[0.0, 0.0], [5.0, 5.0]], tolerance_m=0.1)
    goals = np.array([[3.0, 0.0, 1.0], [0.05, 0.0, 1.0], [4.0, 4.0, 1.0], [5.0, 5.09, 1.0]])
    np.testing.assert_allclose(s.filter(goals), goals[[0, 2]])
    assert GoalSet(0.1).filter(goals).shape == goals.shape
    assert s.filter(np.empty((0, 3))).shape == (0, 3)


def test_round_trip_through_lists():
    s = GoalSet(0.3)
    s.add((1.0, 2.0, 3.0))
    s.add((4.0, 5.0, 6.0))
    t = GoalSet.from_list(s.to_list(), s.tolerance_m)
    assert t.to_list() == [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]
    assert len(t) == 2


def test_negative_tolerance_rejected():
    with pytest.raises(ValueError):
        GoalSet(-1.0)
