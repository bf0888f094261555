"""The coordination server's logic (stage 2): robots by name, the merged map in the root robot's frame,
Algorithm 1 on the merged map, a Coordinator (Algorithms 2 and 3 for ``voronoi``), and the unreachable set.

Every cycle: merge the frames that arrived (eq. 4.1, ray-cast from each frame's own sensor origin, other
robots' bodies removed), evaluate the merged map within the boundary, assign, and transform each goal back
into its robot's frame (eq. 4.2 inverted). All goals leave in one message keyed by robot name.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from enum import StrEnum

import numpy as np

from shared.body import RobotBody
from shared.boundary import Boundary
from shared.coordination.coordinator import CoordinationContext, Coordinator, GoalSource
from shared.coordination.goal_routes import GoalRoutes
from shared.coordination.merged_map_planning import MergedMapPlanning, MergedMapPlanningSettings
from shared.exploration.goal_set import DropReason, GoalSet, ReportReason
from shared.exploration.incremental_clusters import IncrementalClusters
from shared.exploration.stale_goals import StaleGoalFilter, StaleGoalSettings
from shared.exploration.unexplored_clusters import ClusterGoalSettings
from shared.exploration.viewpoints import DONE_CHECK_MIN_GAIN_VOXELS
from shared.geometry import Aabb, Pose2D, wrap_angle
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame, relative_transform, split_robot_hits
from shared.server.registrar import Registrar, RegistrarSettings


class InitialPoses(StrEnum):
    """Whether the robots' initial poses are known (eq. 4.1) or found by registration (issue 15)."""

    KNOWN = "known"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class ServerConfig:
    """Server settings; lengths in metres, times in seconds."""

    area_fleet: Aabb
    root_robot: str | None = None  # None: the first robot to report becomes the root
    map_resolution_m: float = 0.05
    clusters: ClusterGoalSettings = ClusterGoalSettings()  # Algorithm 1 on the merged map
    unreachable_tolerance_m: float = 0.15
    body: RobotBody = RobotBody()  # the robots' bodies, cut out of each other's frames
    max_frames_per_cycle: int = 400
    # Merge one ray per distinct end voxel of a frame (VoxelMap.insert_scan): half the ray casting, 0.6 %
    # fewer known voxels, no occupied one lost. The robots' own maps and the ground truth cast every ray.
    dedupe_end_voxels: bool = True
    # How far (sim s) a robot's waiting live frames may lag its newest: a server that fell far behind (more
    # frames arrive than it can merge, e.g. 3 robots on 2 cores at rtf 4: cycles of 7-10 s, a map minutes old)
    # merges each robot's newest 2 s and sheds the older, which the robot's later scans mostly see again;
    # counted. At 10 s the 3-robot acceptance run did not finish in 450 s; the lockstep runner never sheds.
    # Frames a robot re-sends after a server restart or a partition (seq below the last seen, or stamped
    # more than this behind the robot's newest state, which comes in the same order) are kept.
    max_backlog_s: float = 2.0
    robot_timeout_s: float = 10.0
    # Goals the robots' sensors looked at (not merely passed near) and that stayed unexplored are dropped.
    stale: StaleGoalSettings = StaleGoalSettings()
    min_frames_before_done: int = 25  # 5 s of depth frames at 5 Hz: past the first full scan
    initial_poses: InitialPoses = InitialPoses.KNOWN  # UNKNOWN: robots without a known frame are registered
    registrar: RegistrarSettings = RegistrarSettings()
    goal_source: GoalSource | None = None  # None: the coordinator's own (clusters for voronoi and burgard)
    merged_planning: MergedMapPlanningSettings = MergedMapPlanningSettings()  # viewpoints, travel times
    # The fleet's done check on the merged map: once Algorithm 1 has no goal, the reachable viewpoints that
    # would see at least this many unknown voxels are the goals (as oens's robots check their own maps);
    # None: done as soon as Algorithm 1 has no goal (the thesis's rule).
    done_check_min_gain_voxels: int | None = DONE_CHECK_MIN_GAIN_VOXELS
    # Send each viewpoint goal's way on the merged map with it (shared/coordination/goal_routes.py); ways of
    # more points are not sent (the wire's limit, shared/messages MAX_ROUTE_POINTS). Cluster goals (voronoi,
    # burgard: the thesis's robots and their baseline) go without, as before.
    goal_routes: bool = True
    goal_route_max_points: int = 256


