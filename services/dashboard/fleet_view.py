"""The dashboard's picture of the fleet, kept from the bus: robot states and trails, goals, the boundary in
force, the evaluator's measures and liveliness; on-demand queries of the server; the operator's writes.

Every position it hands out is in the root robot's map frame. A robot's StateMsg pose is in its own frame;
``T_root_robot`` comes from both robots' initial poses (eq. 4.2). The root's name is the server's (from its
status), else the first robot by name. Bus callbacks arrive on transport threads: all state sits behind
one lock, and callbacks never block.
"""

from __future__ import annotations

import json
import logging
import math
import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import msgpack
import numpy as np

from services.common import refused_for_another
from shared.bus.base import Bus, BusClosedError, Handle, Sample
from shared.bus.keys import Keys
from shared.geometry import Pose2D
from shared.merging import relative_transform
from shared.messages import (
    BoundaryMsg,
    FramesMsg,
    GoalsMsg,
    ManualGoalMsg,
    MetricsMsg,
    RejectCounter,
    StateMsg,
    decode_or_count,
)

log = logging.getLogger("octofleet.dashboard")

TRAIL_STEP_M = 0.02  # a new trail point once the robot moved this far
MAX_HISTORY = 20_000
MAX_MAP_CELLS = 16_000_000
MAX_VOXELS = 16_000_000  # occupied voxels in one map_voxels reply
MAX_VOXEL_INDEX = 2**31  # |global voxel index|: 100 km at 5 cm


@dataclass
class RobotTrack:
    """What the dashboard knows about one robot; poses in the robot's own frame."""

    name: str
    initial_pose: Pose2D
    pose_own: Pose2D
    v_mps: float
    mode: str
    goal_own: tuple[float, float, float] | None
    stamp_s: float
    trail_own: deque[tuple[float, float]] = field(default_factory=deque)
    frame_known: bool = True  # False: its start is unknown; the server places it (server/frames)


@dataclass(frozen=True)
class Map2D:
    """A top-down occupancy grid: cells[i, j] covers x = origin.x + i·res, y = origin.y + j·res."""

    cells: np.ndarray
    origin: tuple[float, float]
    res: float


@dataclass(frozen=True)
class Voxels:
    """Occupied voxels of the merged map: global indices (N, 3) int64 on OctoMap's key grid, root frame;
    voxel i has its centre at (i + 0.5) · res metres."""

    index: np.ndarray
    res: float


def _pose(p: Pose2D) -> dict:
    """Return a pose as a JSON object."""
    return {"x": p.x, "y": p.y, "yaw": p.yaw}


