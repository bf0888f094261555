"""The control module's look-ahead: what lies in the corridor the robot is about to drive through.

The depth sensor sees nothing closer than its minimum range (0.45 m on a Kinect), so the corridor just ahead
of the robot is never visible at the moment it is entered. Driving into it is safe only if the map already
knows it as free (seen earlier from further away) or the robot's own body has been there. Unknown cells ahead
make the robot back up to look; occupied cells or another robot stop it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from shared.geometry import Pose2D, polyline_projections
from shared.mapping import FREE, OCCUPIED
from shared.mapping.voxel_map import VoxelMap
from shared.planning.count_grid import CountGrid
from shared.robot.obstacle_memory import ObstacleMemory


class Corridor(enum.Enum):
    """What the corridor ahead holds."""

    CLEAR = "clear"
    UNKNOWN = "unknown"
    BLOCKED = "blocked"


class SweptArea:
    """The floor cells the robot's footprint has covered: free by construction, even if never seen."""

    def __init__(self, cell_m: float, radius_m: float) -> None:
        self.grid = CountGrid(cell_m)
        self.cell_m = cell_m
        self._last: tuple[float, float] | None = None
        r = int(math.floor(radius_m / cell_m))
        ij = np.array([(i, j) for i in range(-r, r + 1) for j in range(-r, r + 1)])
        self._disc = ij[(ij**2).sum(axis=1) * cell_m**2 <= radius_m**2]

    def add(self, x: float, y: float) -> None:
        """Mark the footprint at (x, y) as covered (skipped when the robot moved less than half a cell)."""
        if self._last is not None and math.hypot(x - self._last[0], y - self._last[1]) < self.cell_m / 2:
            return
        self._last = (x, y)
        self.grid.increment(self.grid.cells_of(np.array([[x, y]]))[0] + self._disc)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Return a bool mask of which (N, 2) points fall in covered cells."""
        return self.grid.counts_at(xy) > 0

    def block(self, origin_xy: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """Return the covered-cell mask of a grid of ``shape`` with cell [0,0] at ``origin_xy``."""
        return self.grid.block(origin_xy, shape) > 0


def corridor_points(
    pose: Pose2D, direction: int, half_width_m: float, start_m: float, length_m: float, step_m: float = 0.05
) -> np.ndarray:
    """Return (N, 2) sample points covering the corridor ahead (direction +1) or behind (-1) of ``pose``."""
    fwd = np.arange(start_m, max(start_m, length_m) + 1e-9, step_m)
    side = np.linspace(-half_width_m, half_width_m, max(2, int(round(2 * half_width_m / step_m)) + 1))
    F, S = np.meshgrid(fwd * direction, side, indexing="ij")
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return np.stack([(pose.x + F * c - S * s).ravel(), (pose.y + F * s + S * c).ravel()], axis=1)


KNOWN_FREE_SHARE = 0.75  # of a column's band seen free, for the column to count as known free


def _band_shares(
    vmap: VoxelMap, xy: np.ndarray, z_lo_m: float, z_hi_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return, per map column at ``xy``, the share of its band's voxels seen free and whether one is
    occupied."""
    res = vmap.resolution_m
    zs = np.arange(z_lo_m + res / 2, z_hi_m, res)
    pts = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for z in zs])
    st = vmap.states_at(pts).reshape(len(zs), len(xy))
    return np.mean(st == FREE, axis=0), np.any(st == OCCUPIED, axis=0)


def column_states(
    vmap: VoxelMap, xy: np.ndarray, z_lo_m: float, z_hi_m: float, known_fraction: float = KNOWN_FREE_SHARE
) -> tuple[np.ndarray, np.ndarray]:
    """Return (occupied, known-free) bool masks of the map columns at ``xy`` within the height band.

    A column counts as known free only when most of its band is seen free: a box seen from above has free
    voxels over its top, and its unseen sides must not pass for free floor."""
    free_share, occupied = _band_shares(vmap, xy, z_lo_m, z_hi_m)
    return occupied, ~occupied & (free_share >= known_fraction)


