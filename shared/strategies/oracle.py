"""``oracle``: a reference that knows the world. It is the yardstick for "how close to the limit", not a
competitor, and it must be the fastest system in every table.

Plan, made once from the ground truth (a ``WorldKnowledge``, shared/knowledge.py, that the runner fills
from the simulator), for the whole fleet from every robot's start:
1. candidate viewpoints: poses (x, y, yaw) on a ``spacing_m`` lattice of the floor that the robots'
   footprint reaches, at ``headings`` yaws each;
2. what each sees: one noise-free frame of the real sensor (its field of view and range), integrated as the
   robots integrate frames, intersected with the explorable volume; the robots' start scans come free;
3. a greedy, cost-aware set cover: viewpoints are inserted into the routes, the most unseen voxels per
   second of added travel first (travel times from shared/planning/path_costs.py; the gain counts the
   viewpoint's frame and, as an estimate, the lattice frames along its ways in and out), until none adds
   ``min_gain_voxels`` or ``min_rate_m3ps``;
4. routes over exact travel times (drive time along taut shortest paths over the reachable floor, turn
   time, and a stop per sharp turn): an open asymmetric TSP for one robot, vehicle routing that minimises
   the makespan for several (shared/routing/ortools_routing.py);
5. what is seen on the way: the sensor is simulated along each route (a frame every ``frame_step_m``
   heading along the path, and every ``frame_turn_rad`` while turning); viewpoints whose removal leaves
   fewer than ``min_gain_voxels`` unseen (or too few per second saved) are dropped, what the new ways miss
   is covered again (3), and the routes are solved again (4), until they stop changing. The plan with the
   least makespan that sees as much as the best (within ``coverage_slack``) is kept.
6. optionally (``staged_share`` > 0, off by default), the staged plan: steps 3-5 first only until the
   plan sees ``staged_share`` of the explorable volume, then again for the rest after each route's end. A
   least-makespan tour spreads its gain evenly to its end, so it reaches 95 % late. The staged plan is kept
   when its planned time to 95 % is sooner and its makespan is within ``staged_slack`` (25 %) of the
   one-stage plan's, at the same coverage.
Every robot's oracle computes the same joint plan (it is cached per world, settings and starts) and
follows its own route: to each viewpoint, then it turns to the viewpoint's yaw (a short goal ahead in
that direction) unless it already faces it. No full-circle scan on arrival.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import astuple, dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from shared.control.waypoint_follower import TURN_WHILE_DRIVING_RAD
from shared.geometry import Pose2D, wrap_angle
from shared.knowledge import WorldKnowledge
from shared.planning.path_costs import travel_time_matrix
from shared.routing.ortools_routing import Routes, RoutingSettings, RoutingSolver, min_makespan_routes
from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

TOUR_VERSION = 3
# The robot turns a full circle at its start (RobotConfig.scan_at_start): that many frames of it count.
START_SCAN_FRAMES = 12
# A turn sharper than this (rad) makes the waypoint follower stop and turn in place (its heading tolerance).
TURN_IN_PLACE_RAD = 0.35
# Samples per floor cell when checking that a straight leg stays on the reachable floor.
LEG_SAMPLES_PER_CELL = 3
# Start poses are matched to the fleet's starts within this distance (m).
START_MATCH_M = 0.05


class OracleSolver(enum.Enum):
    """Who routes the oracle's viewpoints: OR-Tools' guided search until ``solver_time_s`` (its routes
    depend on the machine's load), the compiled search of fixed work (shared/routing/makespan_search.py),
    or both, keeping the shorter makespan (neither was shorter on every world, session 24)."""

    ORTOOLS = RoutingSolver.ORTOOLS.value
    SEARCH = RoutingSolver.SEARCH.value
    BOTH = "both"


@dataclass(frozen=True)
class OracleSettings:
    """The viewpoint lattice (m) and yaws per lattice cell; the footprint's clearance (m); the least gain
    worth a viewpoint (voxels); the goals' height (m); the robot's speed (m/s), turn rate (rad/s) and the
    time a stop-and-turn loses (s, braking and the slow final approach); the spacing of simulated frames
    on the way (m, rad); the coverage a shorter plan may lose (a fraction of the explorable voxels); rounds
    of en-route pruning; the routing solver's budget per solve (s); and the turn-to-yaw goal's distance (m)
    and the heading error that needs no turn (rad); and the least volume a viewpoint must add per second
    of travel it costs (m³/s: the tail of a few voxels far away is not worth a detour); and the most
    lattice cells (a larger floor gets a wider lattice: the plan's cost grows with the candidates)."""

    spacing_m: float = 0.3
    headings: int = 8
    clearance_m: float = 0.27
    min_gain_voxels: int = 40
    goal_z_m: float = 0.3
    speed_mps: float = 0.4
    yaw_rate_radps: float = 1.2
    stop_s: float = 1.0
    frame_step_m: float = 0.2
    frame_turn_rad: float = 0.4
    coverage_slack: float = 0.005
    max_rounds: int = 4
    solver_time_s: float = 1.0  # OR-Tools only
    # Who routes the viewpoints (OracleSolver): "both" keeps the shorter makespan of the two below.
    solver: str = OracleSolver.BOTH.value
    face_m: float = 0.15
    face_tolerance_rad: float = 0.3
    min_rate_m3ps: float = 0.01
    max_cells: int = 400
    # The staged plan: first the least-makespan cover of this share of the explorable volume, then the rest
    # from where it ends (0 turns it off). It is kept when it reaches 95 % sooner than the one-stage plan
    # and its makespan is at most (1 + staged_slack) times that plan's: a table asks the oracle to be the
    # fastest both to 95 % and to done, and one least-makespan tour spreads its gain evenly to the end.
    # Off by default: measured at 0.96 it cut thesis-single's time to 95 % (47.4 -> 43.0 s) but not
    # cluttered-hall's (169.5 -> 167.4 s), and cost 4 and 43 s to done (docs/results/oracle/FINDINGS.md).
    staged_share: float = 0.0
    staged_slack: float = 0.25

    def __post_init__(self) -> None:
        if self.spacing_m <= 0 or self.headings < 1 or self.frame_step_m <= 0 or self.frame_turn_rad <= 0:
            raise ValueError("oracle: spacing_m, headings, frame_step_m and frame_turn_rad must be positive")
        if self.speed_mps <= 0 or self.yaw_rate_radps <= 0:
            raise ValueError("oracle: speed_mps and yaw_rate_radps must be positive")
        if self.solver not in {v.value for v in OracleSolver}:
            known = [v.value for v in OracleSolver]
            raise ValueError(f"oracle: solver must be one of {known}: {self.solver!r}")
        if not (0.0 <= self.staged_share < 1.0) or self.staged_slack < 0:
            raise ValueError("oracle: staged_share must be in [0, 1) and staged_slack non-negative")


# --- what viewpoints see ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class ViewSets:
    """Per viewpoint the flat voxel indices it sees, as CSR rows."""

    indptr: np.ndarray
    indices: np.ndarray

    def __len__(self) -> int:
        return len(self.indptr) - 1

    def row(self, k: int) -> np.ndarray:
        """Return the voxels viewpoint ``k`` sees."""
        return self.indices[self.indptr[k] : self.indptr[k + 1]]

    @classmethod
    def of(cls, sets: list[np.ndarray]) -> ViewSets:
        """Return the CSR rows of a list of index arrays."""
        indptr = np.zeros(len(sets) + 1, dtype=np.int64)
        indptr[1:] = np.cumsum([len(s) for s in sets])
        indices = np.concatenate(sets).astype(np.int64) if sets else np.zeros(0, dtype=np.int64)
        return cls(indptr, indices)


# --- travel over the true floor ---------------------------------------------------------------------------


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


@dataclass(frozen=True)
class Hop:
    """One move between poses: its travel time (s) and the path's corners (K, 2) in metres, ends included
    (one point when both poses share a cell)."""

    time_s: float
    corners: np.ndarray


def turn_s(a_rad: float, b_rad: float, s: OracleSettings) -> float:
    """Return the time to turn from heading a to b in place, a stop included when it is a sharp turn."""
    d = abs(wrap_angle(b_rad - a_rad))
    return d / s.yaw_rate_radps + (s.stop_s if d > TURN_IN_PLACE_RAD else 0.0)


def headings_of(corners: np.ndarray) -> np.ndarray:
    """Return the heading (rad) of each leg of a corner path."""
    d = np.diff(corners, axis=0)
    return np.arctan2(d[:, 1], d[:, 0])


class FloorRoads:
    """Taut shortest paths and travel times between poses over the reachable floor (cached per cell pair)."""

    def __init__(self, free: np.ndarray, corner_xy: np.ndarray, cell_m: float, s: OracleSettings) -> None:
        self.free, self.corner, self.cell, self.s = free, np.asarray(corner_xy, dtype=float), cell_m, s
        self.graph = grid_graph(free, cell_m)
        self._pred: dict[int, np.ndarray] = {}
        self._corners: dict[tuple[int, int], np.ndarray] = {}

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """Return the free cell nearest (x, y)."""
        c = np.floor((np.array([x, y]) - self.corner) / self.cell).astype(int)
        return nearest_true(self.free, c)

    def xy_of(self, cell: tuple[int, int]) -> np.ndarray:
        """Return a cell's centre in metres."""
        return self.corner + (np.asarray(cell, dtype=float) + 0.5) * self.cell

    def corners(self, a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
        """Return the taut path's corners (K, 2) from cell a to cell b, or an empty array when none leads."""
        if a == b:
            return self.xy_of(a)[None, :]
        key = (a, b) if a < b else (b, a)
        if key not in self._corners:
            self._corners[key] = self._taut(*key)
        path = self._corners[key]
        return path if key == (a, b) or len(path) == 0 else path[::-1]

    def _taut(self, a: tuple[int, int], b: tuple[int, int]) -> np.ndarray:
        ny = self.free.shape[1]
        src, dst = a[0] * ny + a[1], b[0] * ny + b[1]
        if src not in self._pred:
            self._pred[src] = dijkstra(self.graph, indices=src, return_predecessors=True)[1]
        pred = self._pred[src]
        if dst != src and pred[dst] < 0:
            return np.zeros((0, 2))
        cells = [dst]
        while cells[-1] != src:
            cells.append(int(pred[cells[-1]]))
        cells.reverse()
        xy = np.array([[c // ny, c % ny] for c in cells], dtype=float)
        keep = [0]
        for j in range(1, len(xy)):  # pull the string: the farthest cell still in straight sight
            if not self._clear(xy[keep[-1]], xy[j]):
                keep.append(j - 1)
        keep.append(len(xy) - 1)
        return self.corner + (xy[keep] + 0.5) * self.cell

    def _clear(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Return True when the straight segment between two cells stays on the free floor."""
        n = int(math.ceil(np.abs(b - a).max() * LEG_SAMPLES_PER_CELL)) + 1
        pts = np.rint(a + (b - a) * np.linspace(0.0, 1.0, n)[:, None]).astype(int)
        return bool(self.free[pts[:, 0], pts[:, 1]].all())

    def hop(self, a: np.ndarray, b: np.ndarray) -> Hop:
        """Return the move from pose a (x, y, yaw) to pose b: drive the taut path, turning at its corners
        and to b's yaw at its end; inf time when no path leads."""
        s = self.s
        path = self.corners(self.cell_of(a[0], a[1]), self.cell_of(b[0], b[1]))
        if len(path) == 0:
            return Hop(math.inf, path)
        legs = headings_of(path)
        if len(legs) == 0:
            return Hop(turn_s(a[2], b[2], s) + s.stop_s, path)
        length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
        turns = [turn_s(a[2], legs[0], s), turn_s(legs[-1], b[2], s)]
        turns += [turn_s(h0, h1, s) for h0, h1 in zip(legs[:-1], legs[1:], strict=True)]
        return Hop(length / s.speed_mps + sum(turns) + s.stop_s, path)


def turn_frames(x: float, y: float, a_rad: float, b_rad: float, step_rad: float) -> list[tuple]:
    """Return poses every ``step_rad`` while turning in place from a to b (the ends excluded)."""
    d = wrap_angle(b_rad - a_rad)
    n = int(abs(d) // step_rad)
    return [(x, y, a_rad + d * (k + 1) / (n + 1)) for k in range(n)]


def hop_frames(a: np.ndarray, b: np.ndarray, hop: Hop, s: OracleSettings) -> list[tuple]:
    """Return the base poses (x, y, yaw) whose frames the robot takes on the way from pose a to pose b
    (b itself excluded): turning at the ends and corners, and every ``frame_step_m`` along each leg."""
    path = hop.corners
    if len(path) < 2:
        return turn_frames(a[0], a[1], a[2], b[2], s.frame_turn_rad)
    legs = headings_of(path)
    out, heading = [], a[2]
    for (p, q), h in zip(zip(path[:-1], path[1:], strict=True), legs, strict=True):
        out += turn_frames(p[0], p[1], heading, h, s.frame_turn_rad)
        n = max(1, int(np.linalg.norm(q - p) // s.frame_step_m))
        out += [(*(p + (q - p) * k / n), h) for k in range(n)]
        heading = h
    end = path[-1]
    out.append((end[0], end[1], heading))
    return out + turn_frames(end[0], end[1], heading, b[2], s.frame_turn_rad)


# --- the plan ------------------------------------------------------------------------------------------


def candidate_poses(
    free: np.ndarray, corner_xy: np.ndarray, cell_m: float, starts: list[tuple[int, int]], s: OracleSettings
) -> np.ndarray:
    """Return (P, 3) viewpoint poses: lattice cells of the floor components holding the starts (``spacing_m``
    apart, wider when more than ``max_cells`` would fit), each at ``headings`` yaws."""
    labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
    region = np.isin(labels, [labels[c] for c in starts]) & free
    spacing_m = max(s.spacing_m, math.sqrt(np.count_nonzero(region) * cell_m**2 / max(s.max_cells, 1)))
    step = max(1, round(spacing_m / cell_m))
    lattice = np.zeros_like(region)
    lattice[step // 2 :: step, step // 2 :: step] = True
    xy = corner_xy + (np.argwhere(region & lattice) + 0.5) * cell_m
    yaws = np.arange(s.headings) * (2.0 * math.pi / s.headings)
    return np.array([(x, y, yaw) for x, y in xy for yaw in yaws]).reshape(-1, 3)


@dataclass(frozen=True)
class FleetPlan:
    """Each robot's viewpoints (indices into the candidates) in visiting order, its route's time (s), and
    what the plan sees (voxels)."""

    routes: list[list[int]]
    route_times_s: list[float]
    seen_voxels: int

    @property
    def makespan_s(self) -> float:
        """Return the slowest robot's route time."""
        return max(self.route_times_s, default=0.0)


# The least insertion time (s) a viewpoint's gain is divided by: a turn in place is not free.
MIN_INSERTION_S = 0.5
# The share of the explorable volume whose planned time decides between the one-stage and the staged plan:
# the tables' "time to 95 % explored".
PLANNED_SHARE = 0.95
# Candidates (the best by their own frame's gain per second) whose ways' gains are estimated per insertion.
SHORTLIST = 24


class InsertionEstimates:
    """Estimated travel times (s, shared/planning/path_costs.py) from and to a plan's node for every
    candidate, cached per node: what inserting a candidate next to that node would add."""

    def __init__(
        self,
        free: np.ndarray,
        corner: np.ndarray,
        cell_m: float,
        cand: np.ndarray,
        pose: Callable[[int], np.ndarray],
        s: OracleSettings,
    ) -> None:
        self.free, self.corner, self.cell, self.cand, self.pose, self.s = free, corner, cell_m, cand, pose, s
        self._out: dict[int, np.ndarray] = {}
        self._in: dict[int, np.ndarray] = {}

    def _times(self, src: np.ndarray, dst: np.ndarray) -> np.ndarray:
        """Return the estimated times (s) from each src pose (x, y, yaw) to each dst pose, a stop included."""
        s = self.s
        t = travel_time_matrix(
            self.free, self.cell, tuple(self.corner), src[:, :2], src[:, 2], dst[:, :2], dst[:, 2],
            s.speed_mps, s.yaw_rate_radps,
        )
        return t + s.stop_s

    def out_times(self, node: int) -> np.ndarray:
        """Return the estimated times (s) from a node to every candidate."""
        if node not in self._out:
            self._out[node] = self._times(self.pose(node)[None, :], self.cand)[0]
        return self._out[node]

    def in_times(self, node: int) -> np.ndarray:
        """Return the estimated times (s) from every candidate to a node."""
        if node not in self._in:
            self._in[node] = self._times(self.cand, self.pose(node)[None, :])[:, 0]
        return self._in[node]


class OraclePlanner:
    """The joint plan of a fleet from the truth: viewpoints added by gain per inserted travel time, routed
    for the least makespan, and dropped when the routes' ways see what they would.

    Nodes are candidate indices (>= 0) or a robot's start (-1 - robot). ``counts`` holds, per explorable
    voxel, how many frames of the plan see it: the start scans, each viewpoint, and each hop's way.

    Size: the phases (insert, route, prune, the one-stage and staged plans, the planned time to a share)
    share the hop, way and insertion-estimate caches, which cost minutes to fill on a large floor."""

    def __init__(self, knowledge: WorldKnowledge, starts: np.ndarray, s: OracleSettings) -> None:
        self.k, self.s = knowledge, s
        self.starts = np.asarray(starts, dtype=float).reshape(-1, 3)
        self.free, self.corner = knowledge.reachable_floor(s.clearance_m)
        self.cell = knowledge.floor_cell_m
        self.roads = FloorRoads(self.free, self.corner, self.cell, s)
        start_cells = [self.roads.cell_of(x, y) for x, y, _ in self.starts]
        self.cand = candidate_poses(self.free, self.corner, self.cell, start_cells, s)
        self.views = ViewSets(*knowledge.observed(self.cand))
        cells_xy = self.cand[:: s.headings, :2]
        self.lattice = cKDTree(cells_xy)  # candidate k stands at lattice cell k // headings
        self.lattice_m = float(np.diff(np.unique(cells_xy[:, 0]))[:1].sum()) or s.spacing_m
        vol = knowledge.explorable_volume()
        self.size, self.total = vol.mask.size, vol.count
        self.min_rate = s.min_rate_m3ps / vol.resolution_m**3  # voxels per second
        scans = [
            (x, y, yaw + 2.0 * math.pi * i / START_SCAN_FRAMES)
            for x, y, yaw in self.starts
            for i in range(START_SCAN_FRAMES)
        ]
        self.pre = knowledge.observed_union(np.array(scans))
        self._hops: dict[tuple[int, int], Hop] = {}
        self._ways: dict[tuple[int, int], np.ndarray] = {}
        self.estimates = InsertionEstimates(self.free, self.corner, self.cell, self.cand, self.pose, s)
        self.rounds: list[FleetPlan] = []

    # --- nodes and hops ---

    def pose(self, node: int) -> np.ndarray:
        """Return a node's pose (x, y, yaw)."""
        return self.cand[node] if node >= 0 else self.starts[-1 - node]

    def hop(self, a: int, b: int) -> Hop:
        """Return the hop from node a to node b."""
        if (a, b) not in self._hops:
            self._hops[a, b] = self.roads.hop(self.pose(a), self.pose(b))
        return self._hops[a, b]

    def way(self, a: int, b: int) -> np.ndarray:
        """Return the voxels that the way from node a to node b sees (b's own frame excluded)."""
        if (a, b) not in self._ways:
            h = self.hop(a, b)
            frames = hop_frames(self.pose(a), self.pose(b), h, self.s) if math.isfinite(h.time_s) else []
            seen = np.unique(self.k.observed(np.array(frames))[1]) if frames else np.zeros(0, dtype=np.int64)
            self._ways[a, b] = seen
        return self._ways[a, b]

    def chain(self, r: int, route: list[int]) -> list[int]:
        """Return robot r's nodes: its start, then its viewpoints."""
        return [-1 - r, *route]

    def route_time(self, r: int, route: list[int]) -> float:
        """Return robot r's exact route time (s)."""
        nodes = self.chain(r, route)
        return float(sum(self.hop(a, b).time_s for a, b in zip(nodes[:-1], nodes[1:], strict=True)))

    def counts_of(self, routes: list[list[int]]) -> np.ndarray:
        """Return per voxel how many of the plan's frames see it."""
        counts = self.pre.astype(np.int32)
        for r, route in enumerate(routes):
            nodes = self.chain(r, route)
            for a, b in zip(nodes[:-1], nodes[1:], strict=True):
                counts[self.way(a, b)] += 1
                counts[self.views.row(b)] += 1
        return counts

    def fleet_plan(self, routes: list[list[int]]) -> FleetPlan:
        """Return the routes with their exact times and what they see."""
        seen = int(np.count_nonzero(self.counts_of(routes)))
        times = [self.route_time(r, x) for r, x in enumerate(routes)]
        return FleetPlan([list(r) for r in routes], times, seen)

    # --- the phases ---

    def add(
        self,
        routes: list[list[int]],
        counts: np.ndarray,
        lo: list[int] | None = None,
        until: int | None = None,
    ) -> None:
        """Insert viewpoints, the most new voxels per second of added travel first, until none gains
        ``min_gain_voxels`` (or the plan sees ``until`` voxels); a route longer than the makespan pays its
        excess twice (balance). Robot r's first ``lo[r]`` viewpoints stay first (a staged plan's prefix)."""
        s, v = self.s, self.views
        lo = lo or [0] * len(routes)
        while until is None or np.count_nonzero(counts) < until:
            vals = (counts == 0)[v.indices].astype(np.int64)
            gains = np.add.reduceat(np.append(vals, 0), v.indptr[:-1]) * (np.diff(v.indptr) > 0)
            if gains.max(initial=0) < max(s.min_gain_voxels, 1):
                return
            times = [self.route_time(r, x) for r, x in enumerate(routes)]
            span = max(times)
            best = (-1.0, 0, 0, 0)  # (ratio, robot, position, candidate)
            for r, route in enumerate(routes):
                nodes = self.chain(r, route)
                delta = np.full(len(self.cand), np.inf)
                where = np.zeros(len(self.cand), dtype=int)
                for i, a in enumerate(nodes):
                    if i < lo[r]:
                        continue
                    d = self.estimates.out_times(a).copy()
                    if i + 1 < len(nodes):
                        b = nodes[i + 1]
                        d += self.estimates.in_times(b) - self.hop(a, b).time_s
                    better = d < delta
                    delta[better], where[better] = d[better], i + 1
                eff = delta + np.maximum(times[r] + delta - span, 0.0)
                ratio = np.where(gains >= s.min_gain_voxels, gains / np.maximum(eff, MIN_INSERTION_S), -1.0)
                for c in np.argsort(-ratio, kind="stable")[:SHORTLIST]:
                    if ratio[c] <= 0:
                        break
                    i = int(where[c])
                    seen = self._insert_gain(counts, nodes, i, int(c)) / max(eff[c], MIN_INSERTION_S)
                    if seen >= self.min_rate and seen > best[0]:
                        best = (seen, r, i, int(c))
            if best[0] <= 0:
                return
            _, r, i, c = best
            self._insert(routes, counts, r, i, c)

    def _insert_gain(self, counts: np.ndarray, nodes: list[int], i: int, c: int) -> int:
        """Return the voxels, unseen so far, that candidate c and its ways in and out would see if put at
        position i of a chain; a way's frames stand in for the lattice candidates along its straight line."""
        rows = [c, *self._way_rows(self.pose(nodes[i - 1]), self.cand[c])]
        if i < len(nodes):
            rows += self._way_rows(self.cand[c], self.pose(nodes[i]))
        idx = np.concatenate([self.views.row(k) for k in rows])
        return len(np.unique(idx[counts[idx] == 0]))

    def _way_rows(self, a: np.ndarray, b: np.ndarray) -> list[int]:
        """Return the candidates nearest the frames on the straight way from pose a to pose b (heading
        along it), one per lattice step."""
        d = b[:2] - a[:2]
        length = float(np.hypot(*d))
        if length < self.lattice_m:
            return []
        step = 2.0 * math.pi / self.s.headings
        yaw_bin = round(math.atan2(d[1], d[0]) / step) % self.s.headings
        n = int(length // self.lattice_m)
        pts = a[:2] + d * ((np.arange(n) + 0.5) / n)[:, None]
        dist, cell = self.lattice.query(pts)
        return [int(k) * self.s.headings + yaw_bin for k in cell[dist <= self.lattice_m]]

    def _insert(self, routes, counts, r: int, i: int, c: int) -> None:
        """Put candidate c at position i of robot r's chain (after node i - 1), updating ``counts``."""
        nodes = self.chain(r, routes[r])
        a = nodes[i - 1]
        if i < len(nodes):
            counts[self.way(a, nodes[i])] -= 1
            counts[self.way(c, nodes[i])] += 1
        counts[self.way(a, c)] += 1
        counts[self.views.row(c)] += 1
        routes[r].insert(i - 1, c)

    def prune(self, routes: list[list[int]], counts: np.ndarray, lo: list[int] | None = None) -> None:
        """Drop viewpoints whose removal leaves fewer than ``min_gain_voxels`` unseen (the ways and the other
        viewpoints see the rest), or fewer than ``min_rate_m3ps`` per second saved, the least useful per
        second first, until none can go; robot r's first ``lo[r]`` viewpoints stay."""
        lo = lo or [0] * len(routes)
        while True:
            best = None
            for r, route in enumerate(routes):
                nodes = self.chain(r, route)
                for i in range(1 + lo[r], len(nodes)):
                    lost, saved = self._removal(counts, nodes, i)
                    idle = lost < self.s.min_gain_voxels or lost < self.min_rate * saved
                    if idle and saved > 0 and (best is None or lost / saved < best[0]):
                        best = (lost / saved, r, i)
            if best is None:
                return
            _, r, i = best
            nodes = self.chain(r, routes[r])
            self._apply_removal(counts, nodes, i, sign=1)
            del routes[r][i - 1]

    def _removal(self, counts: np.ndarray, nodes: list[int], i: int) -> tuple[int, float]:
        """Return (voxels no frame would see, seconds saved) if node i left the chain."""
        before = self._apply_removal(counts, nodes, i, sign=1)
        touched = np.concatenate(before)
        lost = int(np.count_nonzero(counts[touched] == 0))
        self._apply_removal(counts, nodes, i, sign=-1)
        a, c = nodes[i - 1], nodes[i]
        saved = self.hop(a, c).time_s
        if i + 1 < len(nodes):
            b = nodes[i + 1]
            saved += self.hop(c, b).time_s - self.hop(a, b).time_s
        return lost, saved

    def _apply_removal(self, counts: np.ndarray, nodes: list[int], i: int, sign: int) -> list[np.ndarray]:
        """Take node i's frames (and its hops) out of ``counts`` (sign 1) or put them back (sign -1)."""
        a, c = nodes[i - 1], nodes[i]
        gone = [self.way(a, c), self.views.row(c)]
        came: list[np.ndarray] = []
        if i + 1 < len(nodes):
            b = nodes[i + 1]
            gone.append(self.way(c, b))
            came.append(self.way(a, b))
        for idx in gone:
            counts[idx] -= sign
        for idx in came:
            counts[idx] += sign
        return gone

    def reroute(self, routes: list[list[int]], lo: list[int] | None = None) -> list[list[int]]:
        """Return the same viewpoints in the routes of least makespan over exact hop times; robot r's first
        ``lo[r]`` viewpoints stay its prefix, and the rest are routed on from the prefix's end."""
        lo = lo or [0] * len(routes)
        chosen = sorted(v for r, route in enumerate(routes) for v in route[lo[r]:])
        n = len(chosen)
        cost = np.zeros((n, n))
        for i in range(n):
            for j in range(n):
                if i != j:
                    cost[i, j] = self.hop(chosen[i], chosen[j]).time_s
        ends = [self.chain(r, routes[r])[lo[r]] for r in range(len(routes))]
        spent = [self.route_time(r, routes[r][: lo[r]]) for r in range(len(routes))]
        start_cost = np.array(
            [[spent[r] + self.hop(ends[r], v).time_s for v in chosen] for r in range(len(routes))]
        ).reshape(len(routes), n)
        solved = self._least_makespan(start_cost, cost)
        return [routes[r][: lo[r]] + [chosen[v] for v in tail] for r, tail in enumerate(solved.routes)]

    def _least_makespan(self, start_cost: np.ndarray, cost: np.ndarray) -> Routes:
        """Return the routes of the solver setting; with both, the shorter makespan (the search's on a tie:
        it does not depend on the machine's load)."""
        which = OracleSolver(self.s.solver)
        if which is OracleSolver.BOTH:
            solvers = [RoutingSolver.SEARCH, RoutingSolver.ORTOOLS]
        else:
            solvers = [RoutingSolver(which.value)]
        budget = self.s.solver_time_s
        found = [min_makespan_routes(start_cost, cost, RoutingSettings(time_limit_s=budget, solver=v))
                 for v in solvers]
        return min(found, key=lambda routes: routes.makespan_s)  # min keeps the first of equals

    def plan(self) -> FleetPlan:
        """Return the fastest plan found: the one-stage plan, or the staged one where it reaches 95 %
        sooner at a makespan within ``staged_slack`` of the one-stage plan's."""
        one = self.one_stage()
        if self.s.staged_share <= 0:
            return one
        staged = self.staged(self.s.staged_share)
        floor = one.seen_voxels - self.s.coverage_slack * self.total
        sooner = self.time_to(staged.routes, PLANNED_SHARE) < self.time_to(one.routes, PLANNED_SHARE)
        short = staged.makespan_s <= (1.0 + self.s.staged_slack) * one.makespan_s
        return staged if sooner and short and staged.seen_voxels >= floor else one

    def one_stage(self) -> FleetPlan:
        """Return the least-makespan plan found: insert, route, prune, until the routes stop changing."""
        routes: list[list[int]] = [[] for _ in self.starts]
        rounds = self._rounds(routes, [0] * len(routes), None)
        floor = max(p.seen_voxels for p in rounds) - self.s.coverage_slack * self.total
        fit = [p for p in rounds if p.seen_voxels >= floor]
        return min(fit, key=lambda p: (round(p.makespan_s, 6), -p.seen_voxels))

    def staged(self, share: float) -> FleetPlan:
        """Return the plan that covers ``share`` of the explorable volume first (least makespan), then the
        rest from where each route has got to."""
        routes: list[list[int]] = [[] for _ in self.starts]
        self._rounds(routes, [0] * len(routes), int(math.ceil(share * self.total)))
        self._rounds(routes, [len(r) for r in routes], None)
        return self.fleet_plan(routes)

    def _rounds(self, routes: list[list[int]], lo: list[int], until: int | None) -> list[FleetPlan]:
        """Insert, route, prune and insert again in place (after each robot's first ``lo[r]`` viewpoints,
        until the plan sees ``until`` voxels), until the routes stop changing; return each round's plan."""
        counts = self.counts_of(routes)
        self.add(routes, counts, lo, until)
        rounds = [self.fleet_plan(routes)]
        for _ in range(max(1, self.s.max_rounds)):
            before = [list(r) for r in routes]
            routes[:] = self.reroute(routes, lo)
            counts = self.counts_of(routes)
            self.prune(routes, counts, lo)
            self.add(routes, counts, lo, until)
            rounds.append(self.fleet_plan(routes))
            if routes == before:
                break
        self.rounds.extend(rounds)
        return rounds

    def time_to(self, routes: list[list[int]], share: float) -> float:
        """Return the planned time (s) at which the fleet has seen ``share`` of the explorable volume (a
        hop's way counts when the hop ends); inf if the plan never does."""
        events = []
        for r, route in enumerate(routes):
            nodes, t = self.chain(r, route), 0.0
            for a, b in zip(nodes[:-1], nodes[1:], strict=True):
                t += self.hop(a, b).time_s
                events.append((t, self.way(a, b), self.views.row(b)))
        seen = self.pre.copy()
        need = share * self.total
        if np.count_nonzero(seen) >= need:
            return 0.0
        for t, way, view in sorted(events, key=lambda e: e[0]):
            seen[way] = True
            seen[view] = True
            if np.count_nonzero(seen) >= need:
                return t
        return math.inf

    def table(self, plan: FleetPlan) -> np.ndarray:
        """Return the plan as rows (robot index, x, y, yaw) in visiting order."""
        rows = [(r, *self.cand[v]) for r, route in enumerate(plan.routes) for v in route]
        return np.array(rows, dtype=float).reshape(-1, 4)


# --- the strategy --------------------------------------------------------------------------------------


@register
class Oracle(ExplorationStrategy):
    """The fleet's joint known-world plan, this robot's route of it: viewpoints, each faced at its yaw."""

    name = "oracle"
    Settings = OracleSettings
    coordinator = None
    scan_on_arrival = False
    needs_world = True
    heading_tolerance_rad = TURN_WHILE_DRIVING_RAD  # arcs (thesis-single seed 1: 65.2 -> 55.6 s)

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
        self.start_world = Pose2D(*initial_pose_world)
        self.T_local_world = self.start_world.inverse()
        s = self.settings
        self.spacing_m, self.headings, self.goal_z_m = s.spacing_m, s.headings, s.goal_z_m
        self.route_world: np.ndarray | None = None  # (K, 3): x, y, yaw in the world
        self.next_index = 0
        self.facing = False  # the goal now is the turn to viewpoint next_index's yaw

    def fleet(self) -> tuple[np.ndarray, int]:
        """Return every robot's start (R, 3) and this robot's index among them."""
        own = np.array(self.start_world.as_tuple())
        starts = self.knowledge.fleet_starts()
        if starts is None or len(starts) == 0:
            return own[None, :], 0
        starts = np.asarray(starts, dtype=float)
        d = np.hypot(starts[:, 0] - own[0], starts[:, 1] - own[1])
        if d.min() > START_MATCH_M:
            known = starts[:, :2].tolist()
            raise ValueError(f"oracle: start {own[:2]} is none of the fleet's starts {known}")
        return starts, int(np.argmin(d))

    def cached_plan(self) -> np.ndarray:
        """Return the fleet's plan as rows (robot, x, y, yaw), planned once per world, settings and starts."""
        starts, _ = self.fleet()
        key = ("oracle-plan", TOUR_VERSION, astuple(self.settings), tuple(map(tuple, np.round(starts, 6))))

        def compute() -> np.ndarray:
            planner = OraclePlanner(self.knowledge, starts, self.settings)
            return planner.table(planner.plan())

        return self.knowledge.memo(key, compute)

    def route(self) -> np.ndarray:
        """Return this robot's viewpoints (K, 3) in the world, planning on first use."""
        if self.route_world is None:
            _, me = self.fleet()
            table = self.cached_plan()
            self.route_world = table[table[:, 0] == me, 1:4]
        return self.route_world

    def _local(self, x: float, y: float) -> np.ndarray:
        lx, ly = self.T_local_world.transform_point(x, y)
        return np.array([[lx, ly, self.goal_z_m]])

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return the next goal: the next viewpoint, or a short goal in its yaw's direction once there."""
        route = self.route()
        while self.next_index < len(route):
            x, y, yaw = route[self.next_index]
            if not self.facing:
                return self._local(x, y)
            yaw_local = yaw - self.start_world.yaw
            if abs(wrap_angle(ctx.pose.yaw - yaw_local)) <= self.settings.face_tolerance_rad:
                self._next()
                continue
            p = ctx.pose
            f = self.settings.face_m
            return np.array([[p.x + f * math.cos(yaw_local), p.y + f * math.sin(yaw_local), self.goal_z_m]])
        return np.zeros((0, 3))

    def goal_yaw(self, goal: np.ndarray) -> float | None:
        """Return the yaw (own frame) to turn to at the viewpoint ``goal``; None for a turn goal."""
        route = self.route()
        if self.facing or self.next_index >= len(route):
            return None
        x, y, yaw = route[self.next_index]
        if not np.allclose(np.asarray(goal)[:2], self._local(x, y)[0, :2]):
            return None
        return wrap_angle(yaw - self.start_world.yaw)

    def _next(self) -> None:
        self.next_index += 1
        self.facing = False

    def on_finished(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """At a viewpoint: turn to its yaw next; turned: on to the next viewpoint."""
        if self.facing:
            self._next()
        else:
            self.facing = True

    def on_unreachable(self, goal: np.ndarray, ctx: ExplorationContext) -> None:
        """Skip a viewpoint (or its turn) that the robot's own map gives no path to."""
        self._next()


def nearest_true(mask: np.ndarray, cell: np.ndarray) -> tuple[int, int]:
    """Return the True cell of ``mask`` nearest ``cell``."""
    pts = np.argwhere(mask)
    k = int(np.argmin(((pts - np.asarray(cell)) ** 2).sum(axis=1)))
    return int(pts[k, 0]), int(pts[k, 1])
