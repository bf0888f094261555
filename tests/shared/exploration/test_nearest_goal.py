import numpy as np

from shared.exploration.nearest_goal import nearest_goal


def test_nearest_planar():
    goals = np.array([[3.0, 0.0, 0.0], [0.0, 2.0, 9.0], [-2.5, 0.0, 0.0]])
    assert nearest_goal(goals, 0.0, 0.0) == 1  # z does not count
    assert nearest_goal(goals, 2.0, 0.0) == 0


def test_ties_go_to_lowest_index():
    goals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    assert nearest_goal(goals, 0.0, 0.0) == 0


def test_empty():
    assert nearest_goal(np.empty((0, 3)), 0.0, 0.0) is None