class FleetView:
    """Subscribes to the fleet's keys and answers the dashboard's questions, thread-safely."""

    def __init__(self, bus: Bus, fleet: str, trail_len: int = 300, query_timeout_s: float = 1.0) -> None:
        self.bus = bus
        self.keys = k = Keys(fleet)
        self.trail_len = trail_len
        self.query_timeout_s = query_timeout_s
        self.rejects = RejectCounter(log)
        self._lock = threading.RLock()
        self._robots: dict[str, RobotTrack] = {}
        self._alive: set[str] = set()
        self._goals: GoalsMsg | None = None
        self._boundary: BoundaryMsg | None = None
        self._metrics: dict | None = None
        self._history: deque[tuple[float, float]] = deque(maxlen=MAX_HISTORY)
        self._status: dict | None = None
        self._handles: list[Handle] = []
        self._subscribe(k.robot_state("*"), StateMsg, self._on_state)
        self._subscribe(k.server_goals, GoalsMsg, self._on_goals)
        self._subscribe(k.server_boundary, BoundaryMsg, self._on_boundary)
        self._frames: FramesMsg | None = None  # initial poses unknown: where the server placed each robot
        self._subscribe(k.server_frames, FramesMsg, self._on_frames)
        self._subscribe(k.evaluator_metrics, MetricsMsg, self._on_metrics)
        self._handles.append(bus.subscribe_liveliness(k.alive_all, self._on_alive))
        self._handles.append(bus.declare_liveliness(k.alive_dashboard))

    # --- bus inputs -----------------------------------------------------------------------------------

    def _subscribe(self, key_expr: str, cls: type, handler: Callable) -> None:
        """Decode samples on ``key_expr`` as ``cls`` (counting rejects) and apply them under the lock."""

        def on_sample(sample: Sample) -> None:
            msg = decode_or_count(cls, sample, self.rejects)
            if msg is not None and not refused_for_another(sample.key, msg, self.rejects):
                with self._lock:
                    handler(sample.key, msg)

        self._handles.append(self.bus.subscribe(key_expr, on_sample))

    def _on_state(self, key: str, msg: StateMsg) -> None:
        t = self._robots.get(msg.robot)
        initial = Pose2D(*msg.initial_pose)
        if t is None or t.initial_pose != initial:
            t = RobotTrack(msg.robot, initial, Pose2D(), 0.0, "", None, 0.0, deque(maxlen=self.trail_len))
            self._robots[msg.robot] = t
        t.frame_known = msg.frame_known is not False
        t.pose_own, t.v_mps, t.mode, t.goal_own, t.stamp_s = (
            Pose2D(*msg.pose),
            msg.v_mps,
            msg.mode,
            msg.goal,
            msg.stamp_s,
        )
        last = t.trail_own[-1] if t.trail_own else None
        if last is None or math.hypot(msg.pose[0] - last[0], msg.pose[1] - last[1]) >= TRAIL_STEP_M:
            t.trail_own.append((msg.pose[0], msg.pose[1]))

    def _on_goals(self, key: str, msg: GoalsMsg) -> None:
        self._goals = msg

    def _on_frames(self, key: str, msg: FramesMsg) -> None:
        self._frames = msg

    def merge_state(self, name: str) -> str:
        """Return a robot's merge state: known, unmerged, merged or withdrawn (known: no server/frames)."""
        if self._frames is None:
            return "known"
        return self._frames.states.get(name, "known")

    def _start(self, t: RobotTrack) -> Pose2D:
        """Return a robot's start in the fleet frame: its own, or where the server placed it (unplaced: its
        reported one, drawn at the root's start)."""
        if t.frame_known or self._frames is None:
            return t.initial_pose
        est = self._frames.starts.get(t.name)
        return t.initial_pose if est is None else Pose2D(*est)

    def _on_boundary(self, key: str, msg: BoundaryMsg) -> None:
        self._boundary = msg

    def _on_metrics(self, key: str, msg: MetricsMsg) -> None:
        try:
            body = json.loads(msg.body_json)
            pct = float(body["explored_percent"])
        except (ValueError, KeyError, TypeError):
            self.rejects.record(key, "metrics: not a measures object")
            return
        if self._history and msg.sim_s < self._history[-1][0]:
            self._history.clear()  # a new run
        self._metrics = body
        self._history.append((msg.sim_s, pct))

    def _on_alive(self, key: str, alive: bool) -> None:
        rel = self.keys.relative(key) or key
        with self._lock:
            if alive:
                self._alive.add(rel)
                return
            self._alive.discard(rel)
            if rel.startswith("alive/robot/"):
                self._robots.pop(rel.rsplit("/", 1)[-1], None)

    # --- frames ---------------------------------------------------------------------------------------

    def root_name(self) -> str | None:
        """Return the root robot's name: the server's, else the first known robot by name."""
        with self._lock:
            root = (self._status or {}).get("root")
            if isinstance(root, str) and (root in self._robots or not self._robots):
                return root
            return min(self._robots) if self._robots else None

    def _root_initial(self) -> Pose2D | None:
        root = self.root_name()
        t = self._robots.get(root) if root else None
        return t.initial_pose if t else None

    def _root_transform(self, t: RobotTrack, root_initial: Pose2D | None) -> Pose2D:
        return relative_transform(root_initial, self._start(t)) if root_initial else Pose2D()

    # --- reads ----------------------------------------------------------------------------------------

    def robot_names(self) -> list[str]:
        """Return the names of the robots in view, sorted."""
        with self._lock:
            return sorted(self._robots)

    def robots(self, trail: int = 0) -> list[dict]:
        """Return every robot's view (root frame), sorted by name, with up to ``trail`` trail points."""
        with self._lock:
            root_initial = self._root_initial()
            return [self._robot_dict(self._robots[n], root_initial, trail) for n in sorted(self._robots)]

    def robot(self, name: str, trail: int = 0) -> dict | None:
        """Return one robot's view, or None for a robot not in the fleet."""
        with self._lock:
            t = self._robots.get(name)
            return None if t is None else self._robot_dict(t, self._root_initial(), trail)

    def _robot_dict(self, t: RobotTrack, root_initial: Pose2D | None, trail: int) -> dict:
        T = self._root_transform(t, root_initial)
        goal = None
        if t.goal_own is not None:
            gx, gy = T.transform_point(t.goal_own[0], t.goal_own[1])
            goal = {"x": gx, "y": gy, "z": t.goal_own[2]}
        out = {
            "name": t.name,
            "alive": f"alive/robot/{t.name}" in self._alive,
            "state": t.mode,
            "pose": _pose(T.compose(t.pose_own)),
            "goal": goal,
            "manual": bool(self._goals and t.name in self._goals.manual),
            "v_mps": t.v_mps,
            "stamp_s": t.stamp_s,
            "measures": self._measures(t.name),
            "merge": self.merge_state(t.name),
        }
        if trail > 0:
            pts = list(t.trail_own)[-trail:]
            out["trail"] = [[round(v, 3) for v in T.transform_point(x, y)] for x, y in pts]
        return out

    def _measures(self, name: str) -> dict | None:
        for row in (self._metrics or {}).get("per_robot", []):
            if isinstance(row, dict) and row.get("name") == name:
                return {k: v for k, v in row.items() if k != "name"}
        return None

    def boundary(self) -> dict | None:
        """Return the boundary the server last published: its box and four corners in the root frame."""
        with self._lock:
            b, root_initial = self._boundary, self._root_initial()
        if b is None:
            return None
        frame = Pose2D(*b.frame_pose)
        T = root_initial.inverse().compose(frame) if root_initial else Pose2D()
        lo, hi = b.min, b.max
        corners = ((lo[0], lo[1]), (hi[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]))
        return {
            "min": list(lo),
            "max": list(hi),
            "frame_pose": list(b.frame_pose),
            "corners": [list(T.transform_point(x, y)) for x, y in corners],
        }

    def metrics(self) -> dict | None:
        """Return the evaluator's last measures, or None before any arrived."""
        with self._lock:
            return None if self._metrics is None else dict(self._metrics)

    def history(self, since_s: float = 0.0, max_points: int = 0) -> list[list[float]]:
        """Return [sim s, explored %] pairs from ``since_s``, evenly thinned to ``max_points`` (0: all)."""
        with self._lock:
            rows = [[t, p] for t, p in self._history if t >= since_s]
        if max_points and len(rows) > max_points:
            step = math.ceil(len(rows) / max_points)
            rows = rows[::step] + ([rows[-1]] if (len(rows) - 1) % step else [])
        return rows

    def alive(self) -> dict:
        """Return which services hold liveliness tokens."""
        with self._lock:
            alive = set(self._alive)
        robots = sorted(a.rsplit("/", 1)[-1] for a in alive if a.startswith("alive/robot/"))
        return {s: f"alive/{s}" in alive for s in ("server", "sim", "evaluator")} | {"robots": robots}

    def manual(self) -> list[str]:
        """Return the robots the server is steering with a manual goal."""
        with self._lock:
            return list(self._goals.manual) if self._goals else []

    def last_status(self) -> dict | None:
        """Return the server status from the last successful query."""
        with self._lock:
            return self._status

    # --- queries --------------------------------------------------------------------------------------

    def _query(self, key: str) -> bytes | None:
        """Return the first reply's payload to a get on ``key``, or None (no reply, timeout, closed bus)."""
        try:
            replies = self.bus.get(key, timeout_s=self.query_timeout_s)
        except BusClosedError:
            return None
        return replies[0].payload if replies else None

    def server_status(self) -> dict | None:
        """Query the server's status (cached for ``root_name``); None when it does not answer."""
        raw = self._query(self.keys.server_status)
        try:
            status = json.loads(raw) if raw is not None else None
        except ValueError:
            self.rejects.record(self.keys.server_status, "status: not JSON")
            status = None
        if not isinstance(status, dict):
            return None
        with self._lock:
            self._status = status
        return status

    def map_bt(self) -> bytes | None:
        """Query the merged map as OctoMap .bt bytes; None when the server does not answer."""
        return self._query(self.keys.server_map_bt)

    def map2d(self) -> Map2D | None:
        """Query the merged map's top-down occupancy; None when the server does not answer properly."""
        key = self.keys.server_map2d
        raw = self._query(key)
        if raw is None:
            return None
        try:
            return _decode_map2d(raw)
        except (ValueError, KeyError, TypeError, OverflowError, msgpack.UnpackException) as exc:
            self.rejects.record(key, "map2d: malformed", str(exc)[:80])
            return None

    def map_voxels(self) -> Voxels | None:
        """Query the merged map's occupied voxels; None when the server does not answer properly."""
        key = self.keys.server_map_voxels
        raw = self._query(key)
        if raw is None:
            return None
        try:
            return _decode_voxels(raw)
        except (ValueError, KeyError, TypeError, OverflowError, msgpack.UnpackException) as exc:
            self.rejects.record(key, "map_voxels: malformed", str(exc)[:80])
            return None

    # --- writes ---------------------------------------------------------------------------------------

    def send_goal(self, name: str, goal: tuple[float, float, float] | None) -> bool:
        """Publish a manual goal (root frame) for ``name``, or clear it with None; False if not in view."""
        with self._lock:
            if name not in self._robots:
                return False
        self.bus.put(self.keys.ops_goal(name), ManualGoalMsg(name, goal).encode())
        return True

    def set_boundary(self, lo: tuple[float, float, float], hi: tuple[float, float, float]) -> BoundaryMsg:
        """Publish the exploration boundary (root frame). Raises MessageError unless max > min."""
        msg = BoundaryMsg(lo, hi)
        self.bus.put(self.keys.ops_boundary, msg.encode())
        return msg

    def close(self) -> None:
        """Undeclare every subscription and the liveliness token."""
        for h in self._handles:
            h.undeclare()
        self._handles.clear()


