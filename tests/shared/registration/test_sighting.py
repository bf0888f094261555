"""Robots seen by robots: a body of the robot's radius is found in a frame's returns (and walls, large and
small cylinders are not), and point pairs from such sightings give the transform between two frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.body import DEFAULT_BODY
from shared.geometry import Pose2D
from shared.registration.planar import pose_distance, transform_xy
from shared.registration.sighting import (
    SightingSettings,
    detect_bodies,
    transform_from_pairs,
    transform_hypotheses,
)
from shared.sensor import SensorSpec

S = SightingSettings()
SENSOR = SensorSpec()


def _rays(origin: np.ndarray, yaw: float) -> np.ndarray:
    """Return the unit directions (N, 2) of one image row across the sensor's field of view."""
    half = math.radians(SENSOR.hfov_deg) / 2
    a = yaw + np.linspace(-half, half, SENSOR.width_px)
    return np.column_stack([np.cos(a), np.sin(a)])


def _circle_returns(origin: np.ndarray, yaw: float, centre, radius_m: float, seed: int = 0) -> np.ndarray:
    """Return the returns (N, 3) of the sensor's rays on a vertical cylinder, at band heights, with noise."""
    rng = np.random.default_rng(seed)
    out = []
    f = origin[:2] - np.asarray(centre, dtype=float)
    for d in _rays(origin, yaw):
        b, c = f @ d, f @ f - radius_m**2
        disc = b * b - c
        if disc < 0:
            continue
        t = -b - math.sqrt(disc)
        if SENSOR.min_range_m <= t <= SENSOR.max_range_m:
            t += rng.normal(0.0, SENSOR.noise_a_m + SENSOR.noise_b_per_m * (t - SENSOR.min_range_m) ** 2)
            for z in (0.12, 0.18, 0.24, 0.29):
                out.append((*(origin[:2] + t * d), z))
    return np.asarray(out).reshape(-1, 3)


def _wall_returns(origin: np.ndarray, yaw: float, x_wall: float) -> np.ndarray:
    """Return the returns on a flat wall at x = x_wall (facing the sensor)."""
    out = []
    for d in _rays(origin, yaw):
        if d[0] > 1e-6:
            t = (x_wall - origin[0]) / d[0]
            if t <= SENSOR.max_range_m:
                out += [(*(origin[:2] + t * d), z) for z in (0.12, 0.2, 0.28)]
    return np.asarray(out).reshape(-1, 3)


ORIGIN = np.array([0.0, 0.0, SENSOR.mount_height_m])


@pytest.mark.parametrize("centre", [(1.0, 0.1), (2.6, -0.4), (0.8, -0.3)])
def test_a_body_is_found_at_its_centre(centre):
    hits = _circle_returns(ORIGIN, 0.0, centre, DEFAULT_BODY.radius_m, seed=1)
    found = detect_bodies(ORIGIN, hits, S)
    assert len(found) == 1
    assert np.hypot(*(found[0] - centre)) <= 0.02


def test_walls_and_cylinders_of_other_sizes_are_not_bodies():
    wall = _wall_returns(ORIGIN, 0.0, 2.0)
    big = _circle_returns(ORIGIN, 0.0, (1.5, 0.0), 0.5)
    thin = _circle_returns(ORIGIN, 0.0, (1.0, 0.0), 0.05)
    for hits in (wall, big, thin, np.zeros((0, 3))):
        assert len(detect_bodies(ORIGIN, hits, S)) == 0


def test_a_body_beside_a_wall_it_does_not_touch_is_found_alone():
    body = (1.2, 0.2)
    hits = np.concatenate([_circle_returns(ORIGIN, 0.0, body, DEFAULT_BODY.radius_m),
                           _wall_returns(ORIGIN, 0.0, 2.2)])
    found = detect_bodies(ORIGIN, hits, S)
    assert len(found) == 1 and np.hypot(*(found[0] - body)) <= 0.02


TRUTH = Pose2D(0.3, -1.0, 0.4)  # T_A_B: robot B's frame in robot A's


def _pairs(noise_m: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (B frame, A frame) of two robots spinning in place: A sees B (b -> q), B sees A (q' -> a)."""
    rng = np.random.default_rng(seed)
    b, a = np.array([[0.0, 0.0]]), np.array([[0.0, 0.0]])
    q = transform_xy(TRUTH, b)  # B's centre in A's frame
    q_b = transform_xy(TRUTH.inverse(), a)  # A's centre in B's frame
    src = np.concatenate([np.repeat(b, 5, 0), q_b + rng.normal(0, noise_m, (5, 2))])
    dst = np.concatenate([q + rng.normal(0, noise_m, (5, 2)), np.repeat(a, 5, 0)])
    return src, dst


def test_two_spinning_robots_sightings_give_the_transform():
    src, dst = _pairs(0.01, 3)
    src = np.concatenate([src, [[2.0, 2.0], [-1.0, 0.5]]])  # sightings of something else
    dst = np.concatenate([dst, [[0.5, 3.0], [1.0, 1.0]]])
    T, inliers = transform_from_pairs(src, dst, S, seed=1)
    assert T is not None and inliers.tolist() == [True] * 10 + [False] * 2
    d_m, d_deg = pose_distance(T, TRUTH)
    assert d_m <= 0.02 and d_deg <= 1.5


def test_sightings_of_one_side_only_give_no_yaw_and_no_transform():
    src, dst = _pairs(0.01, 4)
    T, _ = transform_from_pairs(src[:5], dst[:5], S)  # only A saw B, and B never moved
    assert T is None
    T, _ = transform_from_pairs(src[:1], dst[:1], S)
    assert T is None


def test_a_robot_between_two_at_rest_fits_ahead_and_behind_alike():
    """B stands 1 m from the root A and 1 m from C, in a row: A saw B, and B saw a body on each side. "A is
    behind me" and "A is ahead of me" (turned round) are both rigid, and both are returned."""
    rng = np.random.default_rng(5)
    b0, a0 = np.zeros((1, 2)), np.zeros((1, 2))
    src = np.concatenate([np.repeat(b0, 6, 0),  # A saw a body at (1, 0): B's own (0, 0)
                          [[-1.0, 0.0]] * 6, [[1.0, 0.0]] * 6])  # B saw bodies on each side, paired with A
    dst = np.concatenate([[[1.0, 0.0]] * 6, np.repeat(a0, 12, 0)])
    src = src + rng.normal(0, 0.005, src.shape)
    found = transform_hypotheses(src, dst, S, seed=2)
    assert len(found) >= 2
    truths = [Pose2D(1.0, 0.0, 0.0), Pose2D(1.0, 0.0, math.pi)]
    for truth, (T, inliers) in zip(truths, sorted(found[:2], key=lambda f: abs(f[0].yaw)), strict=True):
        d_m, d_deg = pose_distance(T, truth)
        assert d_m <= 0.03 and d_deg <= 2.0 and inliers.sum() == 12
    assert transform_from_pairs(src, dst, S, seed=2)[0] is not None  # the best of them
