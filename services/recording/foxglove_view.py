"""The fleet as Foxglove sees it: foxglove-sdk messages made from the bus, for an MCAP file or a live server.

Frames: ``world`` is the fleet frame (the sim's). Each robot's frame (``r1``...) is its pose from its state
messages (start pose in the fleet frame ∘ pose in its own frame), and ``map`` is the server's map frame, the
root robot's own frame (its start pose). Topics:

======================== ================ =======================================================
topic                    schema           what
======================== ================ =======================================================
``/tf``                  FrameTransforms  world → robot at every state message; world → map
``/robots``              SceneUpdate      a body cylinder and a name per robot (frame-locked)
``/paths/<robot>``       PosesInFrame     the robot's path so far (world), every ``path_period_s``
``/goals``               SceneUpdate      each robot's current goal as a sphere (world)
``/map/occupied``        PointCloud       the merged map's occupied voxels (map), from ``server/map.bt``
``/map/grid``            Grid             the merged map's 2D occupancy (map): -1 unknown, 0 free,
                                          100 occupied
======================== ================ =======================================================

The map topics come from the server's replies, which the caller samples in time (every few sim seconds).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import msgpack
import numpy as np
from foxglove import messages as fm

from shared.body import RobotBody
from shared.bus.keys import Keys
from shared.geometry import Pose2D
from shared.mapping import FREE, OCCUPIED
from shared.mapping.octomap_read import BtError, occupied_centres
from shared.messages import MessageError, StateMsg

WORLD, MAP = "world", "map"
TOPIC_TF, TOPIC_ROBOTS, TOPIC_GOALS = "/tf", "/robots", "/goals"
TOPIC_OCCUPIED, TOPIC_GRID = "/map/occupied", "/map/grid"
FIXED_TOPICS = {
    TOPIC_TF: fm.FrameTransforms,
    TOPIC_ROBOTS: fm.SceneUpdate,
    TOPIC_GOALS: fm.SceneUpdate,
    TOPIC_OCCUPIED: fm.PointCloud,
    TOPIC_GRID: fm.Grid,
}
MAX_MAP_CELLS = 16_000_000

# sink(topic, schema, encoded message, log time ns)
Sink = Callable[[str, object, bytes, int], None]


def path_topic(robot: str) -> str:
    """Return the topic of a robot's path."""
    return f"/paths/{robot}"


