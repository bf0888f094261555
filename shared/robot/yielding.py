"""Making way for another robot (the right of way of right_of_way.py, carried out): when a robot has waited
on this one long enough, this one drives to the nearest spot clear of that robot's predicted path (past that
robot when there is none on this side), holds it until the robot has passed, and looks for a better spot if
it still waits, or if it gets no nearer to the spot (that spot is then left out for a while)."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from shared.control.waypoint_follower import Route
from shared.geometry import Pose2D
from shared.planning.planning_module import mark_discs
from shared.robot.map_planner import MapPlanner
from shared.robot.neighbours import Neighbour, NeighbourTable
from shared.robot.right_of_way import RightOfWaySettings, must_yield, polyline_points, yield_spot


@dataclass
class Yielding:
    """This robot makes way for ``other`` since ``since_s``; it last chose a spot at ``moved_s``."""

    other: str
    since_s: float
    moved_s: float
    spot: tuple[float, float] | None = None  # where it makes way (None: it stays put)
    nearest_m: float = math.inf  # the nearest it has come to the spot (m), at nearest_s
    nearest_s: float = 0.0


class HoldVerdict(enum.Enum):
    """What a yielding robot does next."""

    HOLD = "hold"  # stay (or keep driving to the spot)
    RETRY = "retry"  # the other robot still waits: choose a spot again from here
    END = "end"  # it has passed, left, or the hold took too long


class Yielder:
    """The yield in progress, if any, and the choice of where to make way."""

    def __init__(
        self,
        me: str,
        settings: RightOfWaySettings,
        resolution_m: float,
        maps: MapPlanner,
        neighbours: NeighbourTable,
    ) -> None:
        self.me = me
        self.settings = settings
        self.resolution_m = resolution_m
        self.maps = maps
        self.neighbours = neighbours
        self.current: Yielding | None = None
        self.spots_past = 0  # yields that made way past the other robot (no spot on this side)
        self.spots_given_up = 0  # spots it got no nearer to (see RightOfWaySettings.spot_stall_s)
        self._failed: list[tuple[tuple[float, float], float]] = []  # (spot, when it was given up)

    def asked_by(
        self, now_s: float, my_waiting_on: str, have_goal: bool = True
    ) -> tuple[str, Neighbour] | None:
        """Return the first live robot (by name) that has waited on this one for ``yield_after_s`` and
        has the right of way (``have_goal``: this robot pursues a goal), None if there is none."""
        for name, n in self.neighbours.live(now_s):
            if n.waiting_since_s is None or now_s - n.waiting_since_s < self.settings.yield_after_s:
                continue
            if must_yield(self.me, my_waiting_on, name, n.waiting_on, have_goal, n.goal_xy is not None):
                return name, n
        return None

    def begin(
        self, now_s: float, name: str, n: Neighbour, pose: Pose2D, since_s: float | None = None
    ) -> Route | None:
        """Start (or, with ``since_s``, renew) making way for robot ``name``; return the route to the spot
        clear of its way, None to stay put (no such spot, or no path to it)."""
        p = pose
        others = self.neighbours.xy(now_s)
        grid = self.maps.grid([(p.x, p.y), n.xy])
        failed, failed_r = self._recent_failures(now_s), self.settings.failed_spot_radius_m
        blocked = mark_discs(self.maps.blocked(grid, others), grid, failed, failed_r)
        path = self.predicted_path(n)
        spot = yield_spot(grid, blocked, (p.x, p.y), n.xy, path, self.settings)
        if spot is None:
            # No room on this side (a dead end that the other robot wants to enter): make way past it.
            # Meeting it, this robot waits on it too, and that robot, which has a goal, backs off
            # (must_yield). Office, 3 robots, seed 3: an idle robot in a pocket stayed put for 50 s, and the
            # robot that wanted in waited on it until it gave its goal up, three times.
            past = self.maps.blocked(grid, [xy for xy in others if xy != n.xy])
            past = mark_discs(past, grid, failed, failed_r)
            spot = yield_spot(grid, past, (p.x, p.y), n.xy, path, self.settings)
            self.spots_past += spot is not None
        nearest_m = math.inf if spot is None else math.hypot(spot[0] - p.x, spot[1] - p.y)
        self.current = Yielding(name, now_s if since_s is None else since_s, now_s, spot, nearest_m, now_s)
        if spot is None:
            return None
        plan = self.maps.plan((p.x, p.y), spot, others)
        if not plan.waypoints:
            return None
        first = plan.waypoints[0]
        behind = math.cos(math.atan2(first[1] - p.y, first[0] - p.x) - p.yaw) < 0.0
        return Route(plan.waypoints, reverse=behind)

    def predicted_path(self, n: Neighbour) -> np.ndarray:
        """Return points along the ways robot ``n`` may go: straight along its heading (the corridor its
        look-ahead watches), and its path to its goal as planned on this robot's map."""
        row, res = self.settings, self.resolution_m
        end = (n.xy[0] + row.path_horizon_m * math.cos(n.yaw), n.xy[1] + row.path_horizon_m * math.sin(n.yaw))
        ahead = polyline_points([n.xy, end], res, row.path_horizon_m)
        if n.goal_xy is None:
            return ahead
        plan = self.maps.plan(n.xy, n.goal_xy, [])
        if not plan.waypoints:
            return ahead
        return np.vstack([ahead, polyline_points([n.xy, *plan.waypoints], res, row.path_horizon_m)])

    def hold(self, now_s: float, pose: Pose2D, arrived: bool) -> HoldVerdict:
        """Judge the yield in progress; ``arrived``: the robot has reached its spot (or stays put).

        It ends once the other robot has passed or gone (or after ``hold_max_s``); if that robot still waits
        on this one ``yield_after_s`` after the spot was chosen, a better spot is chosen from here."""
        y, row = self.current, self.settings
        n = self.neighbours.get(y.other) if y is not None else None
        gone = self.neighbours.is_gone(n, now_s)
        if y is None or now_s - y.since_s >= row.hold_max_s or (arrived and gone):
            return HoldVerdict.END
        if not arrived and self._stalled(now_s, pose, y):
            self._failed.append((y.spot, now_s))
            self.spots_given_up += 1
            return HoldVerdict.RETRY
        if arrived and n.waiting_on == self.me:
            late = now_s - max(y.moved_s, n.waiting_since_s or 0.0) >= row.yield_after_s
            return HoldVerdict.RETRY if late else HoldVerdict.HOLD
        if arrived and pose.distance_to(*n.xy) >= row.pass_distance_m:
            return HoldVerdict.END
        return HoldVerdict.HOLD

    def _stalled(self, now_s: float, pose: Pose2D, y: Yielding) -> bool:
        """Return True when the robot has come no nearer to its spot for ``spot_stall_s``."""
        if y.spot is None:
            return False
        d = math.hypot(y.spot[0] - pose.x, y.spot[1] - pose.y)
        if d <= y.nearest_m - self.settings.spot_progress_m:
            y.nearest_m, y.nearest_s = d, now_s
        return now_s - y.nearest_s >= self.settings.spot_stall_s

    def _recent_failures(self, now_s: float) -> list[tuple[float, float]]:
        """Return the spots given up within ``failed_spot_memory_s`` (and forget the older ones)."""
        keep = self.settings.failed_spot_memory_s
        self._failed = [(xy, t) for xy, t in self._failed if now_s - t < keep]
        return [xy for xy, _ in self._failed]

    def retry(self, now_s: float, pose: Pose2D) -> Route | None:
        """Choose a spot again for the robot being yielded to, keeping when the yield began."""
        y = self.current
        return self.begin(now_s, y.other, self.neighbours.get(y.other), pose, since_s=y.since_s)

    def end(self) -> None:
        """Stop yielding."""
        self.current = None
