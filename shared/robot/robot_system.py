"""The robot system (thesis §4.3) as pure logic: inputs arrive through ``on_*`` methods, ``tick`` returns
the velocity command, and outgoing data waits in small outboxes for the service to publish.

Module order, as in the thesis: control (Algorithm 6 pose fusion) → mapping (integrate each depth frame at
the fused pose) → exploration (the strategy; Algorithms 1 and 4 for ``oens``) → planning (projection, A*,
waypoint pruning, multiplexer, Algorithm 5) → control (waypoint following). The client module's state
(server goals, boundary widening, the stage-1 fallback) lives in ``ClientModule``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from shared.boundary import Boundary
from shared.control.pose_fusion import PoseFusion
from shared.control.waypoint_follower import ControlLimits, WaypointFollower
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame, near_robots, split_robot_hits
from shared.planning.planning_module import PlanningModule, PlanningSettings, PlanResult
from shared.robot.client_module import ClientModule
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.right_of_way import RightOfWaySettings, must_yield, polyline_points, yield_spot
from shared.robot.safety import Corridor, SweptArea, check_corridor, corridor_points, robot_in_corridor
from shared.sensor import SensorSpec, ranges_to_points
from shared.strategies.base import ExplorationContext, ExplorationStrategy

FULL_TURN_RAD = 2.0 * math.pi


class RobotBoxedInError(Exception):
    """The robot's own cell is blocked and no free cell is near: replanning cannot help right now."""


class Phase(enum.Enum):
    """What the robot is doing."""

    START = "start"
    SELECT = "select"
    FOLLOW = "follow"
    SCAN = "scan"
    BACKOUT = "backout"
    WAIT = "wait"
    DONE = "done"
    YIELD = "yield"


@dataclass(frozen=True)
class RobotConfig:
    """Settings of one robot's logic; lengths in metres, times in seconds."""

    name: str
    initial_pose_fleet: Pose2D
    area_fleet: Aabb
    sensor: SensorSpec = SensorSpec()
    map_resolution_m: float = 0.05
    limits: ControlLimits = field(default_factory=ControlLimits)
    planning: PlanningSettings = PlanningSettings()
    replan_period_s: float = 1.0
    server_timeout_s: float = 5.0
    scan_at_start: bool = True
    unreachable_tolerance_m: float = 0.15
    max_goal_tries: int = 6
    stuck_replan_s: float = 2.0
    stuck_abandon_s: float = 8.0
    robot_wait_abandon_s: float = 30.0  # blocked by another robot: wait longer, it will move or yield
    right_of_way: RightOfWaySettings = RightOfWaySettings()
    neighbour_timeout_s: float = 2.0
    robot_radius_m: float = 0.18
    robot_height_m: float = 0.45
    boundary_margin_m: float = 0.5
    peek_back_m: float = 0.3
    heading_tolerance_rad: float = 0.35
    min_escape_m: float = 0.15
    peek_interval_s: float = 6.0
    stall_s: float = 1.5


@dataclass
class ActiveGoal:
    """The goal being pursued and where it came from (``local``, ``server`` or ``manual``)."""

    source: str
    goal: np.ndarray
    target: tuple[float, float] | None = None


@dataclass
class Neighbour:
    """Another robot's last report, in this robot's frame."""

    xy: tuple[float, float]
    stamp_s: float
    yaw: float = 0.0
    goal_xy: tuple[float, float] | None = None
    waiting_on: str = ""
    waiting_since_s: float | None = None  # when it began to wait on this robot


@dataclass
class Yielding:
    """This robot makes way for ``other`` since ``since_s``; it last chose a spot at ``moved_s``."""

    other: str
    since_s: float
    moved_s: float


