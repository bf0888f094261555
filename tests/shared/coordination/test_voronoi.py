import numpy as np

from shared.coordination.voronoi import assign_goals_to_robots, select_goal_per_robot, voronoi_goals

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


def test_select_nearest_in_cell_and_none_for_empty_cell():
    chosen = select_goal_per_robot(GOALS, ROBOTS, assign_goals_to_robots(GOALS, ROBOTS))
    assert chosen == {"a": 0, "b": 1, "c": None}


def test_select_tie_goes_to_lowest_index():
    goals = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    robots = {"r": (0.0, 0.0)}
    assert select_goal_per_robot(goals, robots, {"r": np.array([0, 1])}) == {"r": 0}
    assert select_goal_per_robot(goals, robots, {}) == {"r": None}


def test_voronoi_goals_composes_both_stages():
    out = voronoi_goals(GOALS, ROBOTS)
    np.testing.assert_allclose(out["a"], GOALS[0])
    np.testing.assert_allclose(out["b"], GOALS[1])
    assert out["c"] is None


def test_no_goals_and_no_robots():
    assert voronoi_goals(np.empty((0, 3)), {"a": (0.0, 0.0)}) == {"a": None}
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
