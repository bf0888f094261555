"""The server's registrar (issue 15): robots that join from unknown poses are placed by registering their
own maps, checked, and taken out again when they stop agreeing.

It keeps, per robot, every cloud frame (its own frame) and an occupancy map of them (own frame): the 2D
cells occupied in the walls' band are what it registers. Being an occupancy map, it forgets what moved
(another robot driving past is seen, then seen through): a robot that does not know where the others are
cannot cut them out of its frames.
A robot whose frame is unknown is tried once its cells are enough structure, and again as they grow; it is
placed when a verified registration (shared/registration/planar.py) connects it to the root, directly
against the placed robots' cells (the merged map's structure) or through other unplaced robots (the pose
graph of pairwise registrations). Robots also see each other: a robot-sized body in one robot's frame,
paired with the other robot's own position at that time, gives point pairs whose rigid transform seeds the
map check (shared/registration/sighting.py); the maps must still fit, but the sightings settle what the
map alone leaves ambiguous (robots side by side in a plain room). Each placed robot is re-checked against
the others as the maps grow; a transform that no longer agrees is withdrawn, and the robot is registered
again. The server core merges a placed robot's kept frames, and rebuilds its map from the kept frames after
a withdrawal.
"""

from __future__ import annotations

import logging
import math
import zlib
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum

import numpy as np
from scipy.ndimage import binary_erosion
from scipy.spatial import cKDTree

from shared.geometry import Pose2D
from shared.mapping import FREE, OCCUPIED
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame
from shared.registration.planar import (
    Registration,
    RegistrationSettings,
    Verdict,
    check_seeded,
    fit_at,
    pose_distance,
    register_planar,
    transform_xy,
    verify_fit,
    wrong_side_share,
)
from shared.registration.pose_graph import Edge, PoseGraphSettings, place
from shared.registration.sighting import SightingSettings, detect_bodies, spread_m, transform_hypotheses
from shared.server.joint_sightings import JointSearchSettings, agreed_placements

log = logging.getLogger("octofleet.registrar")
MAX_ATTEMPTS_KEPT = 2000  # the record of attempts (status, bench) keeps the latest
# A sighting pair's kind (Registrar.sighting_pairs): SEEN_BY_PLACED or SEEN_BY_IT, plus KINDS times the
# index of the placed robot it pairs with.
SEEN_BY_PLACED, SEEN_BY_IT, KINDS = 0, 1, 2


class MergeState(StrEnum):
    """A robot's standing in the merged map; the values are the wire and dashboard strings."""

    KNOWN = "known"  # placed from its known initial pose (the root, or a surveyed start)
    UNMERGED = "unmerged"  # not placed yet: it explores alone
    MERGED = "merged"  # placed by a verified registration
    WITHDRAWN = "withdrawn"  # its transform was withdrawn; it is being registered again


