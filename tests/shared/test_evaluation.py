"""ExploredTracker merges frames in the world frame; explored percentage of the explorable voxels."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.evaluation import ExplorableVolume, ExploredTracker, FleetMeasures
from shared.geometry import Pose2D
from shared.merging import CloudFrame

RES = 0.05
N = 20  # a 1 x 1 x 0.5 m truth box at the world origin


def _truth(mask: np.ndarray | None = None) -> ExplorableVolume:
    return ExplorableVolume((0, 0, 0), np.ones((N, N, 10), dtype=bool) if mask is None else mask, RES)


def _sweep(robot: str, y_range_own: tuple[float, float]) -> list[CloudFrame]:
    """Frames of horizontal max-range rays along the robot's own +x, from x = 0 to 1 m, rows at voxel
    centres for y in ``y_range_own`` (own frame) and every z of the box."""
    frames = []
    ys = (np.arange(round(y_range_own[0] / RES), round(y_range_own[1] / RES)) + 0.5) * RES
    for k, y in enumerate(ys):
        for z in (np.arange(10) + 0.5) * RES:
            frames.append(
                CloudFrame(
                    robot, k, 0.0, np.array([-0.2, y, z]), np.zeros((0, 3)), np.array([[1.2, y, z]]), Pose2D()
                )
            )
    return frames


def test_explorable_volume_count_and_m3():
    t = _truth()
    assert t.count == N * N * 10
    assert t.volume_m3 == pytest.approx(0.5)


def test_frames_are_merged_in_the_world_frame():
    # The robot starts at (1, 1) facing -x: its own +x is the world's -x, its +y the world's -y.
    tracker = ExploredTracker(_truth())
    tracker.set_initial_pose("r1", Pose2D(1.0, 1.0, math.pi))
    for f in _sweep("r1", (0.0, 0.5)):  # own y in [0, 0.5] = world y in [0.5, 1]
        tracker.add_frame(f)
    assert tracker.explored_voxels() == N * (N // 2) * 10
    assert tracker.explored_percent() == pytest.approx(50.0)
    known = tracker.map.states_at(np.array([[0.5, 0.75, 0.2], [0.5, 0.25, 0.2]]))
    assert known[0] != -1 and known[1] == -1


def test_two_robots_in_their_own_frames_fill_the_box():
    tracker = ExploredTracker(_truth())
    tracker.set_initial_pose("a", Pose2D(0.0, 0.0, 0.0))
    tracker.set_initial_pose("b", Pose2D(1.0, 1.0, math.pi))
    for f in _sweep("a", (0.0, 0.5)) + _sweep("b", (0.0, 0.5)):
        tracker.add_frame(f)
    assert tracker.explored_percent() == pytest.approx(100.0)


def test_frames_wait_for_their_robots_initial_pose():
    tracker = ExploredTracker(_truth())
    for f in _sweep("r2", (0.0, 0.5)):
        tracker.add_frame(f)
    assert tracker.explored_voxels() == 0
    tracker.set_initial_pose("r2", Pose2D(0.0, 0.5, 0.0))
    assert tracker.explored_percent() == pytest.approx(50.0)
    assert not tracker.pending
    # A second initial pose for the same robot is ignored.
    tracker.set_initial_pose("r2", Pose2D(5.0, 5.0, 0.0))
    assert tracker.initial_poses["r2"] == Pose2D(0.0, 0.5, 0.0)


def test_only_explorable_voxels_count():
    mask = np.zeros((N, N, 10), dtype=bool)
    mask[:, : N // 2] = True  # only world y < 0.5 is explorable
    tracker = ExploredTracker(_truth(mask))
    tracker.set_initial_pose("r1", Pose2D(0.0, 0.0, 0.0))
    for f in _sweep("r1", (0.25, 1.0)):  # world y in [0.25, 1]
        tracker.add_frame(f)
    assert tracker.explored_voxels() == N * 5 * 10
    assert tracker.explored_percent() == pytest.approx(50.0)


def test_fleet_measures_from_truth_samples():
    fm = FleetMeasures()
    fm.add_truth(0.0, {"r2": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0), "r1": (1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0)})
    fm.add_truth(0.1, {"r2": (0.3, 0.4, 0.0, 0.5, 1.0, 0.0, 1), "r1": (1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0)})
    names = [m.name for m in fm.ordered()]
    assert names == ["r1", "r2"]
    r2 = fm.robots["r2"]
    assert r2.path_length_m == pytest.approx(0.5)
    assert r2.lateral_stress == pytest.approx(0.05)
    assert r2.tangential_stress == pytest.approx(0.5)
    assert r2.collisions == 1
