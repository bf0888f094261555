import numpy as np

from shared.coordination.voronoi import assign_goals_to_robots, nearest_goal_in_cell

GOALS = np.array(
    [
        [0.5, 0.0, 0.3],  # 0: near a
        [4.0, 0.0, 0.3],  # 1: near b
        [5.0, 1.0, 0.3],  # 2: near b
        [2.0, 0.0, 0.3],  # 3: tie between a (0,0) and b (4,0)
        [-3.0, 0.0, 0.3],  # 4: near a
    ]
)
ROBOTS = {"b": (4.0, 0.0), "a": (0.0, 0.0), "c": (100.0, 100.0)}


def test_assign_each_goal_to_its_nearest_robot_ties_to_first_name():
    cells = assign_goals_to_robots(GOALS, ROBOTS)
    assert sorted(cells) == ["a", "b", "c"]
    assert cells["a"].tolist() == [0, 3, 4]
    assert cells["b"].tolist() == [1, 2]
    assert cells["c"].tolist() == []


def _select(goals, robots, min_goal_distance_m=0.0):
    """Run Algorithm 2 then 3: each robot's chosen goal index, None for an empty cell."""
    cells = assign_goals_to_robots(goals, robots)
    return {n: nearest_goal_in_cell(goals, cells[n], robots[n], min_goal_distance_m) for n in sorted(robots)}


def test_select_nearest_in_cell_and_none_for_empty_cell():
    assert _select(GOALS, ROBOTS) == {"a": 0, "b": 1, "c": None}


def test_select_tie_goes_to_lowest_index():
    goals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    assert nearest_goal_in_cell(goals, np.array([0, 1]), (0.0, 0.0), 0.0) == 0
    assert nearest_goal_in_cell(goals, np.array([], dtype=int), (0.0, 0.0), 0.0) is None


def test_too_close_goals_rank_last_in_a_cell():
    goals = np.array([[0.3, 0.0, 0.0], [2.0, 0.0, 0.0], [-0.2, 0.0, 0.0]])
    cell = np.array([0, 1, 2])
    assert nearest_goal_in_cell(goals, cell, (0.0, 0.0), 0.8) == 1
    assert nearest_goal_in_cell(goals, np.array([0, 2]), (0.0, 0.0), 0.8) == 2  # only too-close: nearest


def test_no_goals_and_no_robots():
    assert _select(np.empty((0, 3)), {"a": (0.0, 0.0)}) == {"a": None}
    assert assign_goals_to_robots(GOALS, {}) == {}


def test_matches_thesis_loops_on_random_sets():
    rng = np.random.default_rng(3)
    goals = rng.uniform(-10, 10, size=(60, 3))
    robots = {f"r{i}": tuple(rng.uniform(-10, 10, size=2)) for i in range(4)}
    cells = assign_goals_to_robots(goals, robots)
    for k, g in enumerate(goals):
        d = {n: np.hypot(g[0] - p[0], g[1] - p[1]) for n, p in robots.items()}
        assert k in cells[min(d, key=d.get)]
    assert sum(len(v) for v in cells.values()) == len(goals)
