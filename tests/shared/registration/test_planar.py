"""Planar registration on hand-made clouds: known transforms with noise, and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Pose2D, wrap_angle
from shared.registration.planar import (
    RegistrationSettings,
    Verdict,
    band_cells,
    check_transform,
    grid_cells,
    register_planar,
    transform_xy,
    wrong_side_share,
)
from tests.shared.registration.scenes import (
    CELL_M,
    box,
    corridor_scene,
    observe,
    office_scene,
    segments_points,
    symmetric_scene,
)

S = RegistrationSettings()


def _errors(T: Pose2D, truth: Pose2D) -> tuple[float, float]:
    return math.hypot(T.x - truth.x, T.y - truth.y), abs(math.degrees(wrap_angle(T.yaw - truth.yaw)))


@pytest.mark.parametrize(
    "root, robot, seed",
    [
        (Pose2D(-3.0, -2.0, 0.3), Pose2D(1.0, 0.5, 2.0), 1),
        (Pose2D(0.0, 0.0, 0.0), Pose2D(-2.5, 1.5, -2.8), 2),
        (Pose2D(2.0, -1.0, 1.57), Pose2D(2.6, -0.4, 1.0), 3),
    ],
)
def test_known_transform_recovered_within_5cm_and_1deg(root: Pose2D, robot: Pose2D, seed: int) -> None:
    world = office_scene()
    target = observe(world, root, seed=seed)
    # The joining robot saw most but not all of the room (its own map is partial).
    src = observe(world, robot, keep=world[:, 0] < 3.0, seed=seed + 10)
    reg = register_planar(src, target, S, seed=seed)
    assert reg.verdict is Verdict.ACCEPTED, reg
    truth = root.inverse().compose(robot)  # T_root_robot
    dt, dyaw = _errors(reg.fit.transform, truth)
    assert dt <= 0.05 and dyaw <= 1.0, (dt, dyaw)


def test_same_seed_same_answer() -> None:
    world = office_scene()
    target, src = observe(world, Pose2D()), observe(world, Pose2D(1.0, 1.0, 1.0), seed=4)
    a, b = register_planar(src, target, S, seed=7), register_planar(src, target, S, seed=7)
    assert a.fit.transform == b.fit.transform


def test_symmetric_room_is_refused_however_good_the_best() -> None:
    world = symmetric_scene()
    target = observe(world, Pose2D(0.5, 0.2, 0.1), seed=5)
    src = observe(world, Pose2D(-1.0, 0.5, 0.7), seed=6)
    reg = register_planar(src, target, S, seed=0)
    assert reg.verdict is Verdict.AMBIGUOUS, reg
    assert reg.fit is not None and reg.fit.fitness > 0.9  # the best alone looks perfect
    assert reg.runner_up_ratio >= S.ambiguity_ratio or "runner-up" in reg.detail


def test_corridor_is_refused() -> None:
    world = corridor_scene()
    target = observe(world, Pose2D(-3.0, 0.0, 0.0), keep=world[:, 0] < 2.0, seed=1)
    src = observe(world, Pose2D(2.0, 0.0, 0.0), keep=world[:, 0] > -3.0, seed=2)
    assert not register_planar(src, target, S, seed=0).accepted
    at_truth = check_transform(src, target, Pose2D(5.0, 0.0, 0.0), S)  # right, yet unconstrained along x
    assert at_truth.constraint < S.min_constraint


def test_unrelated_maps_are_refused() -> None:
    target = observe(office_scene(), Pose2D())
    src = observe(symmetric_scene(), Pose2D(0.3, 0.1, 0.4), seed=3)
    assert not register_planar(src, target, S, seed=0).accepted


def test_too_little_structure_is_not_tried() -> None:
    world = office_scene()
    src = observe(world, Pose2D(), keep=np.arange(len(world)) < 300)
    assert register_planar(src, observe(world, Pose2D()), S).verdict is Verdict.TOO_LITTLE_STRUCTURE


def test_check_transform_sees_a_wrong_transform() -> None:
    world = office_scene()
    target, src = observe(world, Pose2D()), observe(world, Pose2D(1.0, -0.5, 0.5), seed=2)
    truth = Pose2D(1.0, -0.5, 0.5)
    good = check_transform(src, target, truth, S)
    assert _errors(good.transform, truth)[0] < 0.05 and good.fitness > 0.9
    off = Pose2D(truth.x + 1.2, truth.y - 0.8, truth.yaw + 0.6)
    bad = check_transform(src, target, off, S)
    assert _errors(bad.transform, truth)[0] > 0.3 or bad.fitness < S.min_fitness


def test_band_cells_keep_walls_not_the_floor() -> None:
    pts = np.array([[0.0, 0.0, 0.01], [1.0, 1.0, 0.2], [1.01, 1.01, 0.3], [2.0, 2.0, 0.9]])
    cells = band_cells(pts, CELL_M, S.band_lo_m, S.band_hi_m)
    assert cells.shape == (1, 2) and np.allclose(cells[0], [1.025, 1.025])


def test_free_space_tells_a_near_symmetric_room_apart() -> None:
    # A rectangular room with one box: walls alone fit the half-turn nearly as well as the truth.
    world = segments_points(box(0.0, 0.0, 8.0, 6.0) + box(2.0, 1.0, 1.0, 0.6))
    root, robot = Pose2D(0.3, -0.2, 0.2), Pose2D(-1.0, 0.5, 0.9)
    target, src = observe(world, root, seed=1), observe(world, robot, seed=2)
    truth = root.inverse().compose(robot)
    # The target's free cells: the room's inside, away from every wall (what the root saw through).
    xs, ys = np.meshgrid(np.arange(-3.9, 3.9, CELL_M), np.arange(-2.9, 2.9, CELL_M))
    inside = np.column_stack([xs.ravel(), ys.ravel()])
    inside = inside[~((np.abs(inside[:, 0] - 2.0) < 0.6) & (np.abs(inside[:, 1] - 1.0) < 0.4))]
    free = grid_cells(transform_xy(root.inverse(), inside), CELL_M)
    reg = register_planar(src, target, S, seed=0, target_free=free)
    assert reg.accepted, reg
    dt, dyaw = _errors(reg.fit.transform, truth)
    assert dt <= 0.05 and dyaw <= 1.0
    # Walls alone leave the half-turn close behind (near the ambiguity bound); the box laid on free space
    # pushes it far back.
    walls_only = register_planar(src, target, S, seed=0)
    assert walls_only.runner_up_ratio > 0.85 and reg.runner_up_ratio < walls_only.runner_up_ratio - 0.08


def test_a_wall_matched_from_its_far_side_is_seen():
    """An arena's east wall (seen from inside, its free floor to the west) laid on its west wall (seen
    from inside, its free floor to the east), the source robot's map outside: the walls agree, but the
    source's floor beside them lies where the target saw none. Laid right, the floors meet."""
    cells = grid_cells(segments_points([(0.0, 0.0, 0.0, 4.0)]), CELL_M)  # a wall along x = 0
    g = np.arange(0.1, 2.0, CELL_M)
    xs, ys = np.meshgrid(g, np.arange(0.0, 4.0, CELL_M))
    east = np.column_stack([xs.ravel(), ys.ravel()])  # the free floor east of the wall
    west = east * [-1.0, 1.0]
    share, n = wrong_side_share(cells, east, cells, east, Pose2D(), S)
    assert share == 0.0 and n == 0
    share, n = wrong_side_share(cells, west, cells, east, Pose2D(), S)
    assert share == 1.0 and n > 100
    moved = Pose2D(-10.0, 0.0, 0.0)  # the source map 10 m away: nothing agrees, nothing to say
    assert wrong_side_share(cells, east, cells, east, moved, S) == (0.0, 0)