@dataclass
class RobotRecord:
    """What the server keeps per robot: initial pose (fleet and root frames), current pose, frames."""

    name: str
    initial_pose_fleet: Pose2D
    T_root_robot: Pose2D
    pose_own: Pose2D = Pose2D()
    last_seen_s: float = 0.0
    frames_merged: int = 0
    last_seq: int = 0
    merged_seq: int = -1  # the highest seq merged into the map
    # A restored server's map holds every frame up to this seq (the snapshot's merged_seq): re-sent ones
    # are skipped, so a restart re-merges only the outage.
    restored_seq: int = -1
    state_stamp_s: float = float("-inf")  # the newest stamp of its state messages (sim s)
    mode: str = "idle"
    placed: bool = True  # False while its frame is unknown (not registered yet): it explores alone

    @property
    def pose_root(self) -> Pose2D:
        """Return the current pose in the root frame (eq. 4.2)."""
        return self.T_root_robot.compose(self.pose_own)


@dataclass
class CycleTiming:
    """Milliseconds spent in each stage of one server cycle."""

    merge_ms: float
    evaluate_ms: float
    assign_ms: float
    frames: int
    goals: int


@dataclass
class GoalsOut:
    """One cycle's output: goals in each robot's own frame, manual-goal robots, and whether all is done."""

    goals: dict[str, tuple[float, float, float] | None]
    manual: list[str]
    done: bool
    candidates: int
    yaws: dict[str, float] = field(default_factory=dict)  # goal yaw (rad, own frame) where there is one
    routes: dict[str, np.ndarray] = field(default_factory=dict)  # the way to the goal, (N, 2) m, own frame
    narrow_routes: list[str] = field(default_factory=list)  # robots whose way was planned at the narrow one


def no_stopwatch() -> float:
    """Return 0: a server core without a stopwatch records zero cycle times (shared/ reads no clock)."""
    return 0.0


