"""The compiled viewpoint gain against a brute-force ray count in pure Python, on hand-made maps."""

from __future__ import annotations

import numpy as np

from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.viewpoint_gain import binned_gains, circle_directions, sensor_elevations_rad, window_gains

RES = 0.1


def brute_force(states, lo, origin, dirs, bins, n_bins, min_range, max_range, step_m=1e-4):
    """March each ray in tiny steps (no DDA) and count first-crossed unknown voxels per bin."""
    seen: set[tuple[int, int, int]] = set()
    out = np.zeros(n_bins, dtype=np.int64)
    ts = np.arange(0.0, max_range, step_m)
    for d, b in zip(dirs, bins, strict=True):
        keys = np.floor((origin + d[None, :] * ts[:, None] - lo) / RES).astype(np.int64)
        new = np.ones(len(ts), dtype=bool)
        new[1:] = np.any(keys[1:] != keys[:-1], axis=1)
        ray: list[tuple[int, int, int]] = []
        for t, key in zip(ts[new], keys[new], strict=True):
            k = (int(key[0]), int(key[1]), int(key[2]))
            inside = all(0 <= k[i] < states.shape[i] for i in range(3))
            if inside and states[k] == OCCUPIED:
                if t < min_range:  # no reading from an obstacle this close
                    ray = []
                break
            if inside and states[k] == UNKNOWN and k not in ray:
                ray.append(k)
        for k in ray:
            if k not in seen:
                seen.add(k)
                out[b] += 1
    return out


def _room(rng: np.random.Generator) -> np.ndarray:
    states = np.full((24, 24, 6), UNKNOWN, dtype=np.int8)
    states[8:16, 8:16, :] = FREE
    for _ in range(12):
        x, y, z = rng.integers(0, 24), rng.integers(0, 24), rng.integers(0, 6)
        states[x, y, z] = OCCUPIED
    states[4:6, 2:20, :] = OCCUPIED  # a wall
    return states


def test_open_unknown_box_counts_every_crossed_voxel_once():
    states = np.full((10, 10, 10), UNKNOWN, dtype=np.int8)
    lo = np.zeros(3)
    origin = np.array([[0.55, 0.55, 0.55]])
    dirs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    bins = np.array([0, 1, 1])
    g = binned_gains(states, lo, RES, origin, dirs, bins, 2, 0.0, 0.32)
    # +x: voxels 5..8 (entered at t = 0, 0.05, 0.15, 0.25); +y the same; -x shares the start voxel
    assert g.tolist() == [[4, 3 + 3]]


def test_obstacle_stops_ray_and_near_obstacle_gives_nothing():
    states = np.full((10, 3, 3), UNKNOWN, dtype=np.int8)
    states[7, :, :] = OCCUPIED
    lo = np.zeros(3)
    d = np.array([[1.0, 0.0, 0.0]])
    far = binned_gains(states, lo, RES, np.array([[0.15, 0.15, 0.15]]), d, np.array([0]), 1, 0.45, 3.0)
    assert far[0, 0] == 6  # voxels 1..6, then the wall
    near = binned_gains(states, lo, RES, np.array([[0.55, 0.15, 0.15]]), d, np.array([0]), 1, 0.45, 3.0)
    assert near[0, 0] == 0  # the wall at 0.15 m: inside the minimum range, no reading


def test_random_rooms_match_brute_force():
    rng = np.random.default_rng(3)
    dirs, bins = circle_directions(12, sensor_elevations_rad(43.0, 3))
    for trial in range(3):
        states = _room(rng)
        lo = np.array([-1.2, -1.2, 0.0])
        # off voxel borders: a ray along a border may go either way
        origins = np.array([[0.031 + 0.1 * trial, -0.067, 0.33], [-0.287, 0.213, 0.27]])
        got = binned_gains(states, lo, RES, origins, dirs, bins, 12, 0.45, 1.5)
        for p, o in enumerate(origins):
            want = brute_force(states, lo, o, dirs, bins, 12, 0.45, 1.5)
            assert np.array_equal(got[p], want), (trial, p, got[p], want)
        assert got.sum() > 0


def test_window_gains_sum_neighbouring_bins_circularly():
    b = np.array([[1, 2, 3, 4]])
    assert window_gains(b, 3).tolist() == [[4 + 1 + 2, 1 + 2 + 3, 2 + 3 + 4, 3 + 4 + 1]]
    assert window_gains(b, 1).tolist() == b.tolist()


def test_seen_voxels_are_the_voxels_counted():
    from shared.mapping.viewpoint_gain import seen_voxels

    rng = np.random.default_rng(5)
    states = _room(rng)
    lo = np.array([-1.2, -1.2, 0.0])
    dirs, bins = circle_directions(12, sensor_elevations_rad(43.0, 3))
    origin = np.array([-0.287, 0.213, 0.27])
    marks = seen_voxels(states, lo, RES, origin, dirs, 0.45, 1.5)
    total = binned_gains(states, lo, RES, origin[None], dirs, bins, 12, 0.45, 1.5).sum()
    assert marks.sum() == total > 0
    assert (states[marks] == UNKNOWN).all()


def test_origins_outside_the_box_match_brute_force():
    """A ray that starts outside the states box counts what it crosses once it enters (and nothing after
    it leaves again)."""
    rng = np.random.default_rng(11)
    dirs, bins = circle_directions(12, sensor_elevations_rad(43.0, 3))
    states = _room(rng)
    lo = np.array([-1.2, -1.2, 0.0])
    origins = np.array([[-1.513, 0.047, 0.33], [0.071, 1.437, 0.29], [0.033, -0.021, 0.95]])
    got = binned_gains(states, lo, RES, origins, dirs, bins, 12, 0.45, 1.5)
    for p, o in enumerate(origins):
        assert np.array_equal(got[p], brute_force(states, lo, o, dirs, bins, 12, 0.45, 1.5)), p
    assert got[:2].sum() > 0


def test_a_kept_workspace_gives_the_fresh_counts_call_after_call():
    from shared.mapping.viewpoint_gain import GainWorkspace

    rng = np.random.default_rng(4)
    dirs, bins = circle_directions(12, sensor_elevations_rad(43.0, 3))
    lo = np.array([-1.2, -1.2, 0.0])
    ws = GainWorkspace()
    for trial in range(4):  # the same marks serve rooms of one shape, then of another
        states = _room(rng) if trial < 2 else _room(rng)[:, :18]
        origins = np.array([[0.031 + 0.05 * trial, -0.067, 0.33], [-0.287, 0.213, 0.27]])
        kept = binned_gains(states, lo, RES, origins, dirs, bins, 12, 0.45, 1.5, ws)
        fresh = binned_gains(states, lo, RES, origins, dirs, bins, 12, 0.45, 1.5)
        assert np.array_equal(kept, fresh), trial


def test_workspace_marks_start_over_before_they_run_out():
    from shared.mapping.viewpoint_gain import _MARK_LIMIT, GainWorkspace

    ws = GainWorkspace()
    seen, base = ws.marks((4, 4, 2), 3)
    assert base == 0
    seen[0, 0, 0] = 3  # pose 3's mark, spent
    ws._next = _MARK_LIMIT - 2  # as after ~2**31 casts
    again, base = ws.marks((4, 4, 2), 5)
    assert base == 0 and not again.any()  # zeroed: no old mark can match a new pose's
