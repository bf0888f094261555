"""Reading the occupied voxels back from the server's .bt bytes."""

from __future__ import annotations

import numpy as np
import pytest

from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.octomap_io import states_to_bt_bytes
from shared.mapping.octomap_read import BtError, occupied_centres


def test_occupied_voxels_round_trip_through_the_bt_writer() -> None:
    rng = np.random.default_rng(3)
    states = rng.choice([UNKNOWN, FREE, OCCUPIED], size=(17, 11, 9), p=[0.5, 0.3, 0.2]).astype(np.int8)
    states[2:10, 2:10, 0:8] = OCCUPIED  # a block that prunes to larger leaves
    lo, res = (-7, 4, -3), 0.05
    pts, got_res = occupied_centres(states_to_bt_bytes(states, lo, res))
    want = np.argwhere(states == OCCUPIED) + np.asarray(lo)
    assert got_res == res and pts.dtype == np.float32 and len(pts) == len(want)
    got = pts[np.lexsort(pts.T[::-1])]
    centres = ((want + 0.5) * res)[np.lexsort(want.T[::-1])]
    assert np.allclose(got, centres, atol=1e-6)


def test_an_empty_map_has_no_points() -> None:
    pts, _ = occupied_centres(states_to_bt_bytes(np.full((4, 4, 4), UNKNOWN, np.int8), (0, 0, 0), 0.05))
    assert pts.shape == (0, 3)


def test_bad_bytes_are_refused() -> None:
    raw = states_to_bt_bytes(np.full((4, 4, 4), OCCUPIED, np.int8), (1, 1, 1), 0.05)
    with pytest.raises(BtError):
        occupied_centres(raw[:-1])
    with pytest.raises(BtError):
        occupied_centres(b"not a tree")
