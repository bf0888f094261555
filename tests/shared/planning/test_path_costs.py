"""Grid path costs: distances against a brute-force relaxation and A*, travel times with turns."""

import math

import numpy as np
import pytest

from shared.planning.astar import astar, path_cost
from shared.planning.path_costs import (
    MAX_KEPT_SEARCHES,
    GridTravelTimes,
    PathCostSettings,
    grid_distances_m,
    travel_time_matrix,
)

RES_M = 0.1
SPEED_MPS = 0.5
YAW_RATE_RADPS = 1.0


def brute_force_distances(free: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """Return cell distances by relaxing every allowed 8-connected step until nothing changes."""
    nx, ny = free.shape
    d = np.full((nx, ny), np.inf)
    if not free[source]:
        return d
    d[source] = 0.0
    changed = True
    while changed:
        changed = False
        for x in range(nx):
            for y in range(ny):
                if not free[x, y]:
                    continue
                for dx in (-1, 0, 1):
                    for dy in (-1, 0, 1):
                        a, b = x + dx, y + dy
                        if (dx, dy) == (0, 0) or not (0 <= a < nx and 0 <= b < ny) or not free[a, b]:
                            continue
                        if dx and dy and not (free[a, y] and free[x, b]):
                            continue
                        cand = d[a, b] + math.hypot(dx, dy)
                        if cand < d[x, y] - 1e-12:
                            d[x, y] = cand
                            changed = True
    return d


@pytest.mark.parametrize("seed", range(6))
def test_distances_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((9, 7)) > 0.3
    sources = rng.integers(0, [9, 7], size=(4, 2))
    got = grid_distances_m(free, sources, RES_M)
    for s, (i, j) in enumerate(sources):
        want = brute_force_distances(free, (int(i), int(j))) * RES_M
        assert np.array_equal(np.isinf(got[s]), np.isinf(want))
        np.testing.assert_allclose(got[s][np.isfinite(want)], want[np.isfinite(want)], atol=1e-9)


def test_distances_match_astar_on_a_larger_grid():
    rng = np.random.default_rng(7)
    free = rng.random((60, 50)) > 0.25
    free[20:40, 10] = False
    cells = np.argwhere(free)
    sources = cells[rng.choice(len(cells), 3, replace=False)]
    fields = grid_distances_m(free, sources, RES_M)
    for s, src in enumerate(sources):
        for goal in cells[rng.choice(len(cells), 15, replace=False)]:
            path = astar(~free, tuple(src), tuple(goal))
            want = math.inf if path is None else path_cost(path) * RES_M
            assert fields[s, goal[0], goal[1]] == pytest.approx(want, abs=1e-9)


def test_blocked_or_outside_source_gives_inf():
    free = np.ones((5, 5), dtype=bool)
    free[2, 2] = False
    got = grid_distances_m(free, np.array([[2, 2], [-1, 0], [0, 9]]), RES_M)
    assert np.isinf(got).all()


def corridor(nx: int = 40, ny: int = 5) -> np.ndarray:
    """Return a free corridor along x, one blocked cell thick at the sides."""
    free = np.zeros((nx, ny), dtype=bool)
    free[1:-1, 1:-1] = True
    return free


def cell_xy(i: int, j: int) -> tuple[float, float]:
    """Return the centre of cell (i, j) with the origin at (0, 0)."""
    return ((i + 0.5) * RES_M, (j + 0.5) * RES_M)


def times(free, from_xy, from_yaw, to_xy, to_yaw):
    """Return the travel-time matrix with this file's limits."""
    return travel_time_matrix(
        free,
        RES_M,
        (0.0, 0.0),
        np.array(from_xy),
        from_yaw,
        np.array(to_xy),
        to_yaw,
        SPEED_MPS,
        YAW_RATE_RADPS,
    )


def test_straight_drive_with_turns():
    free = corridor()
    start, goal = [cell_xy(2, 2)], [cell_xy(32, 2)]
    drive_s = 30 * RES_M / SPEED_MPS
    assert times(free, start, None, goal, None)[0, 0] == pytest.approx(drive_s)
    assert times(free, start, np.array([0.0]), goal, None)[0, 0] == pytest.approx(drive_s)
    facing_back = times(free, start, np.array([math.pi]), goal, None)[0, 0]
    assert facing_back == pytest.approx(drive_s + math.pi / YAW_RATE_RADPS)
    look_up = times(free, start, np.array([0.0]), goal, np.array([math.pi / 2]))[0, 0]
    assert look_up == pytest.approx(drive_s + (math.pi / 2) / YAW_RATE_RADPS)


def test_same_cell_costs_the_turn_only():
    free = corridor()
    t = times(free, [cell_xy(5, 2)], np.array([0.0]), [cell_xy(5, 2)], np.array([-math.pi / 2]))
    assert t[0, 0] == pytest.approx((math.pi / 2) / YAW_RATE_RADPS)


def test_unreachable_is_inf_and_blocked_start_snaps():
    free = corridor()
    free[20, :] = False  # a wall across the corridor
    t = times(free, [cell_xy(2, 2)], None, [cell_xy(30, 2), cell_xy(10, 2)], None)
    assert math.isinf(t[0, 0])
    assert t[0, 1] == pytest.approx(8 * RES_M / SPEED_MPS)
    snapped = times(free, [cell_xy(2, 0)], None, [cell_xy(10, 2)], None)  # in the side wall: 1 cell snap
    assert snapped[0, 0] == pytest.approx((1 + 7 + math.sqrt(2)) * RES_M / SPEED_MPS)
    far = travel_time_matrix(
        free,
        RES_M,
        (0.0, 0.0),
        np.array([(50.0, 50.0)]),
        None,
        np.array([cell_xy(10, 2)]),
        None,
        1.0,
        1.0,
        PathCostSettings(snap_radius_m=0.3),
    )
    assert math.isinf(far[0, 0])


def test_departure_heading_follows_the_path_not_the_straight_line():
    # An L-shaped corridor: the target lies straight up (+y) but the path leaves along +x.
    free = np.zeros((30, 30), dtype=bool)
    free[1:28, 1:4] = True
    free[24:28, 1:28] = True
    start, goal = [cell_xy(2, 2)], [cell_xy(26, 26)]
    along_path = times(free, start, np.array([0.0]), goal, None)[0, 0]
    toward_goal = times(free, start, np.array([math.atan2(24, 24)]), goal, None)[0, 0]
    assert along_path < toward_goal


def test_searching_from_the_targets_gives_the_same_times():
    rng = np.random.default_rng(3)
    free = rng.random((40, 40)) > 0.2
    cells = np.argwhere(free)
    pick = cells[rng.choice(len(cells), 7, replace=False)]
    xy = (pick + 0.5) * RES_M
    yaw = rng.uniform(-math.pi, math.pi, 7)
    many_to_few = times(free, xy[:5], yaw[:5], xy[5:], yaw[5:])  # searches from the 2 targets
    few_to_many = np.column_stack(
        [times(free, xy[:5], yaw[:5], xy[k : k + 1], yaw[k : k + 1]) for k in (5, 6)]
    )
    np.testing.assert_allclose(many_to_few, few_to_many, atol=1e-9)


def test_rejects_non_positive_limits():
    with pytest.raises(ValueError, match="positive"):
        travel_time_matrix(
            corridor(), RES_M, (0.0, 0.0), np.zeros((1, 2)), None, np.zeros((1, 2)), None, 0.0, 1.0
        )


def test_pooling_keeps_a_one_cell_passage_and_the_lengths():
    fine_m = 0.05
    free = np.zeros((81, 60), dtype=bool)
    free[1:80, 1:20] = True
    free[1:80, 40:59] = True
    free[41, 20:40] = True  # a passage one fine cell wide, at an odd index
    start, goal = np.array([[0.5, 0.5]]), np.array([[3.5, 2.5]])
    pooled = travel_time_matrix(free, fine_m, (0.0, 0.0), start, None, goal, None, 1.0, 1.0)
    exact = travel_time_matrix(
        free, fine_m, (0.0, 0.0), start, None, goal, None, 1.0, 1.0, PathCostSettings(pool_to_m=fine_m)
    )
    assert np.isfinite(exact[0, 0])
    assert pooled[0, 0] == pytest.approx(exact[0, 0], abs=4 * 0.1)


@pytest.mark.parametrize("seed", range(4))
def test_kept_searches_give_the_searchs_times_exactly(seed):
    """GridTravelTimes answers from whole searches it keeps; every answer equals travel_time_matrix's (which
    stops each search at its targets), bit for bit, over repeated, overlapping and reversed queries, and
    past the number of searches it keeps."""
    rng = np.random.default_rng(seed)
    free = rng.random((60, 50)) > 0.25
    free[:, 20] = False  # a wall with one door: far pairs take detours, some cells are cut off
    free[30, 20] = True
    kept = GridTravelTimes(free, RES_M, (0.0, 0.0), SPEED_MPS, YAW_RATE_RADPS)
    pool = rng.uniform(0.0, [6.0, 5.0], size=(MAX_KEPT_SEARCHES // 2, 2))  # some on blocked cells: snapped
    asked = 0  # sources searched from, over the queries (the smaller side of each)
    for _ in range(12):
        a = pool[rng.choice(len(pool), rng.integers(1, 9), replace=False)]
        extra = rng.uniform(0.0, [6.0, 5.0], (rng.integers(1, 40), 2))
        b = np.vstack([pool[rng.choice(len(pool), 3)], extra])
        ya, yb = rng.uniform(-math.pi, math.pi, len(a)), rng.uniform(-math.pi, math.pi, len(b))
        for q in ((a, ya, b, yb), (b, yb, a, ya), (a, None, b, yb), (b, yb, a, None)):
            want = travel_time_matrix(free, RES_M, (0.0, 0.0), *q, SPEED_MPS, YAW_RATE_RADPS)
            np.testing.assert_array_equal(kept(*q), want)
            asked += min(len(q[0]), len(q[2]))
    assert 0 < kept.searches < asked / 4  # it kept what it searched: a source asked again costs no search


def test_kept_searches_start_again_when_full():
    free = np.ones((30, 30), dtype=bool)
    kept = GridTravelTimes(free, RES_M, (0.0, 0.0), SPEED_MPS, YAW_RATE_RADPS)
    cells = (np.argwhere(free)[: MAX_KEPT_SEARCHES + 10] + 0.5) * RES_M
    goal = np.array([[2.95, 2.95]])
    for chunk in (cells[:MAX_KEPT_SEARCHES], cells[MAX_KEPT_SEARCHES:], cells[:3]):
        want = travel_time_matrix(free, RES_M, (0.0, 0.0), chunk, None, np.repeat(goal, len(chunk) + 1, 0),
                                  None, SPEED_MPS, YAW_RATE_RADPS)
        np.testing.assert_array_equal(kept(chunk, None, np.repeat(goal, len(chunk) + 1, 0), None), want)
    assert kept.searches == MAX_KEPT_SEARCHES + 10 + 3  # the first 3 were dropped with the rest when full
