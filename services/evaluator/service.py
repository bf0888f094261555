"""The evaluator service shell: true states and cloud frames in; live measures out."""

from __future__ import annotations

import json

import numpy as np

from services.common import ServiceShell
from services.evaluator.merge_score import MergeScore
from services.evaluator.settings import EvaluatorSettings
from shared.bus.base import Bus
from shared.bus.keys import Keys
from shared.evaluation import ExplorableVolume, ExploredTracker, FleetMeasures
from shared.geometry import Pose2D
from shared.measures import fleet_fields
from shared.merging import CloudFrame
from shared.messages import CloudMsg, FramesMsg, GoalsMsg, MetricsMsg, StateMsg, TruthMsg

# Frames kept for a robot whose state (initial pose) has not arrived yet: 2 minutes at 5 Hz.
MAX_QUEUED_FRAMES = 600


class EvaluatorService:
    """Keeps the fleet's measures and explored percentage, and publishes them at ``metrics_hz``."""

    def __init__(self, settings: EvaluatorSettings, bus: Bus, truth: ExplorableVolume) -> None:
        self.settings = settings
        self.keys = k = Keys(settings.fleet)
        self.tracker = ExploredTracker(truth)
        self.measures = FleetMeasures()
        self.shell = ServiceShell(bus, "evaluator")
        self.shell.listen(k.sim_truth, TruthMsg, "truth")
        self.shell.listen(k.robot_cloud("*"), CloudMsg, "cloud")
        self.shell.listen(k.robot_state("*"), StateMsg, "state")
        self.shell.listen(k.server_goals, GoalsMsg, "goals")
        self.shell.listen(k.server_frames, FramesMsg, "frames")
        self.merge: MergeScore | None = None  # set once the sim publishes true starts (initial poses unknown)
        self.shell.serve(k.evaluator_status, lambda key, p: json.dumps(self.metrics()).encode())
        self.shell.alive(k.alive_evaluator)
        self.history: list[tuple[float, float]] = []  # (sim s, explored %)
        self.modes: dict[str, str] = {}
        self.server_done = False
        self.done_at_s: float | None = None  # the first sim time the fleet was done
        self.now_s = 0.0
        self._next_metrics_s = 0.0
        self._explored_pct = 0.0

    def step(self, now_s: float) -> None:
        """Handle inputs and publish the metrics when due."""
        self.now_s = now_s
        for kind, msg in self.shell.drain():
            self._handle(kind, msg)
        if self.done_at_s is None and self.fleet_done():
            self.done_at_s = now_s
        if now_s + 1e-9 >= self._next_metrics_s:
            self._next_metrics_s = now_s + 1.0 / self.settings.metrics_hz
            self.refresh()
            self.shell.put(self.keys.evaluator_metrics, MetricsMsg(now_s, json.dumps(self.metrics())))

    def refresh(self) -> float:
        """Recompute the explored percentage and record it in the history; return it."""
        self._explored_pct = self.tracker.explored_percent()
        self.history.append((self.now_s, self._explored_pct))
        return self._explored_pct

    @property
    def explored_pct(self) -> float:
        """Return the last computed explored percentage."""
        return self._explored_pct

    def fleet_done(self) -> bool:
        """Return True when the server says no goal is left, or (no server) every robot says it is done."""
        return self.server_done or (bool(self.modes) and all(m == "done" for m in self.modes.values()))

    def metrics(self) -> dict:
        """Return the measures so far (the episode summary's fields that don't need the run's context)."""
        t = self.tracker
        out = {
            "sim_s": self.now_s,
            "explored_percent": round(self._explored_pct, 4),
            "explored_volume_m3": round(t.explored_voxels() * t.truth.resolution_m**3, 6),
            "explorable_volume_m3": round(t.truth.volume_m3, 6),
            "fleet_done": self.fleet_done(),
            "done_at_s": self.done_at_s,
            "modes": dict(sorted(self.modes.items())),
            "rejected": self.shell.rejects.snapshot(),
        }
        if self.merge is not None:
            out["merge"] = self.merge.summary()
        out.update(fleet_fields(self.measures.ordered()))
        return out

    def _handle(self, kind: str, msg) -> None:
        if kind == "truth":
            self.measures.add_truth(msg.stamp_s, {n: tuple(v) for n, v in msg.robots.items()})
            if msg.starts:  # initial poses unknown: the truth places the robots' frames, for the scoring
                self.merge = self.merge or MergeScore()
                self.merge.on_truth(msg.stamp_s, msg.starts)
                for n, p in msg.starts.items():
                    self.tracker.set_initial_pose(n, Pose2D(*p))
        elif kind == "cloud":
            unknown = msg.robot not in self.tracker.initial_poses
            if unknown and self.tracker.queued(msg.robot) >= MAX_QUEUED_FRAMES:
                self.shell.rejects.record(self.keys.robot_cloud(msg.robot), "unknown robot")
                return
            frame = CloudFrame(msg.robot, msg.seq, msg.stamp_s, np.asarray(msg.origin, dtype=float), msg.hits,
                               msg.ends, Pose2D(*msg.pose))
            self.tracker.add_frame(frame)
        elif kind == "state":
            if msg.frame_known is not False:  # else its start comes from the truth
                self.tracker.set_initial_pose(msg.robot, Pose2D(*msg.initial_pose))
            self.modes[msg.robot] = msg.mode
        elif kind == "goals":
            self.server_done = bool(msg.done)
        elif kind == "frames" and self.merge is not None:
            self.merge.on_frames(self.now_s, msg.states, msg.starts, msg.accepted_s, msg.withdrawn)

    def close(self) -> None:
        """Withdraw from the bus."""
        self.shell.close()