class RobotSystem:
    """One robot's exploration stack, with no I/O."""

    def __init__(self, cfg: RobotConfig, strategy: ExplorationStrategy, seed: int = 0) -> None:
        self.cfg = cfg
        self.strategy = strategy
        self.rng = np.random.default_rng(seed)
        self.fusion = PoseFusion()
        self.map = VoxelMap(resolution_m=cfg.map_resolution_m)
        self.planner = PlanningModule(cfg.planning)
        self.follower = WaypointFollower(cfg.limits, heading_tolerance_rad=cfg.heading_tolerance_rad)
        self.unreachable = GoalSet(cfg.unreachable_tolerance_m)
        self.client = ClientModule(cfg.name, cfg.initial_pose_fleet, cfg.server_timeout_s)
        self.boundary = Boundary(cfg.area_fleet, cfg.initial_pose_fleet.inverse())
        self.phase = Phase.START
        self.active: ActiveGoal | None = None
        self.neighbours: dict[str, Neighbour] = {}
        self.frames_integrated = 0
        self._seq = 0
        self._last_plan_s = -math.inf
        self._last_reconsider_s = -math.inf
        self._blocked_since_s: float | None = None
        self.unreachable_reports: list[np.ndarray] = []
        self.finished_goals = 0
        self.swept = SweptArea(cfg.map_resolution_m, cfg.robot_radius_m)
        self.memory = ObstacleMemory(cfg.map_resolution_m, cfg.planning.band_lo_m, cfg.planning.band_hi_m)
        self._last_peek: tuple[float, float, float] | None = None  # (time, x, y)
        self._stall_ref: tuple[float, float, float] | None = None  # (time, x, y) when pushing began
        self.stalls = 0
        self.peeks = 0
        self.boxed_in = 0
        self.waiting_on = ""  # the robot that stops this one's look-ahead right now
        self._yield: Yielding | None = None
        self.yields = 0

    # --- inputs -------------------------------------------------------------------------------------

    @property
    def pose(self) -> Pose2D:
        """Return the fused pose (Algorithm 6) in the robot's own frame."""
        return self.fusion.fused()

    def on_odometry(self, pose: Pose2D) -> None:
        """Take a high-rate odometry pose."""
        self.fusion.on_odometry(pose)

    def on_slam(self, pose: Pose2D) -> None:
        """Take a low-rate SLAM pose."""
        self.fusion.on_slam(pose)

    def on_depth(self, stamp_s: float, ranges_m: np.ndarray) -> CloudFrame:
        """Integrate one depth frame at the fused pose and return it as a cloud frame for the server."""
        p = self.pose
        origin, hits, ends = ranges_to_points(self.cfg.sensor, ranges_m, p.x, p.y, p.yaw)
        others = self._neighbour_xy(stamp_s)
        height = self.cfg.robot_height_m + 0.1
        hits, free_ends = split_robot_hits(origin, hits, others, self.cfg.robot_radius_m + 0.12, height)
        if len(free_ends):
            ends = np.concatenate([ends, free_ends])
        self.map.insert_scan(origin, hits, ends)
        # The sticky memory never forgets, so it keeps a wider berth: a body seen while this robot turns
        # smears by up to ~0.15 m (pose latency), and a remembered phantom could close a doorway for good.
        self.memory.add_hits(hits[~near_robots(hits, others, self.cfg.robot_radius_m + 0.35, height)])
        self.frames_integrated += 1
        self._seq += 1
        return CloudFrame(
            self.cfg.name, self._seq, stamp_s, origin, hits.astype(np.float32), ends.astype(np.float32), p
        )

    def on_goals(self, now_s: float, goals: dict, manual: list[str], done: bool) -> None:
        """Take the server's goals message; widen the boundary so this robot's goal fits (Fig. 4.15)."""
        goal = self.client.on_goals(now_s, goals, manual, done)
        if goal is not None:
            self.boundary = self.boundary.widened_to(goal[0], goal[1], self.cfg.boundary_margin_m)

    def on_neighbour(
        self,
        name: str,
        initial_pose_fleet: Pose2D,
        pose_own: Pose2D,
        stamp_s: float,
        goal_own: tuple | None = None,
        waiting_on: str = "",
    ) -> None:
        """Take another robot's report (pose and goal in its own frame, the robot it waits on) and keep it
        in this robot's frame."""
        if name == self.cfg.name:
            return
        T = self.cfg.initial_pose_fleet.inverse().compose(initial_pose_fleet)
        p = T.compose(pose_own)
        goal = None if goal_own is None else T.transform_point(goal_own[0], goal_own[1])
        old = self.neighbours.get(name)
        since = None
        if waiting_on == self.cfg.name:
            since = stamp_s if old is None or old.waiting_since_s is None else old.waiting_since_s
        self.neighbours[name] = Neighbour((p.x, p.y), stamp_s, p.yaw, goal, waiting_on, since)

    def forget_neighbour(self, name: str) -> None:
        """Drop a robot that left the fleet."""
        self.neighbours.pop(name, None)

    def set_area(self, box: Aabb, box_frame_fleet: Pose2D | None = None) -> None:
        """Replace the exploration boundary at run time: ``box`` is axis-aligned in a frame whose pose in
        the fleet frame is ``box_frame_fleet`` (the root robot's initial pose for an operator boundary)."""
        self.boundary = Boundary(
            box, self.cfg.initial_pose_fleet.inverse().compose(box_frame_fleet or Pose2D())
        )
        if self.phase is Phase.DONE:
            self.phase = Phase.SELECT

    # --- outputs ------------------------------------------------------------------------------------

    def take_unreachable_reports(self) -> list[np.ndarray]:
        """Return and clear the server goals this robot will not pursue again."""
        out, self.unreachable_reports = self.unreachable_reports, []
        return out

    @property
    def mode(self) -> str:
        """Return the mode reported to the fleet: server, manual, local, idle or done."""
        if self.phase is Phase.DONE:
            return "done"
        if self.active is not None:
            return self.active.source
        return "idle"

    @property
    def goal(self) -> np.ndarray | None:
        """Return the goal being pursued, if any."""
        return None if self.active is None else self.active.goal

    # --- the loop -----------------------------------------------------------------------------------

    def tick(self, now_s: float, dt_s: float) -> tuple[float, float]:
        """Advance the robot's logic by one control period and return the (v, ω) command."""
        p = self.pose
        self.swept.add(p.x, p.y)
        if self.phase is Phase.YIELD:
            self._hold_yield(now_s)
        elif not self._yield_if_asked(now_s):
            self._advance(now_s)
        blocked = self._look_ahead(now_s)
        self._watch_stuck(now_s, blocked)
        backing = str(self.follower.mode) == "backward"  # the direction _look_ahead checked
        cmd = self.follower.update(
            self.pose, dt_s, blocked_ahead=blocked and not backing, blocked_behind=blocked and backing
        )
        self._watch_stall(now_s, cmd)
        return cmd

    def _advance(self, now_s: float) -> None:
        """Move the exploration loop on by one step of its current phase."""
        if self.phase is Phase.START:
            self._begin_scan() if self.cfg.scan_at_start else self._set_phase(Phase.SELECT)
        elif self.phase in (Phase.SCAN, Phase.BACKOUT):
            if self.follower.done:
                self._after_motion(now_s)
        elif self.phase is Phase.FOLLOW and self.follower.done:
            self._arrived(now_s)
        elif now_s - self._last_plan_s >= self.cfg.replan_period_s or self.phase is Phase.SELECT:
            self._plan_step_safely(now_s)

    def _set_phase(self, phase: Phase) -> None:
        self.phase = phase
        if phase in (Phase.WAIT, Phase.DONE, Phase.SELECT):
            self.follower.clear()

    def _begin_scan(self) -> None:
        self.follower.rotate_by(FULL_TURN_RAD)
        self._set_phase(Phase.SCAN)

    def _after_motion(self, now_s: float) -> None:
        if self.phase is Phase.SCAN and self.active is not None:
            self._finish_goal()
        self._set_phase(Phase.SELECT)
        self._plan_step_safely(now_s)

    def _arrived(self, now_s: float) -> None:
        if self.active is not None and (self.active.source == "server" or self.strategy.scan_on_arrival):
            self._begin_scan()
            return
        self._finish_goal()
        self._set_phase(Phase.SELECT)
        self._plan_step_safely(now_s)

    def _finish_goal(self) -> None:
        a, self.active = self.active, None
        if a is None:
            return
        self.finished_goals += 1
        if a.source == "local":
            self.strategy.on_finished(a.goal, self._context(0.0))
        else:
            self._give_up_external(a.goal)  # reached and scanned: the server must not resend it

    # --- planning (Algorithm 5) ----------------------------------------------------------------------

    def _plan_step_safely(self, now_s: float) -> None:
        """Run a planning step; when the robot is boxed in, turn a full scan to refresh its map instead."""
        try:
            self._plan_step(now_s)
        except RobotBoxedInError:
            self.boxed_in += 1
            self._begin_scan()

    def _plan_step(self, now_s: float) -> None:
        self._last_plan_s = now_s
        source, goal = self.client.multiplex(now_s)
        if source != "local":
            self._pursue_external(now_s, source, goal)
            return
        if self.client.server_alive(now_s):
            self._drop_local_if_any()
            self._set_phase(Phase.DONE if self.client.server_done else Phase.WAIT)
            return
        self._pursue_local(now_s)

    def _give_up(self, a: ActiveGoal, now_s: float) -> None:
        """Never pursue goal ``a`` again: locally, or by reporting it to the server."""
        if a.source == "local":
            self.strategy.on_unreachable(a.goal, self._context(now_s))
        else:
            self._give_up_external(a.goal)

    def _give_up_external(self, goal: np.ndarray) -> None:
        self.unreachable_reports.append(goal)
        self.client.reject(goal)

    def _drop_local_if_any(self) -> None:
        if self.active is not None and self.active.source == "local":
            self.active = None

    def _pursue_external(self, now_s: float, source: str, goal: np.ndarray) -> None:
        same = (
            self.active is not None and self.active.source == source and np.allclose(self.active.goal, goal)
        )
        if same and self.phase is Phase.FOLLOW:
            self._replan_active(now_s)
            return
        self.active = ActiveGoal(source, np.asarray(goal, dtype=float))
        if not self._plan_to_active(now_s):
            self._give_up_external(self.active.goal)
            self.active = None
            self._set_phase(Phase.WAIT)

    def _pursue_local(self, now_s: float) -> None:
        ctx = self._context(now_s)
        if self.active is not None and self.active.source == "local":
            if now_s - self._last_reconsider_s >= self.strategy.reconsider_period_s:
                self._last_reconsider_s = now_s
                if not self.strategy.still_useful(self.active.goal, ctx):
                    self.active = None
            if self.active is not None:
                self._replan_active(now_s)
                return
        self.active = None
        for goal in self.strategy.candidates(ctx)[: self.cfg.max_goal_tries]:
            self.active = ActiveGoal("local", np.asarray(goal, dtype=float))
            if self._plan_to_active(now_s):
                self._last_reconsider_s = now_s
                return
            self.strategy.on_unreachable(self.active.goal, ctx)
            self.active = None
        if len(self.strategy.candidates(ctx)) == 0:
            self._set_phase(Phase.DONE)
        else:
            self._set_phase(Phase.SELECT)

    def _replan_active(self, now_s: float) -> None:
        if not self._plan_to_active(now_s):
            a, self.active = self.active, None
            if a is None:
                return
            self._give_up(a, now_s)
            self._set_phase(Phase.SELECT)

    def _plan_to_active(self, now_s: float) -> bool:
        """Plan a path to the active goal and hand it to the follower; False when there is no path.

        Raises RobotBoxedInError when the robot's own cell is blocked with no free cell nearby: that is no
        fault of the goal, which must not be marked unreachable."""
        p = self.pose
        result: PlanResult = self.planner.plan(
            self.map,
            self.boundary,
            (p.x, p.y),
            (self.active.goal[0], self.active.goal[1]),
            self._neighbour_xy(now_s),
            self.memory,
            self.swept,
        )
        if result.escape is not None:
            self._back_out(result.escape)
            return True
        if result.start_blocked:
            raise RobotBoxedInError(result.reason)
        if result.waypoints is None:
            return False
        self.active.target = result.target
        self.follower.set_path(result.waypoints)
        self._set_phase(Phase.FOLLOW)
        return True

    def _back_out(self, escape_xy: tuple[float, float]) -> None:
        """Algorithm 5 line 9: the robot's own cell is blocked, so move to the nearest free cell first
        (at least ``min_escape_m`` away, so the move clears the blocked cell)."""
        p = self.pose
        dx, dy = escape_xy[0] - p.x, escape_xy[1] - p.y
        d = math.hypot(dx, dy)
        if d < self.cfg.min_escape_m:
            scale = self.cfg.min_escape_m / max(d, 1e-6)
            escape_xy = (p.x + dx * scale, p.y + dy * scale)
        bearing = math.atan2(dy, dx) - p.yaw
        behind = math.cos(bearing) < 0.0
        self.follower.set_path([escape_xy], reverse=behind)
        self._set_phase(Phase.BACKOUT)

    # --- right of way ---------------------------------------------------------------------------------

    def _yield_if_asked(self, now_s: float) -> bool:
        """Start to make way for a robot that has waited on this one long enough; True if it did."""
        if self.phase in (Phase.START, Phase.SCAN, Phase.BACKOUT):
            return False
        row = self.cfg.right_of_way
        for name, n in self._live_neighbours(now_s):
            if n.waiting_since_s is None or now_s - n.waiting_since_s < row.yield_after_s:
                continue
            if must_yield(self.cfg.name, self.waiting_on, name, n.waiting_on):
                self._begin_yield(now_s, name, n)
                return True
        return False

    def _begin_yield(self, now_s: float, name: str, n: Neighbour, since_s: float | None = None) -> None:
        """Drive to the nearest spot clear of robot ``name``'s way (stay put if there is none); ``since_s``
        is when this yield began, if it is a second try."""
        p = self.pose
        others = [m.xy for _, m in self._live_neighbours(now_s)]
        grid = self.planner.grid(self.map, self.boundary, [(p.x, p.y), n.xy], self.memory, self.swept)
        spot = yield_spot(
            grid, self.planner.blocked(grid, others), (p.x, p.y), n.xy, self._predicted_path(n),
            self.cfg.right_of_way,
        )
        self._yield = Yielding(name, now_s if since_s is None else since_s, now_s)
        self.yields += since_s is None
        self._set_phase(Phase.YIELD)
        if spot is None:
            return
        plan = self.planner.plan(self.map, self.boundary, (p.x, p.y), spot, others, self.memory, self.swept)
        if plan.waypoints:
            first = plan.waypoints[0]
            behind = math.cos(math.atan2(first[1] - p.y, first[0] - p.x) - p.yaw) < 0.0
            self.follower.set_path(plan.waypoints, reverse=behind)

    def _predicted_path(self, n: Neighbour) -> np.ndarray:
        """Return points along the ways robot ``n`` may go: straight along its heading (the corridor its
        look-ahead watches), and its path to its goal as planned on this robot's map."""
        row, res = self.cfg.right_of_way, self.cfg.map_resolution_m
        end = (n.xy[0] + row.path_horizon_m * math.cos(n.yaw), n.xy[1] + row.path_horizon_m * math.sin(n.yaw))
        ahead = polyline_points([n.xy, end], res, row.path_horizon_m)
        if n.goal_xy is None:
            return ahead
        plan = self.planner.plan(self.map, self.boundary, n.xy, n.goal_xy, [], self.memory, self.swept)
        if not plan.waypoints:
            return ahead
        return np.vstack([ahead, polyline_points([n.xy, *plan.waypoints], res, row.path_horizon_m)])

    def _hold_yield(self, now_s: float) -> None:
        """Hold the yield spot until the other robot has passed (or for at most ``hold_max_s``); if it still
        waits on this robot a while after the spot is reached, look for a better spot from here."""
        y, row = self._yield, self.cfg.right_of_way
        n = self.neighbours.get(y.other) if y is not None else None
        gone = n is None or now_s - n.stamp_s > self.cfg.neighbour_timeout_s
        if y is None or now_s - y.since_s >= row.hold_max_s or (self.follower.done and gone):
            self._end_yield(now_s)
        elif self.follower.done and n.waiting_on == self.cfg.name:
            if now_s - max(y.moved_s, n.waiting_since_s or 0.0) >= row.yield_after_s:
                self._begin_yield(now_s, y.other, n, since_s=y.since_s)
        elif self.follower.done and self.pose.distance_to(*n.xy) >= row.pass_distance_m:
            self._end_yield(now_s)

    def _end_yield(self, now_s: float) -> None:
        self._yield = None
        self._set_phase(Phase.SELECT)
        self._plan_step_safely(now_s)

    # --- safety ---------------------------------------------------------------------------------------

    def _look_ahead(self, now_s: float) -> bool:
        """Return True when the robot must not drive on: the corridor it moves into is blocked, or unknown
        and the robot backs up to look at it first."""
        self.waiting_on = ""
        mode = str(self.follower.mode)
        moving = self.phase in (Phase.FOLLOW, Phase.BACKOUT, Phase.YIELD)
        if not moving or mode not in ("forward", "backward"):
            return False
        direction = 1 if mode == "forward" else -1
        p = self.pose
        lim = self.cfg.limits
        stop_m = lim.max_speed_mps**2 / (2.0 * lim.max_accel_mps2)
        wps = self.follower.remaining_waypoints
        to_wp = p.distance_to(*wps[0]) if wps else 0.0
        length = self.cfg.robot_radius_m + min(stop_m + 0.1, to_wp + 0.05)
        live = self._live_neighbours(now_s)
        k = robot_in_corridor(
            p,
            direction,
            [n.xy for _, n in live],
            length + self.cfg.robot_radius_m,
            2.0 * self.cfg.robot_radius_m + 0.1,
        )
        if k is not None:
            self.waiting_on = live[k][0]
            return True
        pts = self._swept_corridor(p, direction, length, wps[0] if wps else None)
        band = self.cfg.planning
        state = check_corridor(self.map, self.swept, self.memory, pts, band.band_lo_m, band.band_hi_m)
        if state is Corridor.UNKNOWN and direction == 1:
            if not self._may_peek(now_s):
                return True  # looked from here just now: wait; the stuck watch replans or gives up
            # Step back to look; with no known-free way back (e.g. at the start) there is nothing to wait for.
            return self._peek(now_s)
        return state is Corridor.BLOCKED

    def _swept_corridor(self, p: Pose2D, direction: int, length: float, waypoint) -> np.ndarray:
        """Return sample points of the corridor along the heading and, while the robot still turns toward
        it, along the bearing to the next waypoint (the arc it drives lies between the two)."""
        half = self.cfg.robot_radius_m + 0.02
        start = self.cfg.robot_radius_m - 0.05
        pts = corridor_points(p, direction, half, start, length)
        if waypoint is None:
            return pts
        bearing = math.atan2(waypoint[1] - p.y, waypoint[0] - p.x) + (0.0 if direction == 1 else math.pi)
        towards = Pose2D(p.x, p.y, bearing)
        return np.concatenate([pts, corridor_points(towards, 1, half, start, length)])

    def _may_peek(self, now_s: float) -> bool:
        """Step back to look only if that was not done just now, here."""
        if self._last_peek is None:
            return True
        t, x, y = self._last_peek
        p = self.pose
        return now_s - t >= self.cfg.peek_interval_s and math.hypot(p.x - x, p.y - y) >= 0.15

    def _peek(self, now_s: float) -> bool:
        """Move ``peek_back_m`` to where the corridor ahead comes into the sensor's range: straight back if
        that way is known free, else forward along the clearest known-free heading. False if neither is.
        A yielding robot stays yielding: from where it looked, it picks its spot again."""
        p = self.pose
        d = self.cfg.peek_back_m
        if self._corridor_clear(p, -1, d):
            self._last_peek = (now_s, p.x, p.y)
            self.peeks += 1
            self.follower.set_path([(p.x - d * math.cos(p.yaw), p.y - d * math.sin(p.yaw))], reverse=True)
            self._set_phase(Phase.YIELD if self.phase is Phase.YIELD else Phase.BACKOUT)
            return True
        for turn in (math.pi, 0.75 * math.pi, -0.75 * math.pi, 0.5 * math.pi, -0.5 * math.pi):
            heading = Pose2D(p.x, p.y, p.yaw + turn)
            if self._corridor_clear(heading, 1, d):
                self._last_peek = (now_s, p.x, p.y)
                self.peeks += 1
                self.follower.set_path([(p.x + d * math.cos(heading.yaw), p.y + d * math.sin(heading.yaw))])
                self._set_phase(Phase.YIELD if self.phase is Phase.YIELD else Phase.BACKOUT)
                return True
        return False

    def _corridor_clear(self, p: Pose2D, direction: int, length_m: float) -> bool:
        """Return True when the straight corridor of ``length_m`` ahead (or behind) is known free."""
        r = self.cfg.robot_radius_m
        pts = corridor_points(p, direction, r + 0.02, r - 0.05, r + length_m)
        band = self.cfg.planning
        return (
            check_corridor(self.map, self.swept, self.memory, pts, band.band_lo_m, band.band_hi_m)
            is Corridor.CLEAR
        )

    def _watch_stall(self, now_s: float, cmd: tuple[float, float]) -> None:
        """Detect pushing without moving (an unseen obstacle): back off and drop the goal."""
        p = self.pose
        if abs(cmd[0]) < 0.1:
            self._stall_ref = None
            return
        if self._stall_ref is None or math.hypot(p.x - self._stall_ref[1], p.y - self._stall_ref[2]) > 0.03:
            self._stall_ref = (now_s, p.x, p.y)
            return
        if now_s - self._stall_ref[0] >= self.cfg.stall_s:
            self.stalls += 1
            self._stall_ref = None
            if self.active is not None and self.phase is not Phase.YIELD:
                self._give_up(self.active, now_s)
                self.active = None
            self._yield = None
            sign = -1.0 if cmd[0] > 0 else 1.0
            self.follower.set_path(
                [(p.x + sign * 0.2 * math.cos(p.yaw), p.y + sign * 0.2 * math.sin(p.yaw))], reverse=cmd[0] > 0
            )
            self._set_phase(Phase.BACKOUT)

    def _watch_stuck(self, now_s: float, blocked: bool) -> None:
        """Replan, then give the goal up, when the look-ahead keeps the robot stopped (a yielding robot
        just holds: its hold ends by itself)."""
        if not blocked or self.phase is Phase.YIELD:
            self._blocked_since_s = None
            return
        if self._blocked_since_s is None:
            self._blocked_since_s = now_s
        waited = now_s - self._blocked_since_s
        abandon_s = self.cfg.robot_wait_abandon_s if self.waiting_on else self.cfg.stuck_abandon_s
        if waited >= abandon_s and self.active is not None:
            self._blocked_since_s = None
            self._give_up(self.active, now_s)
            self.active = None
            self._set_phase(Phase.SELECT)
        elif waited >= self.cfg.stuck_replan_s and now_s - self._last_plan_s >= self.cfg.stuck_replan_s:
            self._last_plan_s = now_s
            self._replan_active(now_s)

    # --- helpers --------------------------------------------------------------------------------------

    def _context(self, now_s: float) -> ExplorationContext:
        return ExplorationContext(self.map, self.pose, self.boundary, self.unreachable, now_s, self.rng)

    def _live_neighbours(self, now_s: float) -> list[tuple[str, Neighbour]]:
        limit = self.cfg.neighbour_timeout_s
        return [(k, n) for k, n in sorted(self.neighbours.items()) if now_s - n.stamp_s <= limit]

    def _neighbour_xy(self, now_s: float) -> list[tuple[float, float]]:
        return [n.xy for _, n in self._live_neighbours(now_s)]
