"""``oracle``: a reference that knows the world. It is the yardstick for "how close to the limit", not a
competitor.

Plan, made once from the ground truth (a ``WorldKnowledge``, shared/knowledge.py, that the runner fills
from the simulator):
1. candidate viewpoints: floor cells on a ``spacing_m`` lattice that the robot's inflated footprint
   reaches from its start;
2. what each sees: noise-free sensor frames at ``headings`` yaws (the full scan the robot turns on
   arrival), integrated as the robots integrate frames, intersected with the explorable volume;
3. greedy set cover: take the viewpoint that sees the most not-yet-covered voxels until what is left
   gains less than ``min_gain_voxels``;
4. tour from the start: nearest neighbour, then 2-opt, over shortest 8-connected grid paths on the
   true-geometry grid (Dijkstra from every viewpoint: the distances A* finds).
Goals are the tour's viewpoints, in the robot's own frame; the robot scans at each. With several robots
every robot flies the whole tour alone, so use it with one robot.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from shared.evaluation import ExplorableVolume
from shared.geometry import Pose2D
from shared.knowledge import Raycaster, WorldKnowledge
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ray_directions
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

TOUR_VERSION = 1


def greedy_set_cover(sets: list[np.ndarray], universe: int, min_gain: int) -> list[int]:
    """Return indices of sets chosen greedily (most new elements first) until the best gain < min_gain."""
    covered = np.zeros(universe, dtype=bool)
    chosen: list[int] = []
    while True:
        gains = np.array([int(np.count_nonzero(~covered[s])) for s in sets])
        best = int(np.argmax(gains)) if len(gains) else 0
        if not len(gains) or gains[best] < max(min_gain, 1):
            return chosen
        chosen.append(best)
        covered[sets[best]] = True


def tour_length(order: list[int], dist: np.ndarray) -> float:
    """Return the length of the open path visiting ``order`` (dist is a square matrix)."""
    return float(sum(dist[a, b] for a, b in zip(order, order[1:], strict=False)))


def nearest_neighbour_tour(dist: np.ndarray, start: int) -> list[int]:
    """Return an open tour from ``start``, always to the nearest unvisited node."""
    order, left = [start], set(range(len(dist))) - {start}
    while left:
        nxt = min(left, key=lambda j: (dist[order[-1], j], j))
        order.append(nxt)
        left.remove(nxt)
    return order


def two_opt(order: list[int], dist: np.ndarray) -> list[int]:
    """Improve an open tour (first node fixed) by segment reversals until none shortens it."""
    best = list(order)
    improved = True
    while improved:
        improved = False
        for i in range(1, len(best) - 1):
            for j in range(i + 1, len(best)):
                a, b = best[i - 1], best[i]
                c, d = best[j], best[j + 1] if j + 1 < len(best) else None
                old = dist[a, b] + (dist[c, d] if d is not None else 0.0)
                new = dist[a, c] + (dist[b, d] if d is not None else 0.0)
                if new < old - 1e-9:
                    best[i : j + 1] = best[i : j + 1][::-1]
                    improved = True
    return best


def _shift(n: int, d: int) -> tuple[slice, slice]:
    """Return the (from, to) slices pairing index i with i + d along an axis of length n."""
    return (slice(0, n - d), slice(d, n)) if d >= 0 else (slice(-d, n), slice(0, n + d))


def grid_graph(free: np.ndarray, cell_m: float):
    """Return the sparse 8-connected graph (edge lengths in metres) of a free-cell mask, no corner cuts."""
    nx, ny = free.shape
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, lengths = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        (ax, bx), (ay, by) = _shift(nx, dx), _shift(ny, dy)
        ok = free[ax, ay] & free[bx, by]
        if dx and dy:
            ok &= free[bx, ay] & free[ax, by]
        ia, ib = idx[ax, ay][ok], idx[bx, by][ok]
        rows += [ia, ib]
        cols += [ib, ia]
        lengths.append(np.full(2 * len(ia), math.hypot(dx, dy) * cell_m))
    graph = coo_matrix(
        (np.concatenate(lengths), (np.concatenate(rows), np.concatenate(cols))), (nx * ny,) * 2
    )
    return graph.tocsr()


def viewpoint_cells(free: np.ndarray, start: tuple[int, int], step_cells: int) -> np.ndarray:
    """Return (V, 2) lattice cells of the free component holding ``start``, the start first."""
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    region = labels == labels[start]
    lattice = np.zeros_like(region)
    lattice[step_cells // 2 :: step_cells, step_cells // 2 :: step_cells] = True
    cells = np.argwhere(region & lattice)
    return np.concatenate([np.array([start]), cells[(cells != start).any(axis=1)]])


def scan_known(vmap, caster, sensor, x: float, y: float, yaws: np.ndarray) -> None:
    """Integrate noise-free frames taken at (x, y) at every yaw into ``vmap``."""
    dirs = ray_directions(sensor)
    for yaw in yaws:
        c, s = math.cos(yaw), math.sin(yaw)
        origin = np.array(
            [x + c * sensor.mount_forward_m, y + s * sensor.mount_forward_m, sensor.mount_height_m]
        )
        wd = np.column_stack([c * dirs[:, 0] - s * dirs[:, 1], s * dirs[:, 0] + c * dirs[:, 1], dirs[:, 2]])
        r = caster.cast(np.repeat(origin[None, :], len(wd), axis=0), wd)
        hit = (r >= sensor.min_range_m) & (r < sensor.max_range_m)
        miss = r >= sensor.max_range_m
        vmap.insert_scan(origin, origin + wd[hit] * r[hit, None], origin + wd[miss] * sensor.max_range_m)


def seen_voxels(
    caster: Raycaster, cells_xy: np.ndarray, headings: int, explorable: ExplorableVolume, sensor: SensorSpec
) -> list[np.ndarray]:
    """Return per viewpoint the flat indices of explorable voxels a full noise-free scan there observes."""
    yaws = np.arange(headings) * (2.0 * math.pi / headings)
    out = []
    for x, y in cells_xy:
        vmap = VoxelMap(resolution_m=explorable.resolution_m)
        scan_known(vmap, caster, sensor, float(x), float(y), yaws)
        known = vmap.known_mask(explorable.lo_index, explorable.mask.shape) & explorable.mask
        out.append(np.flatnonzero(known))
    return out


@dataclass(frozen=True)
class OracleSettings:
    """The viewpoint lattice (m), headings per scan, the footprint's clearance (m), the least gain worth a
    viewpoint (voxels), and the goals' height (m)."""

    spacing_m: float = 0.5
    headings: int = 8
    clearance_m: float = 0.27
    min_gain_voxels: int = 40
    goal_z_m: float = 0.3


