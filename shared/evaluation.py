"""Scoring an exploration against ground truth: the explored part of the explorable volume (ch. 5.1.5) and
the per-robot measures, fed from the fleet's own cloud frames and the simulator's true states.

The explored volume is measured on a map the evaluator merges itself, in the world frame, from the very
frames the robots send the server. Its voxels line up with the ground-truth grid, which the server's map
(in the root robot's frame, usually turned) does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shared.body import DEFAULT_BODY
from shared.geometry import Pose2D
from shared.mapping.voxel_map import VoxelMap
from shared.measures import RobotMeasures, explored_percent
from shared.merging import CloudFrame


@dataclass(frozen=True)
class ExplorableVolume:
    """Ground truth: a bool mask over the global voxel grid, starting at voxel index ``lo_index``."""

    lo_index: tuple[int, int, int]
    mask: np.ndarray
    resolution_m: float

    @property
    def count(self) -> int:
        """Return the number of explorable voxels."""
        return int(self.mask.sum())

    @property
    def volume_m3(self) -> float:
        """Return the explorable volume in cubic metres."""
        return self.count * self.resolution_m**3


@dataclass
class ExploredTracker:
    """Merges frames in the world frame and reports the explored share of the explorable volume."""

    truth: ExplorableVolume
    map: VoxelMap = field(init=False)
    initial_poses: dict[str, Pose2D] = field(default_factory=dict)
    pending: dict[str, list[CloudFrame]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.map = VoxelMap(resolution_m=self.truth.resolution_m)

    def set_initial_pose(self, robot: str, pose_world: Pose2D) -> None:
        """Record where robot ``robot``'s frame sits in the world, and merge its queued frames."""
        if robot in self.initial_poses:
            return
        self.initial_poses[robot] = pose_world
        for f in self.pending.pop(robot, []):
            self.add_frame(f)

    def add_frame(self, frame: CloudFrame) -> None:
        """Merge one frame (queued until its robot's initial pose is known)."""
        T = self.initial_poses.get(frame.robot)
        if T is None:
            self.pending.setdefault(frame.robot, []).append(frame)
            return
        w = frame.transformed(T)
        self.map.insert_scan(w.origin, w.hits, w.ends)

    def queued(self, robot: str) -> int:
        """Return how many frames of ``robot`` wait for its initial pose."""
        return len(self.pending.get(robot, ()))

    def explored_voxels(self) -> int:
        """Return how many explorable voxels the merged map knows (free or occupied)."""
        known = self.map.known_mask(self.truth.lo_index, self.truth.mask.shape)
        return int((known & self.truth.mask).sum())

    def explored_percent(self) -> float:
        """Return EP (eq. 5.3)."""
        return explored_percent(self.explored_voxels(), self.truth.count)


# A new collision touched another robot when that robot's centre is within two body radii plus this, in
# metres: the contact starts at a 1 mm gap, and between two 20 Hz truth samples each robot moves <= 0.03 m.
ROBOT_CONTACT_SLACK_M = 0.1


@dataclass
class FleetMeasures:
    """Per-robot measures from true-state samples, keyed by robot name. A new collision is put down to
    another robot when one stands close enough to touch, else to the world (the sim counts contacts only)."""

    robots: dict[str, RobotMeasures] = field(default_factory=dict)
    robot_radius_m: float = DEFAULT_BODY.radius_m

    def add_truth(self, t_s: float, states: dict[str, tuple]) -> None:
        """Accumulate one truth sample: name -> (x, y, yaw, v, w, a, collisions)."""
        touch_m = 2.0 * self.robot_radius_m + ROBOT_CONTACT_SLACK_M
        xy = {name: (float(s[0]), float(s[1])) for name, s in states.items()}
        for name, (x, y, _yaw, v, w, _a, collisions) in states.items():
            m = self.robots.setdefault(name, RobotMeasures(name))
            new = int(collisions) - m.collisions
            if new > 0:
                near = any(math.hypot(x - ox, y - oy) <= touch_m for o, (ox, oy) in xy.items() if o != name)
                if near:
                    m.collisions_robot += new
                else:
                    m.collisions_world += new
            m.add_sample(t_s, x, y, v, w, int(collisions))

    def ordered(self) -> list[RobotMeasures]:
        """Return the robots' measures in name order."""
        return [self.robots[n] for n in sorted(self.robots)]