def _stamp(t_ns: int) -> fm.Timestamp:
    return fm.Timestamp(t_ns // 1_000_000_000, t_ns % 1_000_000_000)


def _quat(yaw: float) -> fm.Quaternion:
    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def _pose(p: Pose2D, z: float = 0.0) -> fm.Pose:
    return fm.Pose(position=fm.Vector3(x=p.x, y=p.y, z=z), orientation=_quat(p.yaw))


def _transform(t_ns: int, child: str, p: Pose2D) -> fm.FrameTransform:
    return fm.FrameTransform(timestamp=_stamp(t_ns), parent_frame_id=WORLD, child_frame_id=child,
                             translation=fm.Vector3(x=p.x, y=p.y, z=0.0), rotation=_quat(p.yaw))


_COLOURS = [(0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16), (0.58, 0.4, 0.74),
            (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5)]


@dataclass
class _Robot:
    """What the view knows about one robot: its start, its pose and goal in the fleet frame, its path."""

    index: int
    initial: Pose2D
    pose: Pose2D = field(default_factory=Pose2D)
    goal: tuple[float, float, float] | None = None
    path: list[Pose2D] = field(default_factory=list)

    def colour(self, alpha: float = 1.0) -> fm.Color:
        r, g, b = _COLOURS[self.index % len(_COLOURS)]
        return fm.Color(r=r, g=g, b=b, a=alpha)


class FoxgloveView:
    """Turns the fleet's state messages and the server's map replies into Foxglove messages for ``sink``."""

    def __init__(self, fleet: str, sink: Sink, path_period_s: float = 2.0, path_step_m: float = 0.1,
                 body: RobotBody | None = None) -> None:
        self.keys = Keys(fleet)
        self.sink = sink
        self.path_period_ns = int(path_period_s * 1e9)
        self.path_step_m = path_step_m
        self.body = body or RobotBody()
        self.robots: dict[str, _Robot] = {}
        self.root: str | None = None
        self._next_path_ns = 0
        self._now_ns = 0

    def _emit(self, topic: str, msg) -> None:
        self._emit_at(topic, msg, self._now_ns)

    def _emit_at(self, topic: str, msg, t_ns: int) -> None:
        self.sink(topic, type(msg).get_schema(), msg.encode(), t_ns)

    # --- inputs ---------------------------------------------------------------------------------------

    def on_put(self, key: str, payload: bytes, t_ns: int) -> None:
        """Take one bus put; only robot state messages change the view."""
        rel = self.keys.relative(key)
        if rel is None or not (rel.startswith("robot/") and rel.endswith("/state")):
            return
        try:
            msg = StateMsg.decode(payload)
        except MessageError:
            return
        self._now_ns = t_ns
        self._on_state(msg, t_ns)
        if t_ns >= self._next_path_ns:
            self._next_path_ns = t_ns + self.path_period_ns
            self._publish_paths(t_ns)

    def _on_state(self, msg: StateMsg, t_ns: int) -> None:
        initial = Pose2D(*msg.initial_pose)
        r = self.robots.get(msg.robot)
        new = r is None or r.initial != initial
        if new:
            r = self.robots[msg.robot] = _Robot(len(self.robots) if r is None else r.index, initial)
        r.pose = initial.compose(Pose2D(*msg.pose))
        if not r.path or math.hypot(r.pose.x - r.path[-1].x, r.pose.y - r.path[-1].y) >= self.path_step_m:
            r.path.append(r.pose)
        self._emit_at(TOPIC_TF, fm.FrameTransforms(transforms=[_transform(t_ns, msg.robot, r.pose)]), t_ns)
        goal = None
        if msg.goal is not None:
            gx, gy = initial.transform_point(msg.goal[0], msg.goal[1])
            goal = (gx, gy, float(msg.goal[2]))
        if new:
            self._publish_robots(t_ns)
        if new or goal != r.goal:
            r.goal = goal
            self._publish_goal(msg.robot, r, t_ns)

    def on_replies(self, t_ns: int, status: bytes | None, map2d: bytes | None, map_bt: bytes | None) -> None:
        """Take one sample of the server's replies (None: no reply): the map frame and the map topics."""
        self._now_ns = t_ns
        root = None
        if status is not None:
            try:
                body = json.loads(status)
                root = body.get("root") if isinstance(body, dict) else None
            except ValueError:
                root = None
        if not isinstance(root, str) or root not in self.robots:
            root = min(self.robots) if self.robots else None
        self.root = root
        if root is None:
            return
        map_tf = _transform(t_ns, MAP, self.robots[root].initial)
        self._emit(TOPIC_TF, fm.FrameTransforms(transforms=[map_tf]))
        if map2d is not None:
            grid = grid_message(map2d, t_ns)
            if grid is not None:
                self._emit(TOPIC_GRID, grid)
        if map_bt is not None:
            cloud = occupied_cloud(map_bt, t_ns)
            if cloud is not None:
                self._emit(TOPIC_OCCUPIED, cloud)

    # --- outputs --------------------------------------------------------------------------------------

    def _publish_paths(self, t_ns: int) -> None:
        for name, r in sorted(self.robots.items()):
            poses = fm.PosesInFrame(timestamp=_stamp(t_ns), frame_id=WORLD, poses=[_pose(p) for p in r.path])
            self._emit_at(path_topic(name), poses, t_ns)
        self._publish_robots(t_ns)

    def _publish_robots(self, t_ns: int) -> None:
        b = self.body
        entities = []
        for name, r in sorted(self.robots.items()):
            body = fm.CylinderPrimitive(pose=_pose(Pose2D(), b.height_m / 2.0),
                                        size=fm.Vector3(x=2 * b.radius_m, y=2 * b.radius_m, z=b.height_m),
                                        color=r.colour(0.8))
            nose = fm.ArrowPrimitive(pose=_pose(Pose2D(), b.height_m), shaft_length=b.radius_m * 1.2,
                                     shaft_diameter=0.03, head_length=0.08, head_diameter=0.08,
                                     color=r.colour())
            label = fm.TextPrimitive(pose=_pose(Pose2D(), b.height_m + 0.15), billboard=True, font_size=14.0,
                                     scale_invariant=True, color=fm.Color(r=1.0, g=1.0, b=1.0, a=1.0),
                                     text=name)
            entities.append(fm.SceneEntity(timestamp=_stamp(t_ns), frame_id=name, id=f"robot/{name}",
                                           frame_locked=True, cylinders=[body], arrows=[nose], texts=[label]))
        self._emit_at(TOPIC_ROBOTS, fm.SceneUpdate(entities=entities), t_ns)

    def _publish_goal(self, name: str, r: _Robot, t_ns: int) -> None:
        if r.goal is None:
            gone = fm.SceneEntityDeletion(timestamp=_stamp(t_ns), id=f"goal/{name}")
            update = fm.SceneUpdate(deletions=[gone])
        else:
            x, y, z = r.goal
            sphere = fm.SpherePrimitive(pose=_pose(Pose2D(x, y), z), size=fm.Vector3(x=0.25, y=0.25, z=0.25),
                                        color=r.colour(0.9))
            update = fm.SceneUpdate(entities=[fm.SceneEntity(timestamp=_stamp(t_ns), frame_id=WORLD,
                                                             id=f"goal/{name}", spheres=[sphere])])
        self._emit_at(TOPIC_GOALS, update, t_ns)


def grid_message(raw: bytes, t_ns: int) -> fm.Grid | None:
    """Return the server's ``map2d`` reply as a Foxglove Grid (frame ``map``), or None if malformed."""
    try:
        d = msgpack.unpackb(raw, raw=False)
        nx, ny = (int(v) for v in d["shape"])
        cells = np.frombuffer(d["cells"], dtype=np.int8)
        res, ox, oy = float(d["res"]), float(d["origin"][0]), float(d["origin"][1])
    except (ValueError, KeyError, TypeError, msgpack.UnpackException):
        return None
    if nx <= 0 or ny <= 0 or nx * ny > MAX_MAP_CELLS or cells.size != nx * ny or not res > 0:
        return None
    occ = np.full((nx, ny), -1, dtype=np.int8)
    grid = cells.reshape(nx, ny)
    occ[grid == FREE] = 0
    occ[grid == OCCUPIED] = 100
    data = np.ascontiguousarray(occ.T).tobytes()  # rows along y, columns along x
    field_ = fm.PackedElementField(name="occupancy", offset=0, type=fm.PackedElementFieldNumericType.Int8)
    return fm.Grid(timestamp=_stamp(t_ns), frame_id=MAP, pose=_pose(Pose2D(ox, oy)), column_count=nx,
                   cell_size=fm.Vector2(x=res, y=res), row_stride=nx, cell_stride=1, fields=[field_],
                   data=data)


def occupied_cloud(raw: bytes, t_ns: int) -> fm.PointCloud | None:
    """Return the occupied voxels of the server's ``map.bt`` reply as a Foxglove PointCloud, or None."""
    try:
        pts, _ = occupied_centres(raw)
    except BtError:
        return None
    f32 = fm.PackedElementFieldNumericType.Float32
    fields = [fm.PackedElementField(name=n, offset=4 * i, type=f32) for i, n in enumerate("xyz")]
    return fm.PointCloud(timestamp=_stamp(t_ns), frame_id=MAP, pose=_pose(Pose2D()), point_stride=12,
                         fields=fields, data=np.ascontiguousarray(pts, dtype="<f4").tobytes())
