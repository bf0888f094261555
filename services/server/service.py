"""The server service shell: robots' states, clouds and unreachable reports in; one goals message out."""

from __future__ import annotations

import json
import math
import time

import msgpack
import numpy as np

from services.common import FaultBarrier, ServiceShell
from services.server.map_export import WHOLE_MAP_PERIOD_S, MapExport
from services.server.settings import ServerSettings
from services.server.snapshot import Snapshotter
from shared.bus.base import Bus
from shared.bus.keys import Keys
from shared.coordination.coordinator import GoalSource, make_coordinator
from shared.coordination.merged_map_planning import MergedMapPlanningSettings
from shared.exploration.unexplored_clusters import ClusterGoalSettings
from shared.exploration.viewpoints import ViewpointSettings
from shared.geometry import Aabb, Pose2D
from shared.mapping import OCCUPIED
from shared.merging import CloudFrame
from shared.messages import (
    BoundaryMsg,
    CloudMsg,
    FramesMsg,
    GoalsMsg,
    ManualGoalMsg,
    StateMsg,
    UnreachableMsg,
)
from shared.planning.planning_module import PlanningSettings
from shared.server.server_core import InitialPoses, ServerConfig, ServerCore

MAX_BOUNDARY_VOXELS = 16_000_000  # an operator boundary spanning more is rejected (63 x 63 x 0.5 m at 5 cm)


ServerParts = tuple[ClusterGoalSettings | None, ViewpointSettings | None]


def strategy_server_parts(strategy_settings: object) -> ServerParts:
    """Return what the server takes from the robots' strategy settings: its Algorithm 1 parameters
    (``clusters()``, oens) and its viewpoint search (``viewpoints()``, tour: the same sampling, rays and gain
    threshold on the merged map as on a robot's own, so that a fleet is done by a single robot's rule)."""
    clusters = strategy_settings.clusters() if hasattr(strategy_settings, "clusters") else None
    viewpoints = strategy_settings.viewpoints() if hasattr(strategy_settings, "viewpoints") else None
    return clusters, viewpoints


def build_server_core(
    settings: ServerSettings,
    clusters: ClusterGoalSettings | None = None,
    viewpoints: ViewpointSettings | None = None,
) -> ServerCore:
    """Return the server logic for these settings; ``clusters`` (the strategy's Algorithm 1 parameters)
    replaces the settings' isotropic cluster size and unknown fraction, ``viewpoints`` (the strategy's
    viewpoint search) the merged map's default one."""
    c = settings.cluster_size_m
    planning = MergedMapPlanningSettings(viewpoints=viewpoints or ViewpointSettings())
    cfg = ServerConfig(
        area_fleet=Aabb(settings.area_min, settings.area_max),
        root_robot=settings.root_robot,
        map_resolution_m=settings.map_resolution_m,
        clusters=clusters or ClusterGoalSettings((c, c, c), settings.unknown_fraction),
        robot_timeout_s=settings.robot_timeout_s,
        initial_poses=InitialPoses(settings.initial_poses),
        goal_source=None if settings.goal_source is None else GoalSource(settings.goal_source),
        merged_planning=planning,
    )
    coordinator = make_coordinator(settings.coordinator, settings.coordinator_settings)
    coordinator.warm_up()  # compiles before the first robot waits on a plan, not during its first cycle
    return ServerCore(cfg, coordinator, stopwatch=time.perf_counter)