def check_corridor(
    vmap: VoxelMap,
    swept: SweptArea,
    memory: ObstacleMemory,
    pts: np.ndarray,
    z_lo_m: float,
    z_hi_m: float,
    unknown_tolerance: float = 0.0,
    face_ring_m: float = 0.0,
    seen_way: SeenWay | None = None,
) -> Corridor:
    """Classify the corridor: BLOCKED if any column is occupied (now or remembered), UNKNOWN if more than
    ``unknown_tolerance`` of it is neither known free nor swept (nor on the fleet's ``seen_way``), else
    CLEAR. A known-free column with a part-seen one ``face_ring_m`` away (see ``beside_part_seen``) counts
    as unknown."""
    if len(pts) == 0:
        return Corridor.CLEAR
    occupied, free = column_states(vmap, pts, z_lo_m, z_hi_m)
    if occupied.any() or memory.obstacle_at(pts).any():
        return Corridor.BLOCKED
    swept_in = swept.contains(pts)
    if seen_way is not None:
        swept_in |= seen_way.contains(pts)  # the fleet has seen it free: as good as floor the body covered
    seen = free & ~swept_in  # known free from the map alone
    if face_ring_m > 0.0 and seen.any():
        free[seen] = ~beside_part_seen(vmap, swept, pts[seen], z_lo_m, z_hi_m, face_ring_m)
    unknown = ~free & ~swept_in
    return Corridor.UNKNOWN if unknown.mean() > unknown_tolerance else Corridor.CLEAR


# The eight neighbours of a column, one step (ring) away: the diagonals reach a voxel's diagonal.
_RING = np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], dtype=float)


def beside_part_seen(
    vmap: VoxelMap,
    swept: SweptArea,
    xy: np.ndarray,
    z_lo_m: float,
    z_hi_m: float,
    ring_m: float,
) -> np.ndarray:
    """Return which of the (N, 2) points have a column ``ring_m`` away (8 neighbours) that is seen only in
    part: some of its band free, less than the known-free share, none occupied, and not swept.

    A voxel that straddles a face no ray ever ended on reads free: the rays that passed its outer part
    cleared it. The inside of a box seen from above stays unknown under a free top, so a free column beside
    such a part-seen one may hold up to a voxel of the box (a robot brushed such a box corner: cluttered-hall
    soak, session 17). A column never seen at all is left out: it is mostly floor not yet looked at, and
    counting it too slowed the robots (session 18)."""
    if len(xy) == 0:
        return np.zeros(0, dtype=bool)
    nb = (xy[None, :, :] + ring_m * _RING[:, None, :]).reshape(-1, 2)
    # Neighbours share columns (the corridor is sampled a voxel apart): look each column up once.
    cells = np.floor(nb / vmap.resolution_m).astype(np.int64)
    cells -= cells.min(axis=0)
    _, first, back = np.unique(cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1], return_index=True,
                               return_inverse=True)
    free_share, occupied = _band_shares(vmap, nb[first], z_lo_m, z_hi_m)
    part_seen = (~occupied & (free_share > 0.0) & (free_share < KNOWN_FREE_SHARE))[back]
    return (part_seen & ~swept.contains(nb)).reshape(len(_RING), len(xy)).any(axis=0)


def robot_in_corridor(
    pose: Pose2D,
    direction: int,
    others: list[tuple[float, float]] | list[np.ndarray],
    length_m: float,
    clearance_m: float,
) -> int | None:
    """Return the index of the nearest other robot whose centre, or any point of its predicted track (an
    (K, 2) array; see neighbours.py), lies within ``clearance_m`` of the corridor ahead (direction +1) or
    behind (-1), None if there is none."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    best, best_ahead = None, math.inf
    for k, track in enumerate(others):
        pts = np.asarray(track, dtype=float).reshape(-1, 2)
        dx, dy = pts[:, 0] - pose.x, pts[:, 1] - pose.y
        ahead, side = (dx * c + dy * s) * direction, -dx * s + dy * c
        inside = (ahead > 0.0) & (ahead < length_m + clearance_m) & (np.abs(side) < clearance_m)
        if inside.any() and float(ahead[inside].min()) < best_ahead:
            best, best_ahead = k, float(ahead[inside].min())
    return best


def robot_too_close(
    pose: Pose2D, direction: int, others: list[tuple[float, float]], bubble_m: float, toward_cos: float
) -> int | None:
    """Return the index of the nearest other robot whose centre is within ``bubble_m`` and lies toward the
    motion (ahead for direction +1, behind for -1: the cosine of its bearing off that axis above
    ``toward_cos``), None if there is none. Driving on would close in on it, whatever the path's curve."""
    c, s = math.cos(pose.yaw) * direction, math.sin(pose.yaw) * direction
    best, best_d = None, math.inf
    for k, (x, y) in enumerate(others):
        dx, dy = x - pose.x, y - pose.y
        d = math.hypot(dx, dy)
        if 1e-9 < d < bubble_m and (dx * c + dy * s) / d > toward_cos and d < best_d:
            best, best_d = k, d
    return best