@register
class Oracle(ExplorationStrategy):
    """Greedy set cover of viewpoints, toured with 2-opt over true grid distances."""

    name = "oracle"
    Settings = OracleSettings
    coordinator = None
    scan_on_arrival = True
    needs_world = True

    def __init__(
        self,
        settings: OracleSettings | None = None,
        knowledge: WorldKnowledge | None = None,
        initial_pose_world: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        super().__init__(settings)
        if knowledge is None:
            raise ValueError("oracle needs the world's ground truth")
        self.knowledge = knowledge
        self.T_local_world = Pose2D(*initial_pose_world).inverse()
        self.start_xy = (initial_pose_world[0], initial_pose_world[1])
        s = self.settings
        self.spacing_m = s.spacing_m
        self.headings = s.headings
        self.clearance_m = s.clearance_m
        self.min_gain_voxels = s.min_gain_voxels
        self.goal_z_m = s.goal_z_m
        self.tour_world: np.ndarray | None = None
        self.next_index = 0

    def plan_tour(self) -> np.ndarray:
        """Return the tour's viewpoints (K, 2) in world coordinates, start excluded."""
        k = self.knowledge
        explorable = k.explorable_volume()
        free, corner = k.reachable_floor(self.clearance_m)
        cell = k.floor_cell_m
        start = _nearest_true(free, ((np.array(self.start_xy) - corner) / cell).astype(int))
        cells = viewpoint_cells(free, start, max(1, round(self.spacing_m / cell)))
        xy = corner + (cells + 0.5) * cell
        sets = seen_voxels(k.raycaster(), xy, self.headings, explorable, k.sensor)
        chosen = [c for c in greedy_set_cover(sets, explorable.mask.size, self.min_gain_voxels) if c != 0]
        nodes = [0, *chosen]
        flat = cells[nodes, 0] * free.shape[1] + cells[nodes, 1]
        dist = dijkstra(grid_graph(free, cell), indices=flat)[:, flat]
        order = two_opt(nearest_neighbour_tour(dist, 0), dist)
        return xy[[nodes[k] for k in order[1:]]]

    def cached_tour(self) -> np.ndarray:
        """Return the tour, planned once per world, settings and start (the knowledge keeps it)."""
        key = ("oracle-tour", TOUR_VERSION, astuple(self.settings), self.start_xy)
        return self.knowledge.memo(key, self.plan_tour)

    def tour_local(self) -> np.ndarray:
        """Return the remaining tour (K, 3) in the robot's own frame, planning it on first use."""
        if self.tour_world is None:
            self.tour_world = self.cached_tour()
        rest = self.tour_world[self.next_index :]
        if len(rest) == 0:
            return np.zeros((0, 3))
        local = self.T_local_world.transform_points(rest)
        return np.column_stack([local, np.full(len(local), self.goal_z_m)])

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return the remaining viewpoints, the next one first."""
        return self.tour_local()

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Move on to the next viewpoint."""
        self.next_index += 1

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Skip a viewpoint the robot's own map gives no path to."""
        self.next_index += 1


def _nearest_true(mask: np.ndarray, cell: np.ndarray) -> tuple[int, int]:
    """Return the True cell of ``mask`` nearest ``cell``."""
    pts = np.argwhere(mask)
    k = int(np.argmin(((pts - cell) ** 2).sum(axis=1)))
    return int(pts[k, 0]), int(pts[k, 1])
