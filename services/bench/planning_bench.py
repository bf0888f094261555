"""Timing of the hot paths: A* corner to corner and Algorithm 1 over a 10 x 10 x 0.5 m block at 5 cm."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from shared.exploration.cluster_goals import cluster_goals
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.planning.astar import astar


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Return the median wall time of fn in milliseconds, after one untimed warm-up (numba compile) call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000.0 * statistics.median(times)


def random_obstacle_grid(n: int, seed: int) -> np.ndarray:
    """Return an n x n blocked mask with random rectangles (about a fifth of the cells), corners kept free."""
    rng = np.random.default_rng(seed)
    blocked = np.zeros((n, n), dtype=bool)
    while blocked.mean() < 0.2:
        x, y = rng.integers(0, n, size=2)
        w, h = rng.integers(1, max(2, n // 10), size=2)
        blocked[x : x + w, y : y + h] = True
    blocked[: n // 20 + 1, : n // 20 + 1] = False
    blocked[-(n // 20 + 1) :, -(n // 20 + 1) :] = False
    return blocked


def bench_astar(repeats: int = 7, seed: int = 0) -> dict[str, float]:
    """Return median A* ms on seeded random 200x200 and 800x800 grids, corner to corner."""
    out = {}
    for n in (200, 800):
        blocked = random_obstacle_grid(n, seed)
        path = astar(blocked, (0, 0), (n - 1, n - 1))
        if path is None:
            raise RuntimeError(f"benchmark grid {n}x{n} seed {seed} has no corner-to-corner path")
        out[f"astar_{n}x{n}_ms"] = median_ms(lambda b=blocked, n=n: astar(b, (0, 0), (n - 1, n - 1)), repeats)
    return out


def bench_cluster_goals(repeats: int = 21, seed: int = 0) -> dict[str, float]:
    """Return median Algorithm 1 ms over 200x200x10 voxels (10 x 10 x 0.5 m at 5 cm), 0.5 m clusters."""
    rng = np.random.default_rng(seed)
    states = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], np.int8), size=(200, 200, 10), p=[0.4, 0.5, 0.1])
    origin = np.array([-5.0, -5.0, 0.0])
    ms = median_ms(lambda: cluster_goals(states, origin, 0.05, (0.5, 0.5, 0.5), 0.5), repeats)
    return {"cluster_goals_200x200x10_ms": ms}


if __name__ == "__main__":
    for name, value in {**bench_astar(), **bench_cluster_goals()}.items():
        print(f"{name}: {value:.2f}")