def _decode_map2d(raw: bytes) -> Map2D:
    """Decode and check the server's map2d reply. Raises ValueError/KeyError/TypeError/OverflowError (an
    infinite shape)."""
    d = msgpack.unpackb(raw, raw=False)
    if d["v"] != 1:
        raise ValueError(f"map2d version {d['v']!r}")
    nx, ny = (int(v) for v in d["shape"])
    if nx < 0 or ny < 0 or nx * ny > MAX_MAP_CELLS:
        raise ValueError(f"map2d shape {nx}x{ny}")
    cells = np.frombuffer(d["cells"], dtype=np.int8)
    if cells.size != nx * ny:
        raise ValueError("map2d cells do not match the shape")
    res = float(d["res"])
    origin = (float(d["origin"][0]), float(d["origin"][1]))
    if not (res > 0 and all(math.isfinite(v) for v in (res, *origin))):
        raise ValueError("map2d resolution or origin not finite")
    return Map2D(cells.reshape(nx, ny), origin, res)


def _decode_voxels(raw: bytes) -> Voxels:
    """Decode and check the server's map_voxels reply. Raises ValueError/KeyError/TypeError/OverflowError."""
    d = msgpack.unpackb(raw, raw=False)
    if d["v"] != 1:
        raise ValueError(f"map_voxels version {d['v']!r}")
    shape, lo = [int(v) for v in d["shape"]], [int(v) for v in d["lo"]]
    if len(shape) != 3 or len(lo) != 3 or min(shape) < 0 or math.prod(shape) >= 2**32:
        raise ValueError(f"map_voxels box shape {shape}")
    if max(abs(v) for v in lo) > MAX_VOXEL_INDEX:
        raise ValueError(f"map_voxels box corner {lo}")
    if not isinstance(d["idx"], bytes):
        raise TypeError("map_voxels indices are not bytes")
    flat = np.frombuffer(d["idx"], dtype="<u4")
    if flat.size > MAX_VOXELS or (flat.size and int(flat.max()) >= math.prod(shape)):
        raise ValueError("map_voxels indices outside the box")
    res = float(d["res"])
    if not (math.isfinite(res) and res > 0):
        raise ValueError("map_voxels resolution not finite and positive")
    index = np.stack(np.unravel_index(flat, shape), axis=1).astype(np.int64) + np.array(lo, dtype=np.int64)
    return Voxels(index.reshape(-1, 3), res)