class ServerService:
    """Runs ServerCore's cycle at ``cycle_hz`` (sim time) and serves status and the merged map."""

    def __init__(self, settings: ServerSettings, bus: Bus, core: ServerCore) -> None:
        self.settings = settings
        self.core = core
        self.snapshots = Snapshotter(core, settings.snapshot_path) if settings.snapshot_path else None
        self.keys = k = Keys(settings.fleet)
        self.shell = ServiceShell(bus, "server", settings.input_workers)
        self.shell.listen(k.robot_state("*"), StateMsg, "state")
        self.shell.listen(k.robot_cloud("*"), CloudMsg, "cloud")
        self.shell.listen(k.robot_unreachable("*"), UnreachableMsg, "unreachable")
        self.shell.listen(k.ops_boundary, BoundaryMsg, "boundary")
        self.shell.listen(k.ops_goal("*"), ManualGoalMsg, "manual")
        self.shell.listen_liveliness(k.alive_robot("*"), "alive")
        self.shell.serve(k.server_status, lambda key, p: json.dumps(self.status()).encode())
        # Map queries get the copies the cycle made (services/server/map_export.py), never the live map.
        self.export = MapExport(
            {
                "bt": (lambda: self.core.map.to_bt_bytes(), WHOLE_MAP_PERIOD_S),
                "map2d": (self.map2d, 0.0),
                "voxels": (self.map_voxels, WHOLE_MAP_PERIOD_S),
            }
        )
        self.shell.serve(k.server_map_bt, lambda key, p: self.export.get("bt"))
        self.shell.serve(k.server_map2d, lambda key, p: self.export.get("map2d"))
        self.shell.serve(k.server_map_voxels, lambda key, p: self.export.get("voxels"))
        self.shell.alive(k.alive_server)
        self._next_cycle_s = 0.0
        self._roster: frozenset[str] = frozenset()
        self.now_s = 0.0
        self.barrier = FaultBarrier("server")
        self.seq = 0
        self.last_goals: GoalsMsg | None = None

    def step(self, now_s: float) -> None:
        """Handle inputs; run a cycle and publish the goals when one is due."""
        self.now_s = now_s
        if self.snapshots is not None:
            self.snapshots.step(now_s)
        for kind, msg in self.shell.drain():
            self.barrier.run(f"handling {kind}", lambda k=kind, m=msg: self._handle(k, m))
        self._drop_silent_robots(now_s)
        roster = frozenset(self.core.robots)  # a coordinator may ask to re-plan at once on a join or drop
        rejoined = roster != self._roster and self.core.coordinator.replan_on_roster_change
        self._roster = roster
        if rejoined or now_s + 1e-9 >= self._next_cycle_s:
            self._next_cycle_s = now_s + 1.0 / self.settings.cycle_hz
            self.barrier.run("cycle", lambda: self._run_cycle(now_s))  # a faulted cycle sends no goals

    def _run_cycle(self, now_s: float) -> None:
        out = self.core.cycle(now_s)
        if out is None:
            return
        self.export.refresh((id(self.core.map), self.core.map.scan_count, self.core.boundary()), now_s)
        self.seq += 1
        yaws = out.yaws or None  # left off the wire when no goal has a yaw
        routes = out.routes or None  # ... or a way
        self.last_goals = GoalsMsg(self.seq, now_s, out.goals, out.manual, out.done, goal_yaw_rad=yaws,
                                   goal_route=routes,
                                   goal_route_narrow=tuple(out.narrow_routes) or None)  # ... or a narrow way
        self.shell.put(self.keys.server_goals, self.last_goals)
        self._publish_boundary()
        self._publish_frames(now_s)

    def frames_msg(self, now_s: float) -> FramesMsg | None:
        """Return where each robot's frame is placed (initial poses unknown), None otherwise or before the
        root's start is known."""
        c = self.core
        if c.registrar is None or c.root_initial_fleet is None:
            return None
        states, starts, accepted, withdrawn = {}, {}, {}, {}
        for n, m in sorted(c.registrar.robots.items()):
            states[n] = m.state.value
            starts[n] = None if m.T_root is None else c.root_initial_fleet.compose(m.T_root).as_tuple()
            accepted[n] = -1.0 if m.accepted_at_s is None else float(m.accepted_at_s)
            withdrawn[n] = m.withdrawn
        return FramesMsg(now_s, states, starts, accepted, withdrawn)

    def _publish_frames(self, now_s: float) -> None:
        msg = self.frames_msg(now_s)
        if msg is not None:
            self.shell.put(self.keys.server_frames, msg)

    def _publish_boundary(self) -> None:
        b = self.core.boundary()
        if b is None or self.core.root_initial_fleet is None:
            return
        frame = self.core.root_initial_fleet.compose(b.T_local_box)
        self.shell.put(self.keys.server_boundary, BoundaryMsg(b.box.lo, b.box.hi, frame.as_tuple()))

    def _handle(self, kind: str, msg) -> None:
        core = self.core
        if kind == "state":
            core.on_state(msg.robot, Pose2D(*msg.initial_pose), Pose2D(*msg.pose), self.now_s, msg.mode,
                          frame_known=msg.frame_known is not False, stamp_s=msg.stamp_s)
        elif kind == "cloud":
            frame = CloudFrame(
                msg.robot,
                msg.seq,
                msg.stamp_s,
                np.asarray(msg.origin, dtype=float),
                msg.hits,
                msg.ends,
                Pose2D(*msg.pose),
            )
            if not core.on_cloud(frame, resent=msg.resent is True):
                self.shell.rejects.record(self.keys.robot_cloud(msg.robot), "unknown robot")
        elif kind == "unreachable":
            goal = np.asarray(msg.goal, dtype=float)
            if not core.on_unreachable(msg.robot, goal, msg.report_reason):
                self.shell.rejects.record(self.keys.robot_unreachable(msg.robot), "unknown robot")
        elif kind == "boundary":
            if self._boundary_voxels(msg) > MAX_BOUNDARY_VOXELS:  # valid, but its grids would not fit
                self.shell.rejects.record(self.keys.ops_boundary, "boundary: too large")
                return
            core.on_boundary(Aabb(tuple(msg.min), tuple(msg.max)))
        elif kind == "manual":
            goal = None if msg.goal is None else np.asarray(msg.goal, dtype=float)
            if not core.on_manual_goal(msg.robot, goal):
                self.shell.rejects.record(self.keys.ops_goal(msg.robot), "unknown robot")
        elif kind == "alive":
            key, alive = msg
            if not alive:
                core.remove_robot(key.rsplit("/", 1)[-1])

    def _boundary_voxels(self, msg: BoundaryMsg) -> float:
        """Return how many map voxels the boundary box spans."""
        return math.prod((hi - lo) / self.settings.map_resolution_m for lo, hi in zip(msg.min, msg.max,
                                                                                       strict=True))

    def _drop_silent_robots(self, now_s: float) -> None:
        for name, rec in list(self.core.robots.items()):
            if now_s - rec.last_seen_s > self.settings.robot_timeout_s:
                self.core.remove_robot(name)

    def status(self) -> dict:
        """Return the server's status: robots, root, boundary, timings, unreachable count, rejects."""
        c = self.core
        b = c.boundary()
        return {
            "sim_s": self.now_s,
            "root": c.root_name,
            "robots": {
                n: {
                    "pose_root": list(r.pose_root.as_tuple()),
                    "frames_merged": r.frames_merged,
                    "mode": r.mode,
                    "goal": None if self.last_goals is None else self.last_goals.goals.get(n),
                    "merge_state": c.merge_states().get(n, {}).get("state", "known"),
                }
                for n, r in sorted(c.robots.items())
            },
            "boundary": None if b is None else {"min": list(b.box.lo), "max": list(b.box.hi)},
            "candidates": c.last_candidates,
            "unreachable": len(c.unreachable),
            "done": bool(self.last_goals.done) if self.last_goals else False,
            "cycle_timing": c.timing_stats(),
            "rejected": self.shell.rejects.snapshot(),
            "known_voxels": c.map.count_known(),
            "frames_shed": c.frames_shed,  # live frames dropped unmerged while the server was behind
            "frames_known": c.frames_known,  # re-sent frames the restored snapshot already held
            "snapshot": None if self.snapshots is None else self.snapshots.status(),
            "faults": {"total": self.barrier.faults, "by_kind": dict(self.barrier.by_kind)},
            "map_export": self.export.status(),
            "merge": self._merge_status(),
        }

    def _merge_status(self) -> dict | None:
        """Return the registrar's robots, withdrawals, rebuilds and attempt times (None: poses known)."""
        reg = self.core.registrar
        if reg is None:
            return None
        ms = [a.wall_ms for a in reg.attempts]
        return {
            "robots": reg.status(),
            "withdrawals": reg.withdrawals_total,
            "rebuilds": self.core.rebuilds,
            "attempts": len(ms),
            "attempt_ms_median": float(np.median(ms)) if ms else None,
            "attempt_ms_max": float(np.max(ms)) if ms else None,
        }

    def map2d(self) -> bytes | None:
        """Return the merged map's 2D occupancy over the boundary (root frame), msgpack; None without root."""
        b = self.core.boundary()
        if b is None:
            return None
        box, band = b.aabb_local(), PlanningSettings()  # the robots' obstacle band: the floor is not one
        cells, origin = self.core.map.project_2d(band.band_lo_m, band.band_hi_m, box.lo[:2], box.hi[:2])
        return msgpack.packb(
            {
                "v": 1,
                "origin": [float(origin[0]), float(origin[1])],
                "res": self.core.map.resolution_m,
                "shape": list(cells.shape),
                "cells": np.ascontiguousarray(cells, dtype=np.int8).tobytes(),
            }
        )

    def map_voxels(self) -> bytes:
        """Return the merged map's occupied voxels (root frame), msgpack: their flat indices (C order,
        uint32) in a box of ``shape`` voxels whose voxel [0, 0, 0] has global index ``lo``; a voxel of global
        index i has its centre at (i + 0.5) * res."""
        m = self.core.map
        (lo, hi), res = m.extent(), m.resolution_m
        states, _ = m.states_box(tuple((v + 0.5) * res for v in lo), tuple((v - 0.5) * res for v in hi))
        if states.size >= 2**32:
            raise ValueError(f"map of {states.size} voxels: too big for uint32 indices")
        idx = np.flatnonzero(states == OCCUPIED).astype("<u4")
        body = {"v": 1, "res": res, "lo": list(lo), "shape": list(states.shape), "idx": idx.tobytes()}
        return msgpack.packb(body)

    def close(self) -> None:
        """Withdraw from the bus (and write a last snapshot, when snapshots are on)."""
        self.shell.close()
        if self.snapshots is not None:
            self.snapshots.save_now(self.now_s)