@dataclass(frozen=True)
class RegistrarSettings:
    """When to try, re-try and re-check; times in sim seconds, lengths in metres, angles in degrees."""

    registration: RegistrationSettings = RegistrationSettings()
    graph: PoseGraphSettings = PoseGraphSettings()
    retry_period_s: float = 3.0  # a refused robot is tried again no sooner than this ...
    retry_growth: float = 1.05  # ... and once its cells grew by this factor (new structure, new evidence)
    retry_anyway_s: float = 15.0  # ... or this long after the last try, grown or not
    check_period_s: float = 4.0  # a placed robot's transform is re-checked this often
    # A re-check that moves the transform farther than this, or turns it more than that, withdraws it if it
    # no longer fits as it is (a slide to a slightly better fit as the maps drift is no evidence) ...
    withdraw_m: float = 0.15
    withdraw_deg: float = 3.0
    # ... and so does one whose fit is clearly poor: more of this share of the overlap on the others' free
    # space, an inlier RMSE above the registration's limit times withdraw_rmse_factor, or a fitness below
    # its limit times withdraw_fitness_factor. Hysteresis: acceptance asks for 5 %, 3 cm and 0.6. Right
    # transforms (1-2 cm and 0.1-1 deg off) were withdrawn at 5.5 % (office, 2 robots, seed 2, 383 s) and
    # at 3.05 cm (seed 3, 529 s), and seed 3 was never merged again; at 10.4 % and 10.7 % on
    # cluttered-hall (2 robots seed 1, 174 s; 3 robots seed 5, 149 s: 1.5-2.5 cm off, merged again only
    # 160-185 s later), with fitness 0.71-0.72.
    withdraw_conflict_share: float = 0.15
    withdraw_overlap_share: float = 0.5  # a slid transform as it is keeps under this share of the re-fit's
    withdraw_rmse_factor: float = 1.5
    withdraw_fitness_factor: float = 0.8
    view_step_m: float = 0.1  # a sensor position is kept (viewpoint, trajectory) every this far
    # Agreement as the map grows: a verified registration is a candidate; the next one, on a grown map, must
    # land within this of it before the robot is placed.
    confirm_m: float = 0.05
    confirm_deg: float = 1.0
    # Cells within this of a placed robot's path are a robot's body seen by another (it drove there): they
    # are left out of the target.
    path_clear_m: float = 0.25  # the body's radius (0.18 m) and a cell
    # Two robots are never in one place at one time: a transform that puts this robot's path within this of
    # a placed robot's at the same sim time (within ``same_time_s``) is impossible, however well it fits.
    min_separation_m: float = 0.3  # two bodies of 0.18 m radius, less the SLAM noise
    same_time_s: float = 0.25
    max_frames_kept: int = 50_000  # per robot (the rebuild's input): ~2.8 h at 5 Hz
    max_pairwise_robots: int = 4  # unplaced robots registered pairwise with each other (the pose graph)
    sightings: SightingSettings | None = SightingSettings()  # None: the maps alone
    max_sightings_kept: int = 2000  # per robot, the newest
    # The map check refines the sightings' transform; one it moves farther than this is refused (the
    # sightings' own error: ~1 cm and 1-2 deg on thesis-multi at 15 s).
    sighting_agree_m: float = 0.2
    sighting_agree_deg: float = 4.0
    # The structure the map check asks of a sightings' transform: half the maps' own floors (250 cells to
    # try, 300 shared), since the sightings are evidence of their own and need no confirming second fit;
    # fitness, RMSE and free-space conflicts still hold. Robots that start side by side see each other in
    # their start-up spins, and must be placed before they drive off into each other (thesis-multi: in
    # contact 9 s after the start, when the maps first held 250 cells).
    sighting_min_cells: int = 120
    sighting_min_overlap_cells: int = 120
    joint: JointSearchSettings = JointSearchSettings()  # several unplaced robots placed together
    # A sightings' transform with more of this share of its overlap on the others' free floor is refuted
    # in that search (a candidate no more; the acceptance asks for 5 %).
    sighting_refute_conflict_share: float = 0.10
    # Walls seen from their far side (shared/registration/planar.py: wrong_side_share): a transform with
    # more than this share of the floor beside its agreeing walls unseen by the others is refused, and a
    # placed one withdrawn above the second (hysteresis); fewer than min_wrong_side_cells such cells say
    # nothing. Right transforms: 0-0.11 on thesis-multi, 0.12-0.42 in the office (thin inner walls, seen
    # from both sides by robots in neighbouring rooms); an arena's east wall laid on its west wall: 1.0.
    max_wrong_side_share: float = 0.6
    withdraw_wrong_side_share: float = 0.75
    min_wrong_side_cells: int = 20
    # A robot's sightings count once every unplaced robot has sent this many frames: a body seen may be one
    # that has not spoken yet (2 s at the sensor's 5 Hz).
    joint_min_frames: int = 10


class PathLog:
    """A robot's (sim s, x, y) own-frame positions, one per frame, append-only; read as an array without a
    copy (the merge looks positions up for every frame, and a list converted each time grew with the run)."""

    def __init__(self) -> None:
        self._buf = np.zeros((64, 3))
        self._n = 0

    def append(self, stamp_s: float, x: float, y: float) -> None:
        """Add one position, doubling the buffer when it is full."""
        if self._n == len(self._buf):
            self._buf = np.concatenate([self._buf, np.zeros_like(self._buf)])
        self._buf[self._n] = (stamp_s, x, y)
        self._n += 1

    def array(self) -> np.ndarray:
        """Return the (N, 3) positions so far (a view: read it, do not keep it past the next append)."""
        return self._buf[: self._n]

    def __len__(self) -> int:
        return self._n


@dataclass
class RobotMaps:
    """What the registrar keeps of one robot: frames, band cells and viewpoints (own frame), its state."""

    name: str
    state: MergeState
    T_root: Pose2D | None = None  # None until placed
    frames: list[CloudFrame] = field(default_factory=list)
    map: VoxelMap | None = None  # own frame, at the registration's cell size
    views: list[tuple[float, float]] = field(default_factory=list)
    accepted_at_s: float | None = None
    withdrawn: int = 0
    attempts: int = 0
    last_try_s: float = -math.inf
    last_try_cells: int = 0
    last_check_s: float = -math.inf
    last_verdict: str = ""
    candidate: Pose2D | None = None  # a verified registration waiting for a confirming one
    path: PathLog = field(default_factory=PathLog)  # (sim s, x, y) own frame, per frame
    sightings: deque = field(default_factory=deque)  # (sim s, x, y) own frame: robot-sized bodies it saw
    frames_dropped: int = 0
    _cells: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    _free: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    _cells_scan: int = -1

    @property
    def placed(self) -> bool:
        """Return True when the robot's frames belong in the merged map."""
        return self.T_root is not None

    def cells(self, band_lo_m: float, band_hi_m: float) -> np.ndarray:
        """Return the (K, 2) centres of the cells occupied in the height band, own frame (cached per scan)."""
        if self.map is None:
            return self._cells
        if self.map.scan_count != self._cells_scan:
            (lo, hi), res = self.map.extent(), self.map.resolution_m
            if hi[0] > lo[0] and hi[1] > lo[1]:
                grid, corner = self.map.project_2d(band_lo_m, band_hi_m, (lo[0] * res, lo[1] * res),
                                                   (hi[0] * res, hi[1] * res))
                self._cells = corner + (np.argwhere(grid == OCCUPIED) + 0.5) * res
                # Free-space evidence is the seen-through floor, not its edge: a free cell counts when its
                # 8 neighbours are free too. At a surface, grazing rays erode the map (OctoMap semantics):
                # a box corner or a sphere's side seen free by one robot and as a wall by the other
                # counted 7.5 % of the overlap against a right transform (thesis-multi seed 2, 129 s).
                interior = binary_erosion(grid == FREE, structure=np.ones((3, 3), dtype=bool))
                self._free = corner + (np.argwhere(interior) + 0.5) * res
            self._cells_scan = self.map.scan_count
        return self._cells

    def free(self, band_lo_m: float, band_hi_m: float) -> np.ndarray:
        """Return the (K, 2) centres of the cells seen free in the band (none occupied), own frame."""
        self.cells(band_lo_m, band_hi_m)
        return self._free


