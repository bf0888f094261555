"""Ground truth: the reachable floor and the explorable volume of small worlds."""

from __future__ import annotations

import numpy as np
import pytest

from shared.geometry import Aabb
from shared.world import Arena, Box, World
from sim import truth
from sim.truth import (
    TruthSettings,
    cached_explorable_volume,
    evaluation_index_box,
    explorable_volume,
    reachable_floor,
)

SETTINGS = TruthSettings()


@pytest.fixture(autouse=True)
def _private_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OCTOFLEET_CACHE", str(tmp_path))


def _room(obstacles=(), evaluation=None, starts=((1.5, 1.5, 0.0),), name="room") -> World:
    """A 3 x 3 m arena."""
    return World(
        name=name,
        description="",
        arena=Arena((0.0, 0.0), (3.0, 3.0)),
        evaluation=evaluation or Aabb((0.0, 0.0, 0.0), (3.0, 3.0, 0.5)),
        obstacles=tuple(obstacles),
        starts=starts,
    )


def _divided(gap_m: float) -> World:
    """A wall across x = 1.5 (0.1 m thick) with a centred doorway of ``gap_m``."""
    half = (3.0 - gap_m) / 2
    return _room(
        [
            Box((1.5, half / 2, 0.5), (0.1, half, 1.0)),
            Box((1.5, 3.0 - half / 2, 0.5), (0.1, half, 1.0)),
        ],
        starts=((0.6, 1.5, 0.0),),
    )


def test_empty_room_explorable_volume_is_about_the_evaluation_box():
    w = _room()
    vol = explorable_volume(w, SETTINGS)
    _, shape = evaluation_index_box(w, SETTINGS.resolution_m)
    assert tuple(shape) == (60, 60, 10)
    assert vol.mask.shape == tuple(shape)
    assert vol.count >= 0.97 * vol.mask.size
    assert vol.volume_m3 == pytest.approx(vol.count * 0.05**3)
    assert vol.volume_m3 >= 0.97 * 3.0 * 3.0 * 0.5


def test_sealed_room_inside_counts_zero():
    walls = [
        Box((1.5, 1.0, 0.5), (1.2, 0.1, 1.0)),
        Box((1.5, 2.0, 0.5), (1.2, 0.1, 1.0)),
        Box((1.0, 1.5, 0.5), (0.1, 1.2, 1.0)),
        Box((2.0, 1.5, 0.5), (0.1, 1.2, 1.0)),
    ]
    inside = Aabb((1.1, 1.1, 0.0), (1.9, 1.9, 0.5))
    w = _room(walls, evaluation=inside, starts=((0.4, 0.4, 45.0),))
    vol = explorable_volume(w, SETTINGS)
    assert vol.mask.size > 0
    assert vol.count == 0
    # The same box is explorable once a start lies inside the sealed room.
    w_in = _room(walls, evaluation=inside, starts=((1.5, 1.5, 0.0),))
    assert explorable_volume(w_in, SETTINGS).count > 0.5 * vol.mask.size


def test_reachable_floor_keeps_the_robot_radius_from_the_walls():
    mask, corner = reachable_floor(_room(), SETTINGS)
    assert corner.tolist() == [0.0, 0.0]
    assert mask.shape == (60, 60)
    # Cell centres 0.025 + 0.05 k more than 0.18 m from every wall: k = 4 .. 55.
    expected = np.zeros((60, 60), dtype=bool)
    expected[4:56, 4:56] = True
    np.testing.assert_array_equal(mask, expected)
    big, _ = reachable_floor(_room(), TruthSettings(robot_radius_m=0.3))
    assert big.sum() < mask.sum()


def test_reachable_floor_keeps_the_radius_from_obstacles():
    w = _room([Box((2.0, 1.5, 0.2), (0.4, 0.4, 0.4))])
    mask, corner = reachable_floor(w, SETTINGS)
    xs = corner[0] + (np.arange(60) + 0.5) * 0.05
    ys = corner[1] + (np.arange(60) + 0.5) * 0.05
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    gap = np.hypot(np.maximum(np.abs(gx - 2.0) - 0.2, 0.0), np.maximum(np.abs(gy - 1.5) - 0.2, 0.0))
    assert not mask[gap < 0.18 - 0.05].any()
    assert mask[(gap > 0.18 + 0.05) & (gx > 0.25) & (gx < 2.75) & (gy > 0.25) & (gy < 2.75)].all()


def test_a_doorway_narrower_than_the_robot_closes_off_the_far_side():
    narrow, _ = reachable_floor(_divided(0.3), SETTINGS)
    wide, _ = reachable_floor(_divided(0.6), SETTINGS)
    far = slice(32, 60)  # x > 1.6
    assert narrow[:28].any() and not narrow[far].any()
    assert wide[far].any()


def test_an_overhang_above_the_robot_does_not_block_the_floor():
    # A shelf from 0.6 m up: the 0.45 m robot drives under it.
    w = _room([Box((2.0, 1.5, 0.8), (0.6, 0.6, 0.4))])
    mask, _ = reachable_floor(w, SETTINGS)
    assert mask[40, 30]  # (2.025, 1.525): right under the shelf


def test_cache_returns_the_same_volume(tmp_path):
    w = _room(name="cached-room")
    first = cached_explorable_volume(w, SETTINGS)
    files = list((tmp_path / "truth").glob("cached-room-*.npz"))
    assert len(files) == 1
    assert truth.cache_dir() == tmp_path / "truth"
    again = cached_explorable_volume(w, SETTINGS)
    assert again.lo_index == first.lo_index
    np.testing.assert_array_equal(again.mask, first.mask)
    # Other settings are another entry.
    cached_explorable_volume(w, TruthSettings(headings=4))
    assert len(list((tmp_path / "truth").glob("cached-room-*.npz"))) == 2
