"""Timing of the hot paths: A* corner to corner and Algorithm 1 over a 10 x 10 x 0.5 m block at 5 cm."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

import numpy as np

from shared.exploration.cluster_goals import cluster_goals
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.planning.astar import astar


def median_ms(
    fn: Callable[[], object], repeats: int, clock: Callable[[], float] = time.perf_counter
) -> float:
    """Return the median time of fn in milliseconds on ``clock`` (default: wall time), after one untimed
    warm-up (numba compile) call."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = clock()
        fn()
        times.append(clock() - t0)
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


# --- issue 13: the tour strategy's decision time and the routing solve time ----------------------------

ROOM_M = 4.0  # the synthetic map's rooms: a 5 x 5 grid of 4 m rooms with 1 m doorways (20 x 20 m)
DOOR_M = 1.0
SCAN_RAYS_AZIMUTH = 180  # rays per synthetic scan around the circle ...
SCAN_ELEVATIONS_RAD = (-0.37, -0.25, -0.12, 0.0, 0.12, 0.25)  # ... times these elevations (the 43 deg FOV)
SENSOR_HEIGHT_M = 0.35
SCAN_RANGE_M = 3.0


def _room_walls(size_m: float, res_m: float) -> np.ndarray:
    """Return a bool (n, n) wall mask at ``res_m``: walls every ROOM_M with a DOOR_M doorway per wall."""
    n = round(size_m / res_m)
    walls = np.zeros((n, n), dtype=bool)
    c = np.arange(n) * res_m + 0.5 * res_m
    for k in range(round(size_m / ROOM_M) + 1):
        i = min(n - 1, round(k * ROOM_M / res_m))
        walls[i, :] = True
        walls[:, i] = True
    for k in range(round(size_m / ROOM_M)):  # a doorway in the middle of every wall segment
        mid = (k + 0.5) * ROOM_M
        door = np.abs(c - mid) < DOOR_M / 2
        for j in range(1, round(size_m / ROOM_M)):
            i = round(j * ROOM_M / res_m)
            walls[i, door] = False
            walls[door, i] = False
    return walls


def _synthetic_scan(
    walls: np.ndarray, res_m: float, x: float, y: float, yaw: float = 0.0, fov_rad: float = 2.0 * np.pi
) -> tuple[np.ndarray, ...]:
    """Return (origin, hits, max-range ends) of a scan at (x, y) against the wall mask: ``fov_rad`` wide
    around ``yaw`` (default a full circle)."""
    n_az = max(2, round(SCAN_RAYS_AZIMUTH * fov_rad / (2.0 * np.pi)))
    az = yaw + np.linspace(-fov_rad / 2, fov_rad / 2, n_az, endpoint=fov_rad < 2.0 * np.pi)
    el = np.asarray(SCAN_ELEVATIONS_RAD)
    a, e = (g.ravel() for g in np.meshgrid(az, el))
    d = np.column_stack([np.cos(a) * np.cos(e), np.sin(a) * np.cos(e), np.sin(e)])
    origin = np.array([x, y, SENSOR_HEIGHT_M])
    t = np.arange(res_m / 2, SCAN_RANGE_M, res_m / 2)
    pts = origin[None, None, :] + t[None, :, None] * d[:, None, :]  # (rays, steps, 3)
    ij = np.floor(pts[..., :2] / res_m).astype(np.int64)
    n = walls.shape[0]
    inside = (ij >= 0).all(axis=2) & (ij < n).all(axis=2)
    ij = np.clip(ij, 0, n - 1)
    stop = (inside & walls[ij[..., 0], ij[..., 1]] & (pts[..., 2] < 1.0)) | (pts[..., 2] < 0.0) | ~inside
    first = np.where(stop.any(axis=1), stop.argmax(axis=1), len(t) - 1)
    end = pts[np.arange(len(d)), first]
    hit = stop[np.arange(len(d)), first]
    return origin, end[hit], end[~hit]


def synthetic_partly_explored_map(size_m: float = 20.0, res_m: float = 0.05, seed: int = 0):
    """Return (VoxelMap, wall mask, scan poses): a 20 x 20 m map of rooms at 5 cm, about its western half
    scanned from a seeded walk of full-circle scans; the rest unknown."""
    from shared.mapping.voxel_map import VoxelMap

    rng = np.random.default_rng(seed)
    walls = _room_walls(size_m, res_m)
    vmap = VoxelMap(resolution_m=res_m)
    poses = []
    for rx in range(int(size_m / ROOM_M / 2) + 1):  # the western rooms, two or three scans each
        for ry in range(int(size_m / ROOM_M)):
            for _ in range(2):
                x = (rx + rng.uniform(0.25, 0.75)) * ROOM_M
                y = (ry + rng.uniform(0.25, 0.75)) * ROOM_M
                vmap.insert_scan(*_synthetic_scan(walls, res_m, x, y))
                poses.append((x, y))
    return vmap, walls, poses


