"""Routing coordinator: one plan (travel times on the grid + the OR-Tools solve) at 2, 4 and 8 robots with
30 viewpoints, on a 20 x 20 m grid at 5 cm with walls and doors.

Run: .venv/bin/python docs/results/routing/routing_timing.py
"""

import time

import numpy as np

from shared.coordination.coordinator import CoordinationContext
from shared.coordination.routing_coordinator import RoutingCoordinator
from shared.planning.path_costs import GridTravelTimes

RES_M = 0.05
VIEWPOINTS = 30
TRIALS = 5


class TimedTravelTimes:
    """GridTravelTimes that adds up the seconds its calls take."""

    def __init__(self, inner: GridTravelTimes) -> None:
        self.inner = inner
        self.seconds = 0.0

    def __call__(self, *args):
        t = time.perf_counter()
        out = self.inner(*args)
        self.seconds += time.perf_counter() - t
        return out


def main() -> None:
    rng = np.random.default_rng(0)
    free = np.ones((400, 400), dtype=bool)
    for k in range(50, 400, 80):  # walls with doors
        free[k : k + 4, :] = False
        free[k : k + 4, 100:118] = True
        free[k : k + 4, 300:318] = True
        free[:, k : k + 4] = False
        free[200:218, k : k + 4] = True
    cells = np.argwhere(free)
    for robots_n in (2, 4, 8):
        solve_ms, cost_ms = [], []
        for _ in range(TRIALS):
            xy = cells[rng.choice(len(cells), VIEWPOINTS)] * RES_M + RES_M / 2
            goals = np.column_stack([xy, np.full(VIEWPOINTS, 0.3)])
            starts = cells[rng.choice(len(cells), robots_n)] * RES_M + RES_M / 2
            robots = {f"r{i}": (float(x), float(y)) for i, (x, y) in enumerate(starts)}
            times = TimedTravelTimes(GridTravelTimes(free, RES_M, (0.0, 0.0), 0.4, 1.2))
            ctx = CoordinationContext(
                travel_times=times,
                robot_yaw_rad={n: float(rng.uniform(-3, 3)) for n in robots},
                goal_yaw_rad=rng.uniform(-3, 3, VIEWPOINTS),
                goal_gain=rng.integers(30, 300, VIEWPOINTS),
                goal_cluster=np.arange(VIEWPOINTS),
            )
            t = time.perf_counter()
            RoutingCoordinator().plan(goals, robots, ctx)
            total = time.perf_counter() - t
            cost_ms.append(times.seconds * 1e3)
            solve_ms.append((total - times.seconds) * 1e3)
        print(
            f"{robots_n} robots: solve median {np.median(solve_ms):.0f} ms (max {max(solve_ms):.0f}), "
            f"travel times median {np.median(cost_ms):.0f} ms"
        )


if __name__ == "__main__":
    main()