@dataclass(frozen=True)
class CorridorSettings:
    """The corridor a body sweeps, relative to its radius; metres."""

    side_margin_m: float = 0.02  # half-width beyond the radius: a little slack on either side
    start_inset_m: float = 0.05  # it begins this far inside the body's front edge, leaving no gap
    # A known-free column this many voxels from a part-seen one counts as unknown (``beside_part_seen``).
    face_ring_voxels: int = 1


class SeenWay:
    """A way (polyline, (N, 2) m) that the fleet's merged map knows free to ``half_width_m`` either side:
    the server plans a goal's way over floor that some robot has seen (shared/coordination/goal_routes.py).
    The robot's own map may not know that floor; the look-ahead takes it as seen."""

    def __init__(self, points: np.ndarray, half_width_m: float) -> None:
        self.points = np.asarray(points, dtype=float).reshape(-1, 2)
        self.half_width_m = half_width_m

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Return a bool mask of which (M, 2) points lie within the half-width of the way."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if len(self.points) == 0 or len(xy) == 0:
            return np.zeros(len(xy), dtype=bool)
        if len(self.points) == 1:
            return np.hypot(*(xy - self.points[0]).T) <= self.half_width_m
        return polyline_projections(self.points, xy)[1].min(axis=1) <= self.half_width_m


class CorridorProbe:
    """The corridor ahead of (or behind) a body of ``radius_m``, sampled and classified on the robot's
    voxel map, swept floor and obstacle memory within the height band ``band_m`` (lo, hi), and on the way
    the fleet has seen free to the goal being followed (``seen_way``), if there is one."""

    def __init__(
        self,
        vmap: VoxelMap,
        swept: SweptArea,
        memory: ObstacleMemory,
        band_m: tuple[float, float],
        radius_m: float,
        settings: CorridorSettings = CorridorSettings(),
    ) -> None:
        self.vmap, self.swept, self.memory = vmap, swept, memory
        self.band_m = band_m
        self.radius_m = radius_m
        self.settings = settings
        self.seen_way: SeenWay | None = None

    def see_way(self, points: np.ndarray | None) -> None:
        """Take ``points`` (N, 2) as the way the fleet has seen free, as wide as the corridor; None: none."""
        half = self.radius_m + self.settings.side_margin_m
        self.seen_way = None if points is None else SeenWay(points, half)

    def points(self, pose: Pose2D, direction: int, length_m: float) -> np.ndarray:
        """Return sample points of the corridor out to ``length_m`` from the body's centre."""
        r, s = self.radius_m, self.settings
        return corridor_points(pose, direction, r + s.side_margin_m, r - s.start_inset_m, length_m)

    def state(self, pts: np.ndarray) -> Corridor:
        """Classify the corridor sampled by ``pts``."""
        ring_m = self.settings.face_ring_voxels * self.vmap.resolution_m
        return check_corridor(
            self.vmap, self.swept, self.memory, pts, self.band_m[0], self.band_m[1], face_ring_m=ring_m,
            seen_way=self.seen_way,
        )

    def is_clear(self, pose: Pose2D, direction: int, travel_m: float) -> bool:
        """Return True when the straight corridor the body sweeps moving ``travel_m`` is known free."""
        return self.state(self.points(pose, direction, self.radius_m + travel_m)) is Corridor.CLEAR