def bench_tour_decision(decisions: int = 15, seed: int = 0) -> dict[str, float]:
    """Return the median and p95 ms of one ``tour`` planning round on the synthetic 20 x 20 m map at 5 cm,
    each round after a second of the sensor (5 frames, 57 deg wide) from a robot driving 0.4 m eastward at
    the explored region's edge, so the map changed as it does between a robot's rounds."""
    from shared.boundary import Boundary
    from shared.exploration.goal_set import GoalSet
    from shared.geometry import Aabb, Pose2D
    from shared.strategies import available_strategies, make_strategy
    from shared.strategies.base import ExplorationContext

    if "tour" not in available_strategies():
        return {}
    vmap, walls, _ = synthetic_partly_explored_map(seed=seed)
    boundary = Boundary(Aabb((0.0, 0.0, 0.0), (20.0, 20.0, 0.5)), Pose2D())
    strategy = make_strategy("tour")
    unreachable, rng = GoalSet(0.15), np.random.default_rng(seed)
    times = []
    for k in range(decisions + 1):  # the first round builds the clusters from scratch: not timed
        x, y = 10.5 + 0.4 * k, 2.0 + 4.0 * (k // 5)
        for f in range(5):
            scan = _synthetic_scan(walls, vmap.resolution_m, x - 0.08 * (4 - f), y, 0.0, np.radians(57.0))
            vmap.insert_scan(*scan)
        ctx = ExplorationContext(vmap, Pose2D(x, y, 0.0), boundary, unreachable, float(k), rng)
        t0 = time.perf_counter()
        strategy.candidates(ctx)
        if k:
            times.append(time.perf_counter() - t0)
    ms = 1000.0 * np.asarray(times)
    return {"tour_decision_median_ms": float(np.median(ms)),
            "tour_decision_p95_ms": float(np.percentile(ms, 95))}


def bench_routing_solve(robot_counts: tuple[int, ...] = (2, 4, 8), viewpoints: int = 40, repeats: int = 5,
                        seed: int = 0) -> dict[str, float]:
    """Return the median ms of a min-makespan routing solve (shared/routing/ortools_routing.py: OR-Tools at
    its default time limit, and the compiled search of the routing coordinator) for each robot count:
    ``viewpoints`` seeded viewpoints over 20 x 20 m, travel times as distance over 0.4 m/s plus the turn to
    face the next one at 1.2 rad/s (asymmetric by the start yaw)."""
    from shared.routing.ortools_routing import RoutingSettings, RoutingSolver, min_makespan_routes

    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 20.0, size=(viewpoints, 2))
    yaw = rng.uniform(-np.pi, np.pi, size=viewpoints)
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    heading = np.arctan2(xy[None, :, 1] - xy[:, None, 1], xy[None, :, 0] - xy[:, None, 0])
    turn = np.abs((heading - yaw[:, None] + np.pi) % (2 * np.pi) - np.pi)
    cost = d / 0.4 + turn / 1.2
    np.fill_diagonal(cost, 0.0)
    out = {}
    search = RoutingSettings(solver=RoutingSolver.SEARCH)  # the routing coordinator's solver
    for n in robot_counts:
        starts = rng.uniform(0.0, 20.0, size=(n, 2))
        start_cost = np.hypot(starts[:, None, 0] - xy[None, :, 0], starts[:, None, 1] - xy[None, :, 1]) / 0.4
        out[f"routing_solve_{n}_robots_ms"] = median_ms(lambda sc=start_cost: min_makespan_routes(sc, cost),
                                                        repeats)
        out[f"routing_search_{n}_robots_ms"] = median_ms(
            lambda sc=start_cost: min_makespan_routes(sc, cost, search), repeats)
    return out


def bench_goal_route(routes: int = 9, seed: int = 0) -> dict[str, float]:
    """Return the median and max ms of the server's way to a goal over known floor
    (MergedMapPlanning.route, with the grid's unknown-near mask made afresh each time, as at the first way of
    a cycle) on the synthetic 20 x 20 m map at 5 cm, from scan poses in the west to others across it."""
    from shared.boundary import Boundary
    from shared.coordination.merged_map_planning import MergedMapPlanning
    from shared.geometry import Aabb, Pose2D

    vmap, _, poses = synthetic_partly_explored_map(seed=seed)
    boundary = Boundary(Aabb((0.0, 0.0, 0.0), (20.0, 20.0, 0.5)), Pose2D())
    planning = MergedMapPlanning()
    planning.update_grid(vmap, boundary, [poses[0]])
    rng = np.random.default_rng(seed)
    pairs = [(poses[i], poses[j]) for i, j in rng.integers(0, len(poses), size=(routes + 1, 2))]
    times, found = [], 0
    for k, (a, b) in enumerate(pairs):
        planning._unknown_near = None  # as at a cycle's first way: the mask is made once per grid
        t0 = time.perf_counter()
        way = planning.route(a, b)
        if k:  # the first call compiles: not timed
            times.append(time.perf_counter() - t0)
            found += way is not None
    ms = 1000.0 * np.asarray(times)
    return {"goal_route_median_ms": float(np.median(ms)), "goal_route_max_ms": float(ms.max()),
            "goal_route_found": float(found)}