@dataclass
class RegistrarEvents:
    """What one step changed: robots placed and robots withdrawn."""

    accepted: list[str] = field(default_factory=list)
    withdrawn: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Attempt:
    """One registration attempt, for the record (bench and status)."""

    robot: str
    against: str
    sim_s: float
    verdict: str
    wall_ms: float


def no_stopwatch() -> float:
    """Return 0 (shared/ reads no clock; the service may pass one to time the attempts)."""
    return 0.0


class Registrar:
    """Places robots of unknown frames by registration and watches the placed ones.

    Size: intake, the merged structure (cells, free cells), the step (try, confirm, rule out collisions,
    pairwise, place, re-check, withdraw) and the status: one lifecycle over one set of per-robot maps; the
    registration itself and the pose graph live in shared/registration/."""

    def __init__(self, settings: RegistrarSettings = RegistrarSettings(),
                 stopwatch: Callable[[], float] = no_stopwatch) -> None:
        self.s = settings
        self.stopwatch = stopwatch
        self.robots: dict[str, RobotMaps] = {}
        self.root: str | None = None
        self.pair_edges: dict[tuple[str, str], Edge] = {}
        self.pair_candidates: dict[tuple[str, str], Pose2D] = {}
        self.attempts: deque[Attempt] = deque(maxlen=MAX_ATTEMPTS_KEPT)
        self.withdrawals_total = 0
        self.joint_exhausted = 0  # sighting searches that ran out of states (nothing placed by them)
        self._sightings_signature: tuple = ()

    # --- intake -----------------------------------------------------------------------------------------

    def add_robot(self, name: str, T_root: Pose2D | None, root: bool = False) -> RobotMaps:
        """Register a robot: placed at ``T_root`` when its frame is known, else unmerged."""
        rec = self.robots.get(name)
        if rec is None:
            state = MergeState.KNOWN if T_root is not None else MergeState.UNMERGED
            rec = self.robots[name] = RobotMaps(name, state, T_root)
        if root:
            self.root = name
        return rec

    def set_known(self, name: str, T_root: Pose2D) -> None:
        """Place a robot whose frame became known (the root's initial pose arrived)."""
        rec = self.robots[name]
        rec.T_root, rec.state = T_root, MergeState.KNOWN

    def remove_robot(self, name: str) -> None:
        """Forget a robot that left (its merged frames stay in the map)."""
        self.robots.pop(name, None)
        self.pair_edges = {k: e for k, e in self.pair_edges.items() if name not in k}

    def on_frame(self, frame: CloudFrame) -> None:
        """Keep one frame of a known robot and add its band cells and viewpoint."""
        rec = self.robots.get(frame.robot)
        if rec is None:
            return
        if len(rec.frames) >= self.s.max_frames_kept:
            rec.frames_dropped += 1  # counted: a rebuild would miss it
        else:
            rec.frames.append(frame)
        rec.path.append(float(frame.stamp_s), float(frame.pose.x), float(frame.pose.y))
        if rec.map is None:
            rec.map = VoxelMap(resolution_m=self.s.registration.cell_m)
        rec.map.insert_scan(np.asarray(frame.origin, dtype=float), frame.hits, frame.ends)
        self._sight(rec, frame)
        o = (float(frame.origin[0]), float(frame.origin[1]))
        last = rec.views[-1] if rec.views else None
        if last is None or math.hypot(o[0] - last[0], o[1] - last[1]) >= self.s.view_step_m:
            rec.views.append(o)

    def _sight(self, rec: RobotMaps, frame: CloudFrame) -> None:
        """Keep the bodies this frame saw, while some robot is unplaced (they place it)."""
        if self.s.sightings is None or all(r.placed for r in self.robots.values()):
            return
        for x, y in detect_bodies(frame.origin, frame.hits, self.s.sightings):
            rec.sightings.append((float(frame.stamp_s), float(x), float(y)))
        while len(rec.sightings) > self.s.max_sightings_kept:
            rec.sightings.popleft()

    def _cells(self, rec: RobotMaps) -> np.ndarray:
        """Return a robot's occupied band cells (own frame)."""
        r = self.s.registration
        return rec.cells(r.band_lo_m, r.band_hi_m)

    def _free(self, rec: RobotMaps) -> np.ndarray:
        """Return a robot's free band cells (own frame)."""
        r = self.s.registration
        return rec.free(r.band_lo_m, r.band_hi_m)

    def placed_free(self, exclude: str | None = None) -> np.ndarray:
        """Return the placed robots' free cells in the root frame (all but ``exclude``)."""
        cm = self.s.registration.cell_m
        parts = [np.zeros((0, 2))] + [transform_xy(r.T_root, self._free(r))
                                      for n, r in sorted(self.robots.items()) if r.placed and n != exclude]
        return (np.unique(np.floor(np.concatenate(parts) / cm).astype(np.int64), axis=0) + 0.5) * cm

    # --- the merged structure -----------------------------------------------------------------------------

    def placed_cells(self, exclude: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Return the placed robots' cells and viewpoints in the root frame (all but ``exclude``)."""
        cm = self.s.registration.cell_m
        cells, views = [np.zeros((0, 2))], [np.zeros((0, 2))]
        for n in sorted(self.robots):
            rec = self.robots[n]
            if rec.placed and n != exclude:
                cells.append(transform_xy(rec.T_root, self._cells(rec)))
                if rec.views:
                    views.append(transform_xy(rec.T_root, np.asarray(rec.views)))
        c, v = np.concatenate(cells), np.concatenate(views)
        if len(c):
            c = (np.unique(np.floor(c / cm).astype(np.int64), axis=0) + 0.5) * cm
        return self._off_paths(c, v), v

    # --- the step -------------------------------------------------------------------------------------

    def step(self, now_s: float) -> RegistrarEvents:
        """Re-check the placed robots that are due, then try the unplaced ones: by their sightings when new
        ones came in, by their maps when due."""
        ev = RegistrarEvents()
        for n in sorted(self.robots):
            rec = self.robots[n]
            due_check = rec.state is MergeState.MERGED and now_s - rec.last_check_s >= self.s.check_period_s
            if due_check and not self._still_agrees(rec, now_s):
                self._withdraw(rec, now_s)
                ev.withdrawn.append(n)
        due = [n for n in sorted(self.robots) if self._due(self.robots[n], now_s)]
        root = self.robots.get(self.root) if self.root is not None else None
        if root is None or not root.placed or all(r.placed for r in self.robots.values()):
            return ev
        target, tviews = self.placed_cells()
        tfree = self.placed_free()
        edges = self._by_sightings(target, tviews, now_s, tfree)
        due = [d for d in due if d not in {e.b for e in edges}]
        for n in due:
            rec = self.robots[n]
            rec.last_try_s, rec.last_try_cells = now_s, len(self._cells(rec))
            reg = self._register(rec, target, tviews, "merged", now_s, tfree, in_root=True)
            if self._confirmed(rec, reg, target, tfree):
                edges.append(Edge(self.root, n, reg.fit.transform, float(reg.fit.inliers)))
        edges += self._pairwise(now_s)
        self._place(edges, now_s, ev)
        return ev

    def _due(self, rec: RobotMaps, now_s: float) -> bool:
        """Return True when an unplaced robot has enough new structure and time since its last try."""
        return (
            not rec.placed
            and len(self._cells(rec)) >= self.s.registration.min_source_cells
            and now_s - rec.last_try_s >= self.s.retry_period_s
            and (len(self._cells(rec)) >= self.s.retry_growth * rec.last_try_cells
                 or now_s - rec.last_try_s >= self.s.retry_anyway_s)
        )

    def _register(self, rec: RobotMaps, target: np.ndarray, tviews: np.ndarray | None, against: str,
                  now_s: float, tfree: np.ndarray | None = None, in_root: bool = False) -> Registration:
        """Run one registration of ``rec``'s cells against ``target`` and record it."""
        rec.attempts += 1
        seed = zlib.crc32(f"{rec.name}/{against}/{rec.attempts}".encode())
        t0 = self.stopwatch()
        reg = register_planar(self._cells(rec), target, self.s.registration, seed,
                              np.asarray(rec.views) if rec.views else None, tviews, tfree,
                              (lambda T: not self.collides(rec, T)) if in_root else None)
        wall_ms = (self.stopwatch() - t0) * 1e3
        self.attempts.append(Attempt(rec.name, against, now_s, reg.verdict.value, wall_ms))
        rec.last_verdict = reg.verdict.value
        if reg.verdict not in (Verdict.TOO_LITTLE_STRUCTURE, Verdict.SMALL_OVERLAP):
            log.info("registration %s vs %s at %.1f s: %s %s", rec.name, against, now_s, reg.verdict.value,
                     reg.detail)
        return reg

    def placements(self) -> dict[str, Pose2D]:
        """Return the placed robots' transforms (own frame to root frame)."""
        return {n: r.T_root for n, r in sorted(self.robots.items()) if r.placed}

    def placed_at(self, stamp_s: float, exclude: str) -> list[tuple[float, float]] | None:
        """Return the root-frame positions of the placed robots but ``exclude`` at sim time ``stamp_s`` (from
        the poses their frames carried), None when one has no frame within ``same_time_s`` of it."""
        out = []
        for n, T in self.placements().items():
            if n == exclude:
                continue
            at, ok = self._positions_at(self.robots[n], np.array([stamp_s]))
            if not ok[0]:
                return None
            out.append(T.transform_point(float(at[0, 0]), float(at[0, 1])))
        return out

    def sighting_pairs(self, rec: RobotMaps, placed: Mapping[str, Pose2D] | None = None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the point pairs (``rec``'s own frame, root frame) of the sightings between ``rec`` and the
        robots ``placed`` (default: the placed ones), and their kind: SEEN_BY_PLACED (a placed robot saw a
        body where ``rec`` was; a body where another placed robot stood is that one, and left out) or
        SEEN_BY_IT (``rec`` saw one where a placed robot was), plus KINDS times the placed robot's index."""
        placed = self.placements() if placed is None else placed
        src, dst, kind = [np.zeros((0, 2))], [np.zeros((0, 2))], [np.zeros(0, dtype=int)]
        mine = np.asarray(rec.sightings, dtype=float).reshape(-1, 3)
        for i, (n, T) in enumerate(sorted(placed.items())):
            other = self.robots.get(n)
            if n == rec.name or other is None:
                continue
            theirs = np.asarray(other.sightings, dtype=float).reshape(-1, 3)
            seen = transform_xy(T, theirs[:, 1:])
            at, ok = self._positions_at(rec, theirs[:, 0])
            ok &= ~self._at_placed_robot(theirs[:, 0], seen, n, placed)
            src.append(at[ok])
            dst.append(seen[ok])
            kind.append(np.full(int(ok.sum()), SEEN_BY_PLACED + KINDS * i))
            at, ok = self._positions_at(other, mine[:, 0])
            src.append(mine[ok, 1:])
            dst.append(transform_xy(T, at[ok]))
            kind.append(np.full(int(ok.sum()), SEEN_BY_IT + KINDS * i))
        return np.concatenate(src), np.concatenate(dst), np.concatenate(kind)

    def _at_placed_robot(self, stamps: np.ndarray, xy_root: np.ndarray, exclude: str,
                         placed: Mapping[str, Pose2D]) -> np.ndarray:
        """Return which root-frame points lay within ``min_separation_m`` of a robot ``placed`` (not
        ``exclude``) at their stamps."""
        out = np.zeros(len(stamps), dtype=bool)
        for n, T in sorted(placed.items()):
            other = self.robots.get(n)
            if n == exclude or other is None:
                continue
            at, ok = self._positions_at(other, stamps)
            near = np.hypot(*(transform_xy(T, at) - xy_root).T) < self.s.min_separation_m
            out |= ok & near
        return out

    def _positions_at(self, rec: RobotMaps, stamps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return ``rec``'s own positions nearest to ``stamps`` and which lie within ``same_time_s``."""
        if not rec.path or not len(stamps):
            return np.zeros((len(stamps), 2)), np.zeros(len(stamps), dtype=bool)
        path = rec.path.array()
        j = np.clip(np.searchsorted(path[:, 0], stamps), 1, max(len(path) - 1, 1))
        if len(path) == 1:
            j = np.zeros(len(stamps), dtype=int)
        else:
            j = np.where(np.abs(path[j - 1, 0] - stamps) < np.abs(path[j, 0] - stamps), j - 1, j)
        return path[j, 1:], np.abs(path[j, 0] - stamps) <= self.s.same_time_s

    def _by_sightings(self, target: np.ndarray, tviews: np.ndarray, now_s: float,
                      tfree: np.ndarray) -> list[Edge]:
        """Return the edges of the robots that the sightings place (shared/server/joint_sightings.py): every
        most complete interpretation of them puts the robot at one transform, and the maps verify it. Run
        when sightings came in; a verified one places the robot at once (two independent fits)."""
        if self.s.sightings is None:
            return []
        unplaced = [n for n, r in sorted(self.robots.items()) if not r.placed]
        signature = tuple((n, len(r.sightings), r.placed) for n, r in sorted(self.robots.items()))
        if signature == self._sightings_signature or any(
                len(self.robots[n].path) < self.s.joint_min_frames for n in unplaced):
            return []  # nothing new; or a robot too new to tell whether a body seen is it
        self._sightings_signature = signature
        checked: dict[tuple, Registration] = {}
        hypotheses: dict[tuple, list[Pose2D]] = {}

        def candidates(n: str, state: Mapping[str, Pose2D]) -> list[Pose2D]:
            key = (n, frozenset((k, v.as_tuple()) for k, v in state.items()))
            if key not in hypotheses:
                hypotheses[key] = self._sighting_candidates(self.robots[n], state, target, tviews, tfree,
                                                            now_s, checked)
            return hypotheses[key]

        found = agreed_placements(self.placements(), unplaced, candidates, self.s.joint)
        if found.exhausted:
            self.joint_exhausted += 1
            log.info("sightings: the joint search ran out at %d states (%s unplaced)", found.states,
                     ", ".join(unplaced))
        edges = []
        for n, T in sorted(found.placements.items()):
            reg = checked[(n, T.as_tuple())]
            if reg.accepted and len(self._cells(self.robots[n])) >= self.s.sighting_min_cells:
                edges.append(Edge(self.root, n, reg.fit.transform, float(reg.fit.inliers)))
        return edges

    def _sighting_candidates(self, rec: RobotMaps, state: Mapping[str, Pose2D], target: np.ndarray,
                             tviews: np.ndarray, tfree: np.ndarray, now_s: float,
                             checked: dict[tuple, Registration]) -> list[Pose2D]:
        """Return the transforms that ``rec``'s sightings with the robots of ``state`` give, which put it on
        none of them at one time and which the maps do not refute (too little structure to tell keeps a
        transform in: the robot it would put elsewhere may be the one that body was)."""
        src, dst, kind = self.sighting_pairs(rec, state)
        if not len(src):
            return []
        seed = zlib.crc32(f"{rec.name}/sightings/{len(src)}".encode())
        found = transform_hypotheses(src, dst, self.s.sightings, seed)
        moved = [self._moved_as_seen(src, dst, kind, inl) for _, inl in found]
        if any(moved):
            found = [f for f, m in zip(found, moved, strict=True) if m]
        out = []
        for T, inliers in found:
            if self.collides(rec, T, state):
                continue
            key = (rec.name, T.as_tuple())
            if key not in checked:
                checked[key] = self._check_sighting(rec, T, int(inliers.sum()), target, tviews, tfree, now_s)
            if not self._refuted(checked[key]):
                out.append(T)
        return out

    def _moved_as_seen(self, src: np.ndarray, dst: np.ndarray, kind: np.ndarray, inliers: np.ndarray) -> bool:
        """Return True when a transform's pairs show a body moving as the robot it is taken for did (over
        ``min_spread_m``): a body seen to follow a robot's own path is that robot, and a transform that fits
        only bodies at rest yields to one that fits it (robots at rest in a row fit "ahead" and "behind")."""
        need = self.s.sightings.min_spread_m
        if spread_m(src[inliers & (kind % KINDS == SEEN_BY_PLACED)]) >= need:
            return True  # bodies seen where the robot went
        # The robot saw a body go where one robot went (the spread of two robots' places is no motion).
        return any(spread_m(dst[inliers & (kind == k)]) >= need
                   for k in np.unique(kind[kind % KINDS == SEEN_BY_IT]))

    def _refuted(self, reg: Registration) -> bool:
        """Return True when the maps rule a sightings' transform out: they pull away from it, or it fits as
        poorly as a withdrawn one, on enough shared structure to say so."""
        if reg.verdict is Verdict.DISAGREE:
            return True  # (a wall seen from its far side only vetoes: refuting truths would leave the rest)
        if reg.fit is None:
            return False
        judge = replace(self.withdraw_settings(), min_overlap_cells=self.s.sighting_min_overlap_cells,
                        min_constraint=0.0, max_conflict_share=self.s.sighting_refute_conflict_share)
        # Cells on the others' seen-free floor refute it even where the walls barely overlap (a robot
        # turned round puts the wall behind it on the floor ahead: 100 such cells, 0 shared, thesis-multi).
        floor = judge.max_conflict_share * max(reg.fit.overlap_cells, judge.min_overlap_cells)
        return reg.fit.conflicts > floor or verify_fit(reg.fit, judge) is Verdict.POOR_FIT

    def _check_sighting(self, rec: RobotMaps, T: Pose2D, support: int, target: np.ndarray,
                        tviews: np.ndarray, tfree: np.ndarray, now_s: float) -> Registration:
        """Return the map check of a transform that ``support`` sighting pairs give, and record it."""
        rec.attempts += 1
        r = self.s.registration
        t0 = self.stopwatch()
        if len(target) < self.s.sighting_min_cells:
            reg = Registration(Verdict.TOO_LITTLE_STRUCTURE)
        else:
            # Each map holds the other robot's body where it stood (neither could cut it out): cells on
            # either path, as the sightings place them, are bodies, not structure.
            own_path = transform_xy(T, np.asarray(rec.views, dtype=float).reshape(-1, 2))
            source = self._off_paths(self._cells(rec), transform_xy(T.inverse(), tviews))
            fit = check_seeded(source, self._off_paths(target, own_path), T, r, tviews, tfree)
            moved_m, moved_deg = pose_distance(fit.transform, T)
            # The sightings fix the translation the walls may leave free (check_seeded keeps theirs there),
            # and the RMSE may reach the re-check's limit: start-up maps of walls 3-4 m off fit to ~3.1 cm
            # (thesis-multi seed 2 at 4 s: fitness 0.91, 3 cm from the truth).
            seeded = replace(r, min_overlap_cells=self.s.sighting_min_overlap_cells, min_constraint=0.0,
                             max_rmse_m=r.max_rmse_m * self.s.withdraw_rmse_factor)
            verdict = verify_fit(fit, seeded)
            if moved_m > self.s.sighting_agree_m or moved_deg > self.s.sighting_agree_deg:
                verdict = Verdict.DISAGREE  # the maps pull away from what the sightings say
            elif self.wrong_side(rec, fit.transform, target, tfree) > self.s.max_wrong_side_share:
                verdict = Verdict.WRONG_SIDE
            reg = Registration(verdict, fit, 0.0, f"{support} sighting pairs, {fit}")
        wall_ms = (self.stopwatch() - t0) * 1e3
        self.attempts.append(Attempt(rec.name, "sightings", now_s, reg.verdict.value, wall_ms))
        rec.last_verdict = reg.verdict.value
        log.info("registration %s by %d sighting pairs at %.1f s: %s %s", rec.name, support, now_s,
                 reg.verdict.value, reg.detail)
        return reg

    def collides(self, rec: RobotMaps, T_root: Pose2D, placed: Mapping[str, Pose2D] | None = None) -> str:
        """Return the robot ``placed`` (default: the placed ones) that ``rec``'s path, placed by ``T_root``,
        meets at one time ("" if none): such a transform is impossible."""
        if not rec.path:
            return ""
        placed = self.placements() if placed is None else placed
        mine = rec.path.array()
        mine_xy = transform_xy(T_root, mine[:, 1:])
        for n, T_other in sorted(placed.items()):
            other = self.robots.get(n)
            if n == rec.name or other is None or not other.path:
                continue
            at, same = self._positions_at(other, mine[:, 0])
            near = np.hypot(*(mine_xy - transform_xy(T_other, at)).T) < self.s.min_separation_m
            if np.any(same & near):
                return n
        return ""

    def wrong_side(self, rec: RobotMaps, T_root: Pose2D, target: np.ndarray, tfree: np.ndarray) -> float:
        """Return the share of ``rec``'s cells agreeing with ``target`` (root frame) that ``rec``, placed by
        ``T_root``, saw from the side of the wall the others did not: its free floor beside them lies where
        theirs (``tfree``) does not (0 with too few cells to say)."""
        share, n = wrong_side_share(self._cells(rec), self._free(rec), target, tfree, T_root,
                                    self.s.registration)
        return share if n >= self.s.min_wrong_side_cells else 0.0

    def _confirmed(self, rec: RobotMaps, reg: Registration, target: np.ndarray, tfree: np.ndarray) -> bool:
        """Return True when a verified registration agrees with the previous one (on a smaller map) and puts
        the robot nowhere another robot was at the same time; keep it as the candidate (refusals clear it)."""
        if reg.accepted:
            hit = self.collides(rec, reg.fit.transform)
            if hit:
                log.info("registration %s: refused, it would put %s on %s's path", rec.name, rec.name, hit)
                rec.last_verdict = "collides"
                rec.candidate = None
                return False
            wrong = self.wrong_side(rec, reg.fit.transform, target, tfree)
            if wrong > self.s.max_wrong_side_share:
                log.info("registration %s: refused, %.0f %% of its walls seen from their far side", rec.name,
                         100 * wrong)
                rec.last_verdict = "wrong_side"
                rec.candidate = None
                return False
        if not reg.accepted:
            rec.candidate = None
            return False
        T, prev = reg.fit.transform, rec.candidate
        rec.candidate = T
        if prev is None:
            return False
        d_m, d_deg = pose_distance(T, prev)
        return d_m <= self.s.confirm_m and d_deg <= self.s.confirm_deg

    def _pairwise(self, now_s: float) -> list[Edge]:
        """Register unplaced robots with each other (both due now, or one due) and return the edges kept."""
        unplaced = [n for n in sorted(self.robots) if not self.robots[n].placed
                    and len(self._cells(self.robots[n])) >= self.s.registration.min_source_cells]
        unplaced = unplaced[: self.s.max_pairwise_robots]
        for i, a in enumerate(unplaced):
            for b in unplaced[i + 1:]:
                ra, rb = self.robots[a], self.robots[b]
                if ra.last_try_s != now_s and rb.last_try_s != now_s:
                    continue
                views = np.asarray(rb.views) if rb.views else None
                reg = self._register(ra, self._cells(rb), views, b, now_s, self._free(rb))
                prev = self.pair_candidates.get((b, a))
                if not reg.accepted:
                    self.pair_candidates.pop((b, a), None)
                    self.pair_edges.pop((b, a), None)
                    continue
                self.pair_candidates[(b, a)] = reg.fit.transform
                d_m, d_deg = (math.inf, math.inf) if prev is None else pose_distance(reg.fit.transform, prev)
                if d_m <= self.s.confirm_m and d_deg <= self.s.confirm_deg:
                    self.pair_edges[(b, a)] = Edge(b, a, reg.fit.transform, float(reg.fit.inliers))
        return list(self.pair_edges.values())

    def _place(self, edges: list[Edge], now_s: float, ev: RegistrarEvents) -> None:
        """Place every unplaced robot the pose graph connects to the root; placed robots stay fixed."""
        if not edges:
            return
        fixed = [Edge(self.root, n, r.T_root, 1e9) for n, r in sorted(self.robots.items())
                 if r.placed and n != self.root]
        out = place(self.root, fixed + edges, self.s.graph)
        for n in sorted(out.poses):
            rec = self.robots.get(n)
            if rec is None or rec.placed:
                continue
            rec.T_root, rec.state, rec.accepted_at_s = out.poses[n], MergeState.MERGED, now_s
            rec.last_check_s = now_s
            self.pair_edges = {k: e for k, e in self.pair_edges.items() if n not in k}
            log.info("robot %s merged at %.1f s: T_root = (%.3f, %.3f, %.4f)", n, now_s,
                     *rec.T_root.as_tuple())
            ev.accepted.append(n)

    def _still_agrees(self, rec: RobotMaps, now_s: float) -> bool:
        """Return False when the robot's map, re-fitted on the others' from its transform, moves away or
        no longer fits (with enough overlap to say so)."""
        rec.last_check_s = now_s
        r = self.s.registration
        target, tviews = self.placed_cells(exclude=rec.name)
        # Before it was placed, each map took the other robots' bodies for walls along their paths: cells on
        # this robot's path in the others' maps, and on theirs in its own, are bodies, not structure.
        own_path = transform_xy(rec.T_root, np.asarray(rec.views, dtype=float).reshape(-1, 2))
        target = self._off_paths(target, own_path)
        source = self._off_paths(self._cells(rec), transform_xy(rec.T_root.inverse(), tviews))
        if len(target) < r.min_target_cells:
            return True
        # A slide along what the walls leave free (a corridor) is no evidence against the transform.
        tfree = self.placed_free(rec.name)
        # A wall seen from its far side needs no overlap floor: one wall is all such a transform shares.
        wrong = self.wrong_side(rec, rec.T_root, target, tfree)
        log.debug("re-check of %s at %.1f s: %.2f of its walls seen from their far side", rec.name, now_s,
                  wrong)
        if wrong > self.s.withdraw_wrong_side_share:
            log.info("re-check of %s at %.1f s: %.0f %% of its walls seen from their far side", rec.name,
                     now_s, 100 * wrong)
            return False
        fit = check_seeded(source, target, rec.T_root, r, tviews, tfree)
        if fit.overlap_cells < r.min_overlap_cells:
            return True  # too little shared structure to judge either way
        d_m, d_deg = pose_distance(fit.transform, rec.T_root)
        moved = d_m > self.s.withdraw_m or d_deg > self.s.withdraw_deg
        verdict = verify_fit(fit, self.withdraw_settings())
        if verdict is Verdict.POOR_FIT or moved:
            # The ICP may settle a few cm off in a worse fit (thesis-multi seed 2, 129 s: 8 cm off, 52
            # conflicts, where the transform it started from had 16), or slide 15-18 cm to a slightly better
            # one, as the maps' own drift grows (3 robots, seed 2, 40 s and 193 s: right transforms, 3 cm
            # off, withdrawn and placed again 11-17 cm off): the transform stands while it fits as it is.
            # Judged on its own overlap, near the floor that the re-fit passed (308 against 300 cells at
            # 40 s of that run): only losing most of it says the transform is elsewhere.
            as_is = fit_at(source, target, rec.T_root, r, tviews, tfree)
            verdict = verify_fit(as_is, replace(self.withdraw_settings(), min_overlap_cells=0))
            if as_is.overlap_cells < self.s.withdraw_overlap_share * fit.overlap_cells:
                verdict = Verdict.SMALL_OVERLAP
        if verdict in (Verdict.POOR_FIT, Verdict.SMALL_OVERLAP):
            log.info("re-check of %s at %.1f s: moved %.3f m / %.2f deg, %s as it is: %s", rec.name, now_s,
                     d_m, d_deg, verdict.value, fit)
            return False
        return True

    def withdraw_settings(self) -> RegistrationSettings:
        """Return the registration settings that an accepted transform's re-check is judged by."""
        r, w = self.s.registration, self.s
        return replace(
            r,
            max_conflict_share=max(r.max_conflict_share, w.withdraw_conflict_share),
            max_rmse_m=r.max_rmse_m * w.withdraw_rmse_factor,
            min_fitness=r.min_fitness * w.withdraw_fitness_factor,
        )

    def _off_paths(self, cells: np.ndarray, path_xy: np.ndarray) -> np.ndarray:
        """Return the cells farther than ``path_clear_m`` from every point of a robot path (same frame)."""
        if not len(cells) or not len(path_xy):
            return cells
        d, _ = cKDTree(path_xy).query(cells)
        return cells[d > self.s.path_clear_m]

    def _withdraw(self, rec: RobotMaps, now_s: float) -> None:
        """Take a robot's transform back: it is unplaced and registered again."""
        log.warning("robot %s: transform (%.3f, %.3f, %.4f) withdrawn at %.1f s (stopped agreeing)",
                    rec.name, *rec.T_root.as_tuple(), now_s)
        rec.T_root, rec.state, rec.accepted_at_s, rec.candidate = None, MergeState.WITHDRAWN, None, None
        rec.withdrawn += 1
        rec.last_try_s, rec.last_try_cells = now_s, 0
        self.withdrawals_total += 1

    # --- status ----------------------------------------------------------------------------------------

    def status(self) -> dict:
        """Return per-robot state, transform, acceptance time, withdrawals and attempts."""
        return {
            n: {
                "state": r.state.value,
                "T_root": None if r.T_root is None else list(r.T_root.as_tuple()),
                "accepted_at_s": r.accepted_at_s,
                "withdrawn": r.withdrawn,
                "attempts": r.attempts,
                "last_verdict": r.last_verdict,
                "cells": len(self._cells(r)),
                "frames_kept": len(r.frames),
            }
            for n, r in sorted(self.robots.items())
        }