class ServerCore:
    """The server system without I/O. ``stopwatch`` returns seconds (the service passes a wall clock, only
    to report how long each stage of a cycle takes).

    Size: one method per input kind and per stage of the cycle, plus the four that hand robots of unknown
    start to the registrar (shared/server/registrar.py holds that logic) and rebuild the map after a
    withdrawal; split further, the cycle would read across files."""

    def __init__(
        self, cfg: ServerConfig, coordinator: Coordinator, stopwatch: Callable[[], float] = no_stopwatch
    ) -> None:
        self.cfg = cfg
        self.stopwatch = stopwatch
        self.coordinator = coordinator
        self.robots: dict[str, RobotRecord] = {}
        self.root_name: str | None = cfg.root_robot
        self.root_initial_fleet: Pose2D | None = None
        self.map = VoxelMap(resolution_m=cfg.map_resolution_m)
        self.clusters = IncrementalClusters(cfg.clusters)  # Algorithm 1, evaluated where the map changed
        self.unreachable = GoalSet(cfg.unreachable_tolerance_m)
        self.stale = StaleGoalFilter(
            cfg.stale.near_m, cfg.stale.stale_after_s, cluster_size_m=cfg.clusters.cluster_size_m
        )
        self.area_root: Aabb | None = None  # operator boundary, root frame; None: the configured area
        self.manual_root: dict[str, np.ndarray] = {}
        self.pending: deque[CloudFrame] = deque()
        # (id, stamp_s) of each robot's live frames in ``pending``, oldest first
        self._live: dict[str, deque[tuple[int, float]]] = {}
        self.frames_shed = 0  # live frames dropped unmerged from a backlog (max_backlog_s)
        self.frames_known = 0  # re-sent frames skipped: the restored snapshot's map already holds them
        self.timings: deque[CycleTiming] = deque(maxlen=2000)
        self.cycles = 0
        self.last_candidates = 0
        unknown = cfg.initial_poses is InitialPoses.UNKNOWN
        self.registrar: Registrar | None = Registrar(cfg.registrar, stopwatch) if unknown else None
        self.rebuilds = 0
        self.body_voxels_forgotten = 0  # merged-map voxels of robots seen before they were placed
        self.goal_source = cfg.goal_source or coordinator.goal_source
        wants_grid = (coordinator.uses_context or self.goal_source is GoalSource.VIEWPOINTS
                      or cfg.done_check_min_gain_voxels is not None)
        self.merged_planning = MergedMapPlanning(cfg.merged_planning) if wants_grid else None
        self.goal_routes = GoalRoutes(max_points=cfg.goal_route_max_points)

    # --- inputs ---------------------------------------------------------------------------------------

    def on_state(
        self, name: str, initial_pose_fleet: Pose2D, pose_own: Pose2D, now_s: float, mode: str = "",
        frame_known: bool = True, stamp_s: float | None = None,
    ) -> None:
        """Register or update robot ``name`` (robots may join at any time); with unknown initial poses, a
        robot whose frame is not known (``frame_known`` False) is placed by the registrar."""
        if self.registrar is not None and not frame_known:
            self._on_unknown_state(name, pose_own, now_s, mode)
            return
        if self.root_name is None:
            self.root_name = name
        if name == self.root_name and self.root_initial_fleet is None:
            self.root_initial_fleet = initial_pose_fleet
            for r in self.robots.values():
                r.T_root_robot = relative_transform(initial_pose_fleet, r.initial_pose_fleet)
        rec = self.robots.get(name)
        if rec is None or rec.initial_pose_fleet != initial_pose_fleet:
            rec = RobotRecord(name, initial_pose_fleet, self._root_transform(initial_pose_fleet))
            self.robots[name] = rec
        rec.pose_own, rec.last_seen_s = pose_own, now_s
        if stamp_s is not None:  # the robot's own clock: how old its frames are when they come
            rec.state_stamp_s = max(rec.state_stamp_s, stamp_s)
        rec.mode = mode or rec.mode
        if self.registrar is not None:
            self.registrar.add_robot(name, rec.T_root_robot, root=name == self.root_name)
            self.registrar.set_known(name, rec.T_root_robot)

    def on_cloud(self, frame: CloudFrame, resent: bool = False) -> bool:
        """Queue a cloud frame from a known robot; return False (and drop it) for an unknown robot. A
        ``resent`` frame (the robot's resync after an outage) is never shed."""
        rec = self.robots.get(frame.robot)
        if rec is None:
            return False
        # A re-sent frame the restored snapshot already holds. Flagged frames only: a robot process that
        # restarted counts its seqs from 0 again, unflagged.
        if resent and frame.seq <= rec.restored_seq and self.registrar is None:
            self.frames_known += 1
            return True
        # A robot without the wire flag: a resync re-publishes older frames, after newer ones or well
        # behind the robot's state.
        behind_state = frame.stamp_s < rec.state_stamp_s - self.cfg.max_backlog_s
        resent = resent or frame.seq < rec.last_seq or behind_state
        rec.last_seq = max(rec.last_seq, frame.seq)
        if self.registrar is not None:
            self.registrar.on_frame(frame)  # kept: for the registration, and to rebuild the map
        if rec.placed:
            self.pending.append(frame)
            if resent:
                return True
            live = self._live.setdefault(frame.robot, deque())
            live.append((id(frame), frame.stamp_s))
            old = set()
            while live and live[0][1] < frame.stamp_s - self.cfg.max_backlog_s:
                old.add(live.popleft()[0])
            if old:
                self._shed(old)
        return True

    def _shed(self, frame_ids: set[int]) -> None:
        """Drop waiting live frames unmerged (the server is behind; see max_backlog_s)."""
        self.pending = deque(f for f in self.pending if id(f) not in frame_ids)
        self.frames_shed += len(frame_ids)

    def on_unreachable(
        self, name: str, goal_own: np.ndarray, reason: ReportReason = ReportReason.UNREACHABLE
    ) -> bool:
        """Add a goal reported by robot ``name`` (its own frame) to the unreachable set, forever, counted
        under ``reason`` (a reached goal under none)."""
        rec = self.robots.get(name)
        if rec is None:
            return False
        if not rec.placed:
            return True  # a goal of its own exploration, in a frame the server cannot place yet
        if self._manual_reached(name, goal_own):
            del self.manual_root[name]  # a manual goal is done once reached; it is no exploration goal
            return True
        goal_root = rec.T_root_robot.transform_points(np.asarray(goal_own, dtype=float)[None, :])[0]
        drop = reason.drop_reason
        if drop is None:
            self.unreachable.retire(goal_root)
        else:
            self.unreachable.add(goal_root, drop)
        return True

    def on_boundary(self, area_root: Aabb) -> None:
        """Replace the exploration boundary (root frame) at run time."""
        self.area_root = area_root

    def on_manual_goal(self, name: str, goal_root: np.ndarray | None) -> bool:
        """Set (or clear, with None) a manual goal for robot ``name``; False for an unknown robot."""
        if name not in self.robots:
            return False
        if goal_root is None:
            self.manual_root.pop(name, None)
        else:
            self.manual_root[name] = np.asarray(goal_root, dtype=float)
        return True

    def remove_robot(self, name: str) -> None:
        """Forget a robot that left: its region goes to the others; what it mapped stays."""
        self.robots.pop(name, None)
        self.manual_root.pop(name, None)
        if self.registrar is not None:
            self.registrar.remove_robot(name)

    # --- the cycle ------------------------------------------------------------------------------------

    def boundary(self) -> Boundary | None:
        """Return the exploration boundary in the root frame, or None before the root is known."""
        if self.area_root is not None:
            return Boundary(self.area_root)
        if self.root_initial_fleet is None:
            return None
        return Boundary(self.cfg.area_fleet, self.root_initial_fleet.inverse())

    def cycle(self, now_s: float) -> GoalsOut | None:
        """Merge, evaluate and assign; return the goals message content (None before any robot/root)."""
        bound = self.boundary()
        if bound is None or not self.robots:
            return None
        t0 = self.stopwatch()
        self.register(now_s)
        frames = self.merge_pending()
        t1 = self.stopwatch()
        goals = self.candidate_goals(bound, now_s)
        t2 = self.stopwatch()
        out = self.assign(goals, now_s)
        t3 = self.stopwatch()
        self.cycles += 1
        self.timings.append(
            CycleTiming((t1 - t0) * 1e3, (t2 - t1) * 1e3, (t3 - t2) * 1e3, frames, len(goals))
        )
        return out

    def merge_pending(self) -> int:
        """Insert up to ``max_frames_per_cycle`` queued frames into the merged map; return how many."""
        n = 0
        while self.pending and n < self.cfg.max_frames_per_cycle:
            frame = self.pending.popleft()
            live = self._live.get(frame.robot)
            if live and live[0][0] == id(frame):
                live.popleft()
            self.merge_frame(frame)
            n += 1
        return n

    def merge_frame(self, frame: CloudFrame) -> None:
        """Transform one frame into the root frame (eq. 4.1) and ray-cast it from its own sensor origin."""
        rec = self.robots.get(frame.robot)
        if rec is None or not rec.placed:
            return
        f = frame.transformed(rec.T_root_robot)
        # Where the others stood when the frame was taken: a backlog merged at a late placement, or a
        # rebuild, holds frames from long ago (their current poses only for known poses, merged at once).
        others = None if self.registrar is None else self.registrar.placed_at(frame.stamp_s, frame.robot)
        if others is None:
            others = [(r.pose_root.x, r.pose_root.y) for r in self.robots.values()
                      if r.name != frame.robot and r.placed]
        hits, free_ends = split_robot_hits(
            f.origin, f.hits, others, self.cfg.body.filter_radius_m(), self.cfg.body.filter_height_m()
        )
        ends = np.concatenate([f.ends, free_ends]) if len(free_ends) else f.ends
        self.map.insert_scan(f.origin, hits, ends, dedupe_end_voxels=self.cfg.dedupe_end_voxels)
        rec.frames_merged += 1
        rec.merged_seq = max(rec.merged_seq, frame.seq)

    def candidate_goals(self, bound: Boundary, now_s: float) -> np.ndarray:
        """Return Algorithm 1's goals on the merged map, minus the unreachable set (root frame); or the
        viewpoints on it when the goal source says so."""
        if self.goal_source is GoalSource.VIEWPOINTS:
            placed = [(r.pose_root.x, r.pose_root.y) for r in self.robots.values() if r.placed]
            goals = self.merged_planning.find_viewpoints(self.map, bound, self.unreachable, placed).xyz
            self.last_candidates = len(goals)
            return goals
        goals = self.clusters.goals(self.map, bound, self.unreachable)
        viewers = [r.pose_root for r in self.robots.values() if r.placed]  # what their sensors look at
        if self.stale.update(goals, viewers, now_s, self.unreachable, self.map):
            goals = self.unreachable.filter(goals)
        if len(goals) == 0 and self.cfg.done_check_min_gain_voxels is not None:
            goals = self._done_check_goals(bound)
        self.last_candidates = len(goals)
        return goals

    def _done_check_goals(self, bound: Boundary) -> np.ndarray:
        """Return the reachable viewpoints on the merged map that would still see enough unknown voxels.
        A robot reaches one and scans there (a server goal), and reports it; it is then offered no more."""
        placed = [(r.pose_root.x, r.pose_root.y) for r in self.robots.values() if r.placed]
        if not placed:
            return np.zeros((0, 3))
        vps = self.merged_planning.find_viewpoints(self.map, bound, self.unreachable, placed)
        return vps.xyz[vps.gain >= self.cfg.done_check_min_gain_voxels]

    def assign(self, goals: np.ndarray, now_s: float = 0.0) -> GoalsOut:
        """Run the coordinator, overlay manual goals, and express each goal in its robot's own frame."""
        names = sorted(self.robots)
        auto = [n for n in names if n not in self.manual_root and self.robots[n].placed]
        poses = {n: self.robots[n].pose_root for n in auto}
        robots_xy = {n: (p.x, p.y) for n, p in poses.items()}
        plan = self.coordinator.plan(goals, robots_xy, self._context(poses, now_s))
        for g in plan.observed:  # seen from up close and still unexplorable: offered no more
            self.unreachable.add(np.asarray(g, dtype=float), DropReason.OBSERVED_UNEXPLORABLE)
        chosen = plan.goals
        chosen.update({n: g for n, g in self.manual_root.items() if n in self.robots})
        out: dict[str, tuple[float, float, float] | None] = {}
        for n in names:
            g = chosen.get(n)
            if g is None or not self.robots[n].placed:  # an unplaced robot gets no goal: it explores alone
                out[n] = None
                continue
            local = (
                self.robots[n].T_root_robot.inverse().transform_points(np.asarray(g, dtype=float)[None, :])[0]
            )
            out[n] = (float(local[0]), float(local[1]), float(local[2]))
        unplaced = any(not r.placed for r in self.robots.values())
        done = len(goals) == 0 and not self.manual_root and self._every_robot_mapped() and not unplaced
        yaws = {
            n: wrap_angle(y - self.robots[n].T_root_robot.yaw)
            for n, y in plan.yaw_rad.items()
            if out.get(n) is not None and n not in self.manual_root
        }
        routes = self._routes(chosen, out, poses)
        manual = sorted(n for n in self.manual_root if n in self.robots)
        narrow = sorted(n for n in routes if self.goal_routes.narrow(n))
        return GoalsOut(out, manual, done, len(goals), yaws, routes, narrow)

    def _routes(self, chosen: dict, out: dict, poses: dict[str, Pose2D]) -> dict[str, np.ndarray]:
        """Return each coordinated robot's way to its viewpoint goal on the merged map (own frame)."""
        routes: dict[str, np.ndarray] = {}
        wanted = self.cfg.goal_routes and self.goal_source is GoalSource.VIEWPOINTS
        for n in self.robots:
            if not wanted or out.get(n) is None or n in self.manual_root or n not in poses:
                self.goal_routes.forget(n)
                continue
            p, goal = poses[n], np.asarray(chosen[n], dtype=float)
            way = self.goal_routes.route(n, (p.x, p.y), goal, self.merged_planning)
            if way is not None:
                xyz = np.column_stack([way, np.zeros(len(way))])
                routes[n] = self.robots[n].T_root_robot.inverse().transform_points(xyz)[:, :2]
        return routes

    def _context(self, poses: dict[str, Pose2D], now_s: float) -> CoordinationContext:
        """Return the coordinator's context: empty unless it uses one, else the merged map's travel times
        (and the viewpoints' yaws and gains when they are the goals)."""
        if not self.coordinator.uses_context:
            return CoordinationContext(now_s=now_s)
        viewpoints = self.goal_source is GoalSource.VIEWPOINTS
        if not viewpoints:  # the goal search did not project the grid this cycle
            self.merged_planning.update_grid(self.map, self.boundary(), [(p.x, p.y) for p in poses.values()])
        return self.merged_planning.context(poses, viewpoints, now_s)

    # --- unknown initial poses (issue 15): the registrar places robots, withdraws and rebuilds ---------

    def _on_unknown_state(self, name: str, pose_own: Pose2D, now_s: float, mode: str) -> None:
        """Register or update a robot whose frame is unknown: unplaced until the registrar places it."""
        rec = self.robots.get(name)
        if rec is None:
            rec = self.robots[name] = RobotRecord(name, Pose2D(), Pose2D(), placed=False)
            self.registrar.add_robot(name, None)
        rec.pose_own, rec.last_seen_s = pose_own, now_s
        rec.mode = mode or rec.mode

    def register(self, now_s: float) -> None:
        """Run the registrar: merge the kept frames of robots it placed; rebuild the map without those
        whose transforms it withdrew."""
        if self.registrar is None:
            return
        ev = self.registrar.step(now_s)
        # Withdrawals first: one step may withdraw a robot's transform and place it again at once, and the
        # placing must win. Taken the other way round, the robot stayed unplaced in the server while the
        # registrar held it placed and never tried it again; it got no goals and the fleet was never done
        # (ward-unseen, 3 robots, seed 1: withdrawn and placed again at 56 s, a timeout at 900 s).
        for n in ev.withdrawn:
            rec = self.robots.get(n)
            if rec is not None:
                rec.placed, rec.T_root_robot = False, Pose2D()
                self.manual_root.pop(n, None)
        if ev.withdrawn:
            self.rebuild_map()
        for n in ev.accepted:
            rec, maps = self.robots.get(n), self.registrar.robots[n]
            if rec is not None:
                rec.T_root_robot, rec.placed = maps.T_root, True
                self.pending.extend(maps.frames)
                self.forget_body_along(maps.T_root, maps.path.array())

    def forget_body_along(self, T_root_robot: Pose2D, path_own: np.ndarray) -> int:
        """A robot just placed was no wall: the others' frames merged while it was unplaced hold its body.
        Make the merged map's occupied voxels along its path ((N, 3) ``(s, x, y)`` own frame) unknown, within
        the body's trail radius and height; return how many (counted in ``body_voxels_forgotten``)."""
        if not len(path_own):
            return 0
        xy = T_root_robot.transform_points(path_own[:, 1:3])
        body = self.cfg.body
        n = self.map.forget_occupied_within(xy, body.trail_clear_radius_m(), self.map.z_min_m,
                                            body.filter_height_m())
        self.body_voxels_forgotten += n
        return n

    def rebuild_map(self) -> None:
        """Rebuild the merged map from the kept frames of the placed robots (after a withdrawal)."""
        self.map = VoxelMap(resolution_m=self.cfg.map_resolution_m)
        for r in self.robots.values():
            r.frames_merged = 0
        kept = [f for n, m in self.registrar.robots.items() if self.robots.get(n) and self.robots[n].placed
                for f in m.frames]
        self.pending = deque(sorted(kept, key=lambda f: (f.stamp_s, f.robot, f.seq)))
        self._live.clear()
        self.rebuilds += 1

    def merge_states(self) -> dict:
        """Return the registrar's per-robot status (empty with known initial poses)."""
        return {} if self.registrar is None else self.registrar.status()

    # --- helpers --------------------------------------------------------------------------------------

    def _root_transform(self, initial_pose_fleet: Pose2D) -> Pose2D:
        if self.root_initial_fleet is None:
            return Pose2D()
        return relative_transform(self.root_initial_fleet, initial_pose_fleet)

    def _every_robot_mapped(self) -> bool:
        """Return True once the fleet has merged enough frames that an empty goal list means "explored", not
        "nothing known yet" (an empty map has no frontier, hence no candidate)."""
        return sum(r.frames_merged for r in self.robots.values()) >= self.cfg.min_frames_before_done

    def _manual_reached(self, name: str, goal_own: np.ndarray) -> bool:
        g = self.manual_root.get(name)
        if g is None:
            return False
        local = self.robots[name].T_root_robot.inverse().transform_points(g[None, :])[0]
        return float(np.hypot(local[0] - goal_own[0], local[1] - goal_own[1])) < 0.05

    def timing_stats(self) -> dict:
        """Return median and p95 of the total cycle time, in ms, over the kept cycles."""
        if not self.timings:
            return {"cycles": 0}
        tot = np.array([t.merge_ms + t.evaluate_ms + t.assign_ms for t in self.timings])
        return {
            "cycles": self.cycles,
            "median_ms": float(np.median(tot)),
            "p95_ms": float(np.percentile(tot, 95)),
            "last": asdict(self.timings[-1]),
        }
