"""The robot system (thesis §4.3) as pure logic: inputs arrive through ``on_*`` methods, ``tick`` returns
the velocity command, and outgoing data waits in small outboxes for the service to publish.

Module order, as in the thesis: control (Algorithm 6 pose fusion) → mapping (integrate each depth frame at
the fused pose) → exploration (the strategy; Algorithms 1 and 4 for ``oens``) → planning (Algorithm 5: the
goal pursuit in goal_pursuit.py, over shared/planning/) → control (waypoint following). RobotSystem itself
is the phase machine; its collaborators decide, and it carries their decisions out:

* ``ClientModule`` (client_module.py): server goals, liveness and the goal multiplexer;
* ``GoalPursuit`` (goal_pursuit.py): the active goal, planning to it and giving it up;
* ``Yielder`` (yielding.py): making way for a robot that waits on this one;
* ``LookAhead`` and ``Peek`` (look_ahead.py, peek.py): what lies in the corridor about to be driven;
* ``StallWatch`` and ``StuckWatch`` (stall_watch.py, stuck_watch.py): pushing without moving, being held up.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from shared.body import RobotBody
from shared.boundary import Boundary
from shared.control.pose_fusion import FusionMode, PoseFusion
from shared.control.waypoint_follower import ControlLimits, Mode, Route, WaypointFollower
from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D, wrap_angle
from shared.mapping.voxel_map import VoxelMap
from shared.merging import CloudFrame, near_robots, split_robot_hits
from shared.planning.planning_module import PlanningModule, PlanningSettings
from shared.robot.client_module import ClientModule, GoalSource
from shared.robot.goal_pursuit import GoalPursuit, GoalReport, RobotBoxedInError
from shared.robot.look_ahead import LookAhead, LookAheadSettings
from shared.robot.map_planner import MapPlanner
from shared.robot.neighbours import NeighbourTable
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.peek import Peek, PeekSettings
from shared.robot.phase import Phase
from shared.robot.right_of_way import RightOfWaySettings
from shared.robot.safety import Corridor, CorridorProbe, CorridorSettings, SweptArea
from shared.robot.stall_watch import StallSettings, StallWatch
from shared.robot.stuck_watch import ProgressWatch, StuckAction, StuckWatch
from shared.robot.yielding import HoldVerdict, Yielder
from shared.sensor import SensorSpec, ranges_to_points
from shared.strategies.base import ExplorationStrategy

__all__ = ["Phase", "RobotConfig", "RobotMode", "RobotSystem"]

FULL_TURN_RAD = 2.0 * math.pi
MOVING = (Phase.FOLLOW, Phase.BACKOUT, Phase.YIELD)  # the phases in which the look-ahead guards the motion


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
    body: RobotBody = RobotBody()
    boundary_margin_m: float = 0.5
    peek_back_m: float = 0.3
    heading_tolerance_rad: float = 0.35
    min_escape_m: float = 0.15
    peek_interval_s: float = 6.0
    stall_s: float = 1.5
    corridor: CorridorSettings = CorridorSettings()
    look_ahead: LookAheadSettings = LookAheadSettings()
    peek: PeekSettings = PeekSettings()
    stall: StallSettings = StallSettings()
    fusion: FusionMode = FusionMode.RIGID  # Algorithm 6's correction (COMPONENTWISE: the thesis's sum)

    def __post_init__(self) -> None:
        if self.planning.body != self.body:
            raise ValueError("RobotConfig: the planner must inflate by the robot's own body (planning.body)")


class RobotMode(StrEnum):
    """The mode a robot reports to the fleet; the values are the wire strings."""

    SERVER = "server"
    MANUAL = "manual"
    LOCAL = "local"
    IDLE = "idle"
    DONE = "done"


class RobotSystem:
    """One robot's exploration stack, with no I/O: the phase machine over its collaborators.

    Size: over 20 methods and 250 lines, since 12 methods are the service's inputs and outputs (mostly
    one-line delegations); the others are the constructor, the fault recovery and the phase machine, whose
    methods each carry out one collaborator's decision."""

    def __init__(self, cfg: RobotConfig, strategy: ExplorationStrategy, seed: int = 0) -> None:
        self.cfg = cfg
        self.strategy = strategy
        self.rng = np.random.default_rng(seed)
        self.fusion = PoseFusion(cfg.fusion)
        self.map = VoxelMap(resolution_m=cfg.map_resolution_m)
        self.planner = PlanningModule(cfg.planning)
        tolerance = strategy.heading_tolerance_rad
        self.follower = WaypointFollower(
            cfg.limits, heading_tolerance_rad=cfg.heading_tolerance_rad if tolerance is None else tolerance
        )
        self.unreachable = GoalSet(cfg.unreachable_tolerance_m)
        self.client = ClientModule(cfg.name, cfg.initial_pose_fleet, cfg.server_timeout_s)
        self.neighbours = NeighbourTable(cfg.name, cfg.initial_pose_fleet, cfg.neighbour_timeout_s)
        self.swept = SweptArea(cfg.map_resolution_m, cfg.body.radius_m)
        band = (cfg.planning.band_lo_m, cfg.planning.band_hi_m)
        self.memory = ObstacleMemory(cfg.map_resolution_m, *band)
        boundary = Boundary(cfg.area_fleet, cfg.initial_pose_fleet.inverse())
        self.maps = MapPlanner(self.planner, self.map, self.memory, self.swept, boundary)
        self.pursuit = GoalPursuit(
            strategy, self.client, self.maps, self.fusion, self.neighbours, self.unreachable, self.rng,
            cfg.max_goal_tries, cfg.min_escape_m,
        )
        self.yielder = Yielder(cfg.name, cfg.right_of_way, cfg.map_resolution_m, self.maps, self.neighbours)
        probe = CorridorProbe(self.map, self.swept, self.memory, band, cfg.body.radius_m, cfg.corridor)
        self.look_ahead = LookAhead(probe, cfg.body.radius_m, cfg.limits, cfg.look_ahead)
        self.peek = Peek(probe, cfg.peek_back_m, cfg.peek_interval_s, cfg.peek)
        self.stall_watch = StallWatch(cfg.stall_s, cfg.stall)
        self.stuck_watch = StuckWatch(cfg.stuck_replan_s, cfg.stuck_abandon_s, cfg.robot_wait_abandon_s)
        self.progress_watch = ProgressWatch()
        self.recoveries = 0  # times it made no progress while goals were left, and backed out
        self.last_recovery_s: float | None = None
        self.phase = Phase.START
        self.frames_integrated = 0  # also the sequence number of the last cloud frame
        self.peer_trail_cells_cleared = 0  # memory columns forgotten along peers' trails once placed
        self.peer_trail_voxels_forgotten = 0  # and the map's occupied voxels there (made unknown)
        self.stalls = self.peeks = self.boxed_in = self.yields = 0
        self.unseen_drops = 0  # goals given up because the way stayed unknown after a peek (see _look_ahead)
        self.faced_unseen_way = 0  # reverse drives turned to face a way it had not seen (see _look_ahead)
        self.aligned_for_unseen_way = 0  # turns to face the way squarely before giving it up (_look_ahead)
        self.hints_left = 0  # server's ways given up for the own map's plan, held up by a robot on them
        self.waiting_on = ""  # the robot that stops this one's look-ahead right now

    # --- inputs -------------------------------------------------------------------------------------

    @property
    def pose(self) -> Pose2D:
        """Return the fused pose (Algorithm 6) in the robot's own frame."""
        return self.fusion.fused()

    def on_odometry(
        self, pose: Pose2D, stamp_s: float | None = None, v_mps: float = 0.0, w_radps: float = 0.0
    ) -> None:
        """Take a high-rate odometry pose, with its stamp and measured twist when known."""
        self.fusion.on_odometry(pose, stamp_s, v_mps, w_radps)

    def on_slam(self, pose: Pose2D) -> None:
        """Take a low-rate SLAM pose."""
        self.fusion.on_slam(pose)

    def on_depth(self, stamp_s: float, ranges_m: np.ndarray) -> CloudFrame:
        """Integrate one depth frame at the fused pose and return it as a cloud frame for the server; the
        other robots' bodies are cut out of it first (they are no obstacles)."""
        p, body = self.fusion.fused_at(stamp_s), self.cfg.body  # where the robot was when it was taken
        origin, hits, ends = ranges_to_points(self.cfg.sensor, ranges_m, p.x, p.y, p.yaw)
        others = self.neighbours.xy(stamp_s)
        height = body.filter_height_m()
        hits, free_ends = split_robot_hits(origin, hits, others, body.filter_radius_m(), height)
        if len(free_ends):
            ends = np.concatenate([ends, free_ends])
        self.map.insert_scan(origin, hits, ends)
        self.memory.add_hits(hits[~near_robots(hits, others, body.memory_filter_radius_m(), height)])
        self.frames_integrated += 1
        seq, hits, ends = self.frames_integrated, hits.astype(np.float32), ends.astype(np.float32)
        return CloudFrame(self.cfg.name, seq, stamp_s, origin, hits, ends, p)

    def on_goals(
        self, now_s: float, goals: dict, manual: list[str], done: bool, yaws: dict | None = None,
        routes: dict | None = None, narrow_routes: Collection[str] = (),
    ) -> None:
        """Take the server's goals message; widen the boundary so this robot's goal fits (Fig. 4.15)."""
        goal = self.client.on_goals(now_s, goals, manual, done, yaws, routes, narrow_routes)
        if goal is not None:
            self.maps.boundary = self.maps.boundary.widened_to(goal[0], goal[1], self.cfg.boundary_margin_m)

    def on_neighbour(
        self, name: str, initial_pose_fleet: Pose2D, pose_own: Pose2D, stamp_s: float,
        goal_own: tuple | None = None, waiting_on: str = "",
    ) -> None:
        """Take another robot's report (pose and goal in its own frame, the robot it waits on)."""
        self.neighbours.report(name, initial_pose_fleet, pose_own, stamp_s, goal_own, waiting_on)

    def forget_peer_trail(self, initial_pose_fleet: Pose2D, trail_own: np.ndarray) -> int:
        """Forget the sticky memory along a peer's trail (N, 2 positions in the peer's own frame, heard while
        it could not be placed, so its body entered the memory) now that its start is known; return how many
        remembered columns were cleared."""
        xy = np.asarray(trail_own, dtype=np.float64).reshape(-1, 2)
        own = self.neighbours.from_peer(initial_pose_fleet).transform_points(xy)
        radius_m = self.cfg.body.trail_clear_radius_m()
        cleared = self.memory.forget_within(own, radius_m)
        self.peer_trail_cells_cleared += cleared
        # The map's occupied voxels there are the body too: a peer seen at its start stayed a wall in the map
        # after the memory forgot it, and a robot beside it kept to a gap at the wall for 100 s (office, 3
        # robots, unknown poses, seed 3; registration FINDINGS, session 12).
        band = (self.cfg.planning.band_lo_m, self.cfg.planning.band_hi_m)
        self.peer_trail_voxels_forgotten += self.map.forget_occupied_within(own, radius_m, *band)
        return cleared

    def forget_neighbour(self, name: str) -> None:
        """Drop a robot that left the fleet."""
        self.neighbours.forget(name)

    def set_area(self, box: Aabb, box_frame_fleet: Pose2D | None = None) -> None:
        """Replace the exploration boundary at run time: ``box`` is axis-aligned in a frame whose pose in
        the fleet frame is ``box_frame_fleet`` (the root robot's initial pose for an operator boundary)."""
        T_local_box = self.cfg.initial_pose_fleet.inverse().compose(box_frame_fleet or Pose2D())
        self.maps.boundary = Boundary(box, T_local_box)
        if self.phase is Phase.DONE:
            self.phase = Phase.SELECT

    # --- outputs ------------------------------------------------------------------------------------

    def take_unreachable_reports(self) -> list[GoalReport]:
        """Return and clear the server goals this robot will not pursue again, each with its reason."""
        return self.pursuit.take_unreachable_reports()

    @property
    def mode(self) -> RobotMode:
        """Return the mode reported to the fleet: server, manual, local, idle or done."""
        if self.phase is Phase.DONE:
            return RobotMode.DONE
        a = self.pursuit.active
        return RobotMode.IDLE if a is None else RobotMode(a.source)

    @property
    def goal(self) -> np.ndarray | None:
        """Return the goal being pursued, if any."""
        a = self.pursuit.active
        return None if a is None else a.goal

    # --- the loop -----------------------------------------------------------------------------------

    def tick(self, now_s: float, dt_s: float) -> tuple[float, float]:
        """Advance the robot's logic by one control period and return the (v, ω) command."""
        p = self.pose
        self.swept.add(p.x, p.y)
        if not self._right_of_way(now_s):
            self._advance(now_s)
        blocked = self._look_ahead(now_s)
        self._watch_stuck(now_s, blocked)
        self._watch_progress(now_s)
        backing = self.follower.mode is Mode.BACKWARD  # the direction _look_ahead checked
        cmd = self.follower.update(
            self.pose, dt_s, blocked_ahead=blocked and not backing, blocked_behind=blocked and backing
        )
        self._watch_stall(now_s, cmd)
        return cmd

    def recover(self) -> None:
        """Return to a safe state after a fault in the logic: stop, keep no goal, and select one again."""
        self.pursuit.active = None
        self.yielder.end()
        self._enter(Phase.SELECT)

    def _advance(self, now_s: float) -> None:
        """Move the exploration loop on by one step of its current phase."""
        if self.phase is Phase.START:
            self._enter(Phase.SCAN if self.cfg.scan_at_start else Phase.SELECT)
        elif self.phase in (Phase.SCAN, Phase.BACKOUT, Phase.TURN):
            if self.follower.done:
                self._motion_done(now_s)
        elif self.phase is Phase.FOLLOW and self.follower.done:
            self._motion_done(now_s)
        elif now_s - self.pursuit.last_plan_s >= self.cfg.replan_period_s or self.phase is Phase.SELECT:
            self._plan_step_safely(now_s)

    def _enter(self, phase: Phase, route: Route | None = None) -> None:
        """Enter ``phase``, following ``route`` if one is given. Entry actions: SCAN turns a full circle in
        place; WAIT, DONE and SELECT stand still, so they drop the follower's task."""
        if route is not None:
            self.follower.follow(route)
        elif phase is Phase.SCAN:
            self.follower.rotate_by(FULL_TURN_RAD)
        self.phase = phase
        if phase in (Phase.WAIT, Phase.DONE, Phase.SELECT):
            self.follower.clear()

    def _motion_done(self, now_s: float) -> None:
        """The follower's task is over. At the end of a path, turn to a goal's yaw when it has one, else
        scan at a server goal (or when the strategy scans) or finish the goal; a scan or turn finishes its
        goal; then select the next one."""
        a = self.pursuit.active
        if self.phase is Phase.FOLLOW and a is not None and a.yaw_rad is not None:
            self.follower.rotate_by(wrap_angle(a.yaw_rad - self.pose.yaw))
            self._enter(Phase.TURN)
            return
        scans = a is not None and (a.source is GoalSource.SERVER or self.strategy.scan_on_arrival)
        if self.phase is Phase.FOLLOW and scans:
            self._enter(Phase.SCAN)
            return
        if self.phase in (Phase.FOLLOW, Phase.SCAN, Phase.TURN):
            self.pursuit.finish()
        self._enter(Phase.SELECT)
        self._plan_step_safely(now_s)

    def _plan_step_safely(self, now_s: float) -> None:
        """Run a planning step; when the robot is boxed in, turn a full scan to refresh its map instead."""
        try:
            following = self.phase is Phase.FOLLOW
            outcome = self.pursuit.step(now_s, following, self.follower.remaining_waypoints)
        except RobotBoxedInError:
            self.boxed_in += 1
            self._enter(Phase.SCAN)
            return
        if outcome is not None:
            self._enter(*outcome)

    # --- right of way and the motion guards ---------------------------------------------------------

    def _right_of_way(self, now_s: float) -> bool:
        """Hold a yield in progress, or begin one for a robot that has waited on this one long enough;
        True when the robot yields (the exploration loop then pauses)."""
        if self.phase is Phase.YIELD:
            verdict = self.yielder.hold(now_s, self.pose, arrived=self.follower.done)
            if verdict is HoldVerdict.END:
                self.yielder.end()
                self._enter(Phase.SELECT)
                self._plan_step_safely(now_s)
            elif verdict is HoldVerdict.RETRY:
                self._enter(Phase.YIELD, self.yielder.retry(now_s, self.pose))
            return True
        if self.phase in (Phase.START, Phase.SCAN, Phase.BACKOUT, Phase.TURN):
            return False
        asked = self.yielder.asked_by(now_s, self.waiting_on, self.pursuit.active is not None)
        if asked is None:
            return False
        self.yields += 1
        self._enter(Phase.YIELD, self.yielder.begin(now_s, *asked, self.pose))
        return True

    def _look_ahead(self, now_s: float) -> bool:
        """Return True when the robot must not drive on: the corridor it moves into is blocked, or unknown
        and the robot backs up to look at it first."""
        self.waiting_on = ""
        self.peek.track(self.pose)
        direction = self.follower.mode.direction
        if self.phase not in MOVING or direction == 0:
            return False
        p = self.pose
        active = self.pursuit.active
        self.look_ahead.probe.see_way(None if active is None else active.hint)  # floor the fleet has seen
        # The waypoint it drives toward, not one it stands on: a fresh plan begins at the robot's own cell,
        # which shrank the corridor to nothing for the plan's first tick and restarted the stuck watch at
        # every replan (a robot faced a blocked waypoint for 60 s: see the registration FINDINGS, session 12).
        waypoint = self.follower.next_waypoint(p)
        verdict = self.look_ahead.check(p, direction, waypoint, self.neighbours.live(now_s))
        if verdict.robot is not None:
            self.waiting_on = verdict.robot
            return True
        if verdict.state is Corridor.UNKNOWN and direction == -1:
            # Backing into floor it has not seen (the sensor looks ahead): turn to face that way first. The
            # disc body turns in place without sweeping new floor, and the look-ahead then guards the way as
            # any forward drive, peeks included. hostel-unseen, burgard, 2 robots, seed 1: a robot making way
            # for the other backed 0.6 m at 0.4 m/s into an unknown corridor and hit the wall (session 19).
            self.follower.face_forward()
            self.faced_unseen_way += 1
            return True
        if verdict.state is Corridor.UNKNOWN and direction == 1:
            if not self.peek.may_peek(now_s, p):
                # Round its start no look from here can see that floor, and a robot that had peeked there
                # could not move far enough to peek again: it stood 190 s beside its start
                # (library-unseen, 2 robots, seed 3, unknown poses: registration FINDINGS, session 15).
                if self._in_start_dead_zone(p):
                    return False
                if self.strategy.drops_unseen_way_at_once and self.pursuit.active is not None:
                    if not self.follower.aligned(p):
                        # Driving on at an angle to the way, the corridor along its heading reaches floor
                        # beside the way: face the way first (campus, 8 robots, seed 5: a robot in a doorway
                        # gave up goal after goal for 45 s over floor beside its way, session 26).
                        self.follower.align()
                        self.aligned_for_unseen_way += 1
                        return True
                    self._drop_unseen_way(now_s)
                return True  # looked from here just now: wait; the stuck watch replans or gives up
            # Step back to look. With no known-free way to step to, it goes on only in the sensor's dead zone
            # round its start, where nothing could have been seen yet; elsewhere it waits (the stuck watch
            # replans, then gives the goal up): office, 3 robots, seed 1, a robot in the pocket behind a
            # cabinet drove on into an unknown corridor and hit the cabinet's corner.
            route = self.peek.move(now_s, p)
            if route is None:
                return not self._in_start_dead_zone(p)
            self.peeks += 1
            self._enter(Phase.YIELD if self.phase is Phase.YIELD else Phase.BACKOUT, route)
            return True
        return verdict.state is Corridor.BLOCKED

    def _in_start_dead_zone(self, p: Pose2D) -> bool:
        """Return True within the depth sensor's minimum range (plus the body) of the start, the own frame's
        origin: the floor there was never in view."""
        return math.hypot(p.x, p.y) <= self.cfg.sensor.min_range_m + self.cfg.body.radius_m

    def _drop_unseen_way(self, now_s: float) -> None:
        """The way ahead stayed unknown after a peek from here: give the goal up and select another now
        (counted in ``unseen_drops``; the summary counts the goal as dropped for "other")."""
        self.unseen_drops += 1
        self.pursuit.abandon(now_s)
        self.yielder.end()
        self._enter(Phase.SELECT)

    def _leave_hint_for_robot(self) -> None:
        """Held up by another robot on the server's way: plan on this robot's own map from now on for this
        goal. The robot it waits on made way for the path it predicts from its own map, not for the server's
        way (thesis-multi, 2 robots, seed 4: one waited on the other for 34 s, session 26)."""
        active = self.pursuit.active
        if self.waiting_on and active is not None and active.hint is not None:
            active.hint = None
            self.hints_left += 1

    def _watch_stall(self, now_s: float, cmd: tuple[float, float]) -> None:
        """Pushing without moving (an unseen obstacle): back off and drop the goal (a yielding robot keeps
        it, and stops yielding)."""
        p = self.pose
        if not self.stall_watch.update(now_s, p, cmd[0]):
            return
        self.stalls += 1
        if self.phase is not Phase.YIELD:
            self.pursuit.abandon(now_s)
        self.yielder.end()
        self._enter(Phase.BACKOUT, self.stall_watch.back_off(p, cmd[0]))

    def _watch_progress(self, now_s: float) -> None:
        """No progress for a minute while goals are left (wedged in a gap, or looping between a stall's
        back-off and the same goal): give the goal up, back out the way the robot came, then select another
        goal; counted in ``recoveries`` with the time in ``last_recovery_s``."""
        p = self.pose
        working = self.phase not in (Phase.START, Phase.DONE, Phase.WAIT)
        if not self.progress_watch.update(now_s, p.x, p.y, working):
            return
        self.recoveries += 1
        self.last_recovery_s = now_s
        self.pursuit.abandon(now_s)
        self.yielder.end()
        way = self.progress_watch.way_back(p.x, p.y)
        if way:
            self._enter(Phase.BACKOUT, Route(way, reverse=True))
        else:
            self._enter(Phase.SCAN)

    def _watch_stuck(self, now_s: float, blocked: bool) -> None:
        """Replan, then give the goal up, when the look-ahead keeps the robot stopped (a yielding robot
        just holds: its hold ends by itself)."""
        held, goal = blocked and self.phase is not Phase.YIELD, self.pursuit.active is not None
        # Turning in place on the way tells nothing about the block (the look-ahead checks no corridor then),
        # so it is no release of the hold either.
        turning = self.phase is Phase.FOLLOW and self.follower.mode is Mode.ROTATE
        action = self.stuck_watch.update(
            now_s, held, bool(self.waiting_on), goal, self.pursuit.last_plan_s, turning=turning
        )
        if self.waiting_on and self.stuck_watch.held_for_s(now_s) >= self.cfg.stuck_replan_s:
            self._leave_hint_for_robot()  # the next planning round plans on the own map
        if action is StuckAction.ABANDON:
            self.pursuit.abandon(now_s)
            self._enter(Phase.SELECT)
        elif action is StuckAction.REPLAN:
            try:
                outcome = self.pursuit.replan_now(now_s)
            except RobotBoxedInError:  # as in a planning step: refresh the map, it is no fault of the goal
                self.boxed_in += 1
                outcome = Phase.SCAN, None
            if outcome is not None:
                self._enter(*outcome)
