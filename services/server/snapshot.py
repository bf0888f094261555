"""The server's persisted snapshot (``--snapshot-path``): what a restarted server needs to carry on.

Every ``period_s`` sim seconds the server captures its state: the merged map's raw voxel log-odds (not the
lossy .bt), the unreachable set, the robot records (initial poses, root transforms, frames merged), the
root, the operator boundary and manual goals. A background thread compresses and writes it atomically
(a temporary file in the same directory, fsync, ``os.replace``), so a SIGKILL at any moment leaves either
the previous snapshot or the new one, never half of one. On start the server loads it if present; a
missing, corrupt or incompatible snapshot is logged and ignored (the server starts empty).

Frames merged after the last snapshot are not in it; the robots re-send the frames of the time the
server was silent, plus a window before (services/robot/service.py), which covers that gap.
"""

from __future__ import annotations

import logging
import os
import threading
import time
import zlib
from pathlib import Path
from typing import Any

import msgpack
import numpy as np

from shared.exploration.goal_set import GoalSet
from shared.geometry import Aabb, Pose2D
from shared.server.server_core import RobotRecord, ServerCore

log = logging.getLogger("octofleet.server")

SNAPSHOT_VERSION = 1
DEFAULT_PERIOD_S = 2.0  # sim seconds between snapshots


def _pose(p: Pose2D) -> list[float]:
    return [float(p.x), float(p.y), float(p.yaw)]


def capture(core: ServerCore, now_s: float) -> dict[str, Any]:
    """Return the core's persistent state as plain data (arrays copied; cheap enough for a step)."""
    m = core.map
    return {
        "v": SNAPSHOT_VERSION,
        "sim_s": float(now_s),
        "map": {
            "resolution_m": m.resolution_m,
            "z_min_m": m.z_min_m,
            "z_max_m": m.z_max_m,
            "lo": [int(v) for v in m._lo],
            "shape": list(m._logodds.shape),
            "logodds": m._logodds.tobytes(),
        },
        "root": core.root_name,
        "root_initial_fleet": None if core.root_initial_fleet is None else _pose(core.root_initial_fleet),
        "area_root": None if core.area_root is None else [list(core.area_root.lo), list(core.area_root.hi)],
        "manual_root": {n: [float(v) for v in g] for n, g in core.manual_root.items()},
        "unreachable": core.unreachable.to_list(),
        "unreachable_dropped": core.unreachable.dropped_counts(),  # gained in session 24
        "cycles": core.cycles,
        "robots": [
            {
                "name": r.name,
                "initial_pose_fleet": _pose(r.initial_pose_fleet),
                "T_root_robot": _pose(r.T_root_robot),
                "pose_own": _pose(r.pose_own),
                "frames_merged": r.frames_merged,
                "last_seq": r.last_seq,
                "merged_seq": r.merged_seq,
                "mode": r.mode,
            }
            for r in core.robots.values()
        ],
    }


def encode(state: dict[str, Any]) -> bytes:
    """Return the snapshot file content: zlib-compressed msgpack."""
    return zlib.compress(msgpack.packb(state, use_bin_type=True), 1)


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old or the new content, never a mix."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def restore(core: ServerCore, data: bytes) -> float:
    """Load a snapshot into a fresh core; return its sim time. Raises ValueError if it does not fit."""
    try:
        s = msgpack.unpackb(zlib.decompress(data), raw=False)
    except Exception as exc:
        raise ValueError(f"not a snapshot ({type(exc).__name__})") from exc
    if not isinstance(s, dict) or s.get("v") != SNAPSHOT_VERSION:
        raise ValueError("unknown snapshot version")
    m, sm = core.map, s["map"]
    if (sm["resolution_m"], sm["z_min_m"], sm["z_max_m"]) != (m.resolution_m, m.z_min_m, m.z_max_m):
        raise ValueError("snapshot map resolution or height range differs from the server's")
    shape = tuple(int(v) for v in sm["shape"])
    logodds = np.frombuffer(sm["logodds"], dtype=np.float32)
    if len(shape) != 3 or logodds.size != int(np.prod(shape)) or shape[2] != m._logodds.shape[2]:
        raise ValueError("snapshot map shape is inconsistent")
    m._lo = np.asarray(sm["lo"], dtype=np.int64)
    m._logodds = logodds.reshape(shape).copy()
    m._stamp = np.zeros(shape, dtype=np.int32)
    core.root_name = s["root"] if core.cfg.root_robot is None else core.cfg.root_robot
    core.root_initial_fleet = None if s["root_initial_fleet"] is None else Pose2D(*s["root_initial_fleet"])
    area = s["area_root"]
    core.area_root = None if area is None else Aabb(tuple(area[0]), tuple(area[1]))
    core.manual_root = {n: np.asarray(g, dtype=float) for n, g in s["manual_root"].items()}
    # Absent in older snapshots: their goals count as unreachable, as they did then.
    core.unreachable = GoalSet.from_list(s["unreachable"], core.cfg.unreachable_tolerance_m,
                                         s.get("unreachable_dropped"))
    core.cycles = int(s["cycles"])
    core.robots = {
        r["name"]: RobotRecord(  # by keyword: a positional mode once landed in a newer field, the stamp
            name=r["name"],
            initial_pose_fleet=Pose2D(*r["initial_pose_fleet"]),
            T_root_robot=Pose2D(*r["T_root_robot"]),
            pose_own=Pose2D(*r["pose_own"]),
            last_seen_s=float(s["sim_s"]),
            frames_merged=int(r["frames_merged"]),
            last_seq=int(r["last_seq"]),
            merged_seq=int(r.get("merged_seq", -1)),  # absent in older snapshots: nothing is skipped
            restored_seq=int(r.get("merged_seq", -1)),
            mode=str(r["mode"]),
        )
        for r in s["robots"]
    }
    return float(s["sim_s"])


class Snapshotter:
    """Loads the snapshot at start and writes one every ``period_s`` sim seconds (in a background thread)."""

    def __init__(self, core: ServerCore, path: str | Path, period_s: float = DEFAULT_PERIOD_S) -> None:
        self.core = core
        self.path = Path(path)
        self.period_s = period_s
        self.restored_sim_s: float | None = None
        self.restored_robots = 0
        self.load_ms: float | None = None
        self.written = 0
        self.last_write_ms: float | None = None
        self._next_s: float | None = None
        self._thread: threading.Thread | None = None
        self._first_step = True
        self._load()

    def _load(self) -> None:
        if not self.path.exists():
            return
        t0 = time.perf_counter()
        try:
            self.restored_sim_s = restore(self.core, self.path.read_bytes())
        except (OSError, ValueError, KeyError, TypeError) as exc:
            log.error("snapshot %s not loaded (%s); starting with an empty map", self.path, exc)
            return
        self.load_ms = (time.perf_counter() - t0) * 1e3
        self.restored_robots = len(self.core.robots)
        log.info("snapshot %s loaded in %.0f ms: sim %.1f s, %d known voxels, %d robot(s), root %s",
                 self.path, self.load_ms, self.restored_sim_s, self.core.map.count_known(),
                 self.restored_robots, self.core.root_name)

    def step(self, now_s: float) -> None:
        """Call once per server step: grace for restored robots at the first, then periodic snapshots."""
        if self._first_step:
            self._first_step = False
            for rec in self.core.robots.values():  # restored robots get a fresh timeout to report again
                rec.last_seen_s = now_s
        if self._next_s is None:
            self._next_s = now_s + self.period_s
        if now_s + 1e-9 < self._next_s or (self._thread is not None and self._thread.is_alive()):
            return
        self._next_s = now_s + self.period_s
        state = capture(self.core, now_s)
        self._thread = threading.Thread(target=self._write, args=(state,), name="snapshot", daemon=True)
        self._thread.start()

    def _write(self, state: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        try:
            write_atomic(self.path, encode(state))
        except OSError as exc:
            log.error("snapshot %s not written: %s", self.path, exc)
            return
        self.written += 1
        self.last_write_ms = (time.perf_counter() - t0) * 1e3

    def save_now(self, now_s: float) -> None:
        """Write a snapshot synchronously (at a clean stop)."""
        if self._thread is not None:
            self._thread.join(timeout=30)
        self._write(capture(self.core, now_s))

    def status(self) -> dict:
        """Return what the snapshot did: restored from (sim s), robots, load and write times."""
        return {
            "path": str(self.path),
            "restored_sim_s": self.restored_sim_s,
            "restored_robots": self.restored_robots,
            "load_ms": None if self.load_ms is None else round(self.load_ms, 1),
            "written": self.written,
            "last_write_ms": None if self.last_write_ms is None else round(self.last_write_ms, 1),
        }
