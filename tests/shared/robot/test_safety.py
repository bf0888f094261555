"""Safety look-ahead: swept floor, corridor geometry, corridor classification, robots in the way."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.geometry import Pose2D
from shared.mapping import FREE, OCCUPIED
from shared.mapping.voxel_map import VoxelMap
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import (
    Corridor,
    SeenWay,
    SweptArea,
    beside_part_seen,
    check_corridor,
    column_states,
    corridor_points,
    robot_in_corridor,
)

from .map_builders import RADIUS_M, RES, centres, corridor_probe, free_box, wall_x, wall_y

BAND = (0.08, 0.55)


def _memory() -> ObstacleMemory:
    return ObstacleMemory(RES, *BAND)


def _swept() -> SweptArea:
    return SweptArea(RES, 0.18)


# ---- SweptArea -------------------------------------------------------------------------------------


def test_swept_area_covers_the_footprint_disc():
    s = SweptArea(RES, 0.18)
    s.add(1.0, 1.0)
    assert s.contains(np.array([[1.0, 1.0], [1.15, 1.0], [1.0, 0.85]])).all()
    assert not s.contains(np.array([[1.25, 1.0], [1.0, 1.25], [1.17, 1.17]])).any()


def test_swept_area_skips_moves_under_half_a_cell():
    s = SweptArea(RES, 0.1)
    s.add(0.0, 0.0)
    s.add(0.02, 0.0)  # < 2.5 cm: skipped, the footprint is not moved
    before = s.block(np.array([-0.5, -0.5]), (20, 20)).sum()
    s.add(0.3, 0.0)
    after = s.block(np.array([-0.5, -0.5]), (20, 20))
    assert after.sum() > before
    assert s.contains(np.array([[0.3, 0.0]]))[0]


def test_swept_block_agrees_with_contains():
    s = SweptArea(RES, 0.18)
    s.add(-0.7, 0.4)
    origin = np.array([-30, -10]) * RES
    b = s.block(origin, (40, 40))
    ii, jj = np.nonzero(b)
    centres = origin + (np.stack([ii, jj], axis=1) + 0.5) * RES
    assert len(centres) > 20
    assert s.contains(centres).all()
    assert b.sum() == s.grid._counts.astype(bool).sum()


# ---- corridor geometry ---------------------------------------------------------------------------


def test_corridor_points_ahead_of_a_pose_facing_plus_y():
    p = Pose2D(1.0, 2.0, math.pi / 2)
    pts = corridor_points(p, 1, half_width_m=0.2, start_m=0.1, length_m=0.5, step_m=0.05)
    assert pts[:, 0].min() == pytest.approx(0.8)
    assert pts[:, 0].max() == pytest.approx(1.2)
    assert pts[:, 1].min() == pytest.approx(2.1)
    assert pts[:, 1].max() == pytest.approx(2.5)
    # 9 rows forward (0.1 .. 0.5) by 9 samples across (-0.2 .. 0.2).
    assert len(pts) == 9 * 9


def test_corridor_points_behind_mirror_the_ones_ahead():
    p = Pose2D(0.5, -0.5, 0.3)
    ahead = corridor_points(p, 1, 0.18, 0.13, 0.6)
    behind = corridor_points(p, -1, 0.18, 0.13, 0.6)
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    along_ahead = (ahead[:, 0] - p.x) * c + (ahead[:, 1] - p.y) * s
    along_behind = (behind[:, 0] - p.x) * c + (behind[:, 1] - p.y) * s
    assert along_ahead.min() == pytest.approx(0.13)
    assert along_ahead.max() == pytest.approx(0.6, abs=0.051)
    np.testing.assert_allclose(np.sort(along_behind), np.sort(-along_ahead))
    side = -(ahead[:, 0] - p.x) * s + (ahead[:, 1] - p.y) * c
    assert np.abs(side).max() == pytest.approx(0.18)


def test_corridor_shorter_than_its_start_is_one_row():
    pts = corridor_points(Pose2D(), 1, 0.1, 0.3, 0.1)
    assert np.allclose(pts[:, 0], 0.3)


# ---- corridor classification ---------------------------------------------------------------------


def test_empty_map_corridor_is_unknown():
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.6)
    assert check_corridor(VoxelMap(RES), _swept(), _memory(), pts, *BAND) is Corridor.UNKNOWN


def test_no_points_is_clear():
    assert check_corridor(VoxelMap(RES), _swept(), _memory(), np.zeros((0, 2)), *BAND) is Corridor.CLEAR


def test_corridor_seen_free_is_clear():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 2.0, -0.5, 0.5)
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.8)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.CLEAR


def test_wall_in_the_corridor_blocks_it():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 2.0, -0.5, 0.5)
    wall_x(vmap, 0.6, -0.5, 0.5, from_x=-0.5)
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.8)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.BLOCKED
    # The same wall behind the robot does not block driving forward ... but it blocks reversing.
    p = Pose2D(1.2, 0.0, 0.0)
    assert check_corridor(vmap, _swept(), _memory(), corridor_points(p, 1, 0.18, 0.13, 0.5), *BAND) in (
        Corridor.CLEAR,
        Corridor.UNKNOWN,
    )
    assert (
        check_corridor(vmap, _swept(), _memory(), corridor_points(p, -1, 0.18, 0.13, 0.8), *BAND)
        is Corridor.BLOCKED
    )


def test_a_wall_beside_the_corridor_does_not_block_it():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 2.0, -0.5, 0.5)
    for y in centres(0.4, 0.5):  # a strip along y = 0.45, outside the 0.18 m half-width
        for z in centres(0.1, 0.5):
            for _ in range(2):
                vmap.insert_scan(np.array([-0.5, y, z]), np.array([[1.0, y, z]]), np.zeros((0, 3)))
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.8)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.CLEAR


def test_remembered_obstacle_blocks_even_where_the_map_is_free():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 2.0, -0.5, 0.5)
    mem = _memory()
    for _ in range(mem.min_hits):
        mem.add_hits(np.array([[0.52, 0.02, 0.3]]))
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.8)
    assert check_corridor(vmap, _swept(), mem, pts, *BAND) is Corridor.BLOCKED


def test_swept_floor_counts_as_free_when_unseen():
    swept = _swept()
    for x in np.arange(0.0, 1.2, 0.05):
        swept.add(float(x), 0.0)
    pts = corridor_points(Pose2D(), 1, 0.15, 0.13, 0.8)
    assert check_corridor(VoxelMap(RES), swept, _memory(), pts, *BAND) is Corridor.CLEAR


def test_a_way_the_fleet_has_seen_counts_as_free_where_this_map_knows_nothing():
    pts = corridor_points(Pose2D(), 1, 0.15, 0.13, 0.8)
    on_way = SeenWay(np.array([(0.0, 0.0), (0.5, 0.0), (1.5, 0.0)]), 0.2)
    assert check_corridor(VoxelMap(RES), _swept(), _memory(), pts, *BAND, seen_way=on_way) is Corridor.CLEAR
    short = SeenWay(np.array([(0.0, 0.0), (0.4, 0.0)]), 0.2)  # ends before the corridor does
    assert check_corridor(VoxelMap(RES), _swept(), _memory(), pts, *BAND, seen_way=short) is Corridor.UNKNOWN
    vmap = VoxelMap(RES)  # what this robot sees occupied still blocks
    free_box(vmap, -0.5, 2.0, -0.5, 0.5)
    wall_x(vmap, 0.6, -0.5, 0.5, from_x=-0.5)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND, seen_way=on_way) is Corridor.BLOCKED


def test_seen_way_contains_points_within_its_half_width_of_any_segment():
    way = SeenWay(np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]), 0.1)
    pts = np.array([(0.5, 0.09), (0.5, 0.11), (1.09, 0.5), (1.11, 0.5), (1.0, 1.09), (1.0, 1.11), (-0.09, 0)])
    assert way.contains(pts).tolist() == [True, False, True, False, True, False, True]
    assert SeenWay(np.array([(0.0, 0.0)]), 0.1).contains(pts[:1]).tolist() == [False]
    brute = [min(_segment_distance(p, a, b) for a, b in zip(way.points[:-1], way.points[1:], strict=True))
             <= 0.1 for p in np.random.default_rng(3).uniform(-0.5, 1.5, (200, 2))]
    assert way.contains(np.random.default_rng(3).uniform(-0.5, 1.5, (200, 2))).tolist() == brute


def _segment_distance(p, a, b) -> float:
    """Distance from p to the segment ab, by sampling it densely (the brute force)."""
    ts = np.linspace(0.0, 1.0, 20001)
    return float(np.hypot(*(a + ts[:, None] * (b - a) - p).T).min())


def test_unknown_tolerance_allows_a_small_unknown_share():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 0.7, -0.5, 0.5)  # the last ~0.1 m of the corridor stays unknown
    pts = corridor_points(Pose2D(), 1, 0.18, 0.13, 0.8)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.UNKNOWN
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND, unknown_tolerance=0.3) is Corridor.CLEAR


def test_a_box_seen_only_from_above_is_not_known_free():
    """Rays from above stop at the top of a 0.3 m box: only the band above it is seen free."""
    vmap = VoxelMap(RES)
    for x in centres(0.4, 0.9):
        for y in centres(-0.25, 0.25):
            # Looking down from 1.2 m: the ray clears the voxels above the box's top at 0.3 m.
            vmap.insert_scan(np.array([x, y, 1.2]), np.zeros((0, 3)), np.array([[x, y, 0.31]]))
    xy = np.array([[0.62, 0.02], [0.72, -0.08]])
    occupied, known_free = column_states(vmap, xy, *BAND)
    assert not occupied.any()
    assert not known_free.any()
    # With a lax threshold the same columns would pass for free floor: the threshold is what protects.
    _, lax = column_states(vmap, xy, *BAND, known_fraction=0.4)
    assert lax.all()
    pts = corridor_points(Pose2D(0.3, 0.0, 0.0), 1, 0.15, 0.2, 0.5)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.UNKNOWN


def test_column_states_occupied_and_known_free():
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 1.5, -0.5, 0.5)
    wall_x(vmap, 1.02, -0.1, 0.1, from_x=-0.5)
    occupied, free = column_states(vmap, np.array([[0.0, 0.0], [1.02, 0.02], [5.0, 5.0]]), *BAND)
    assert occupied.tolist() == [False, True, False]
    assert free.tolist() == [True, False, False]


# ---- other robots --------------------------------------------------------------------------------


def test_robot_in_corridor_ahead_and_behind():
    p = Pose2D(0.0, 0.0, 0.0)
    assert robot_in_corridor(p, 1, [(0.8, 0.1)], length_m=1.0, clearance_m=0.46) is not None
    assert robot_in_corridor(p, -1, [(0.8, 0.1)], length_m=1.0, clearance_m=0.46) is None
    assert robot_in_corridor(p, -1, [(-0.8, 0.1)], length_m=1.0, clearance_m=0.46) is not None


def test_robot_beside_or_beyond_the_corridor_is_not_in_it():
    p = Pose2D(0.0, 0.0, 0.0)
    assert robot_in_corridor(p, 1, [(0.5, 0.6)], length_m=1.0, clearance_m=0.46) is None  # to the side
    assert robot_in_corridor(p, 1, [(1.6, 0.0)], length_m=1.0, clearance_m=0.46) is None  # too far
    assert robot_in_corridor(p, 1, [], length_m=1.0, clearance_m=0.46) is None


def test_robot_in_corridor_follows_the_heading():
    p = Pose2D(1.0, 1.0, math.pi / 2)
    assert robot_in_corridor(p, 1, [(1.1, 1.7)], length_m=1.0, clearance_m=0.46) is not None
    assert robot_in_corridor(p, 1, [(1.7, 1.1)], length_m=1.0, clearance_m=0.46) is None


def test_robot_in_corridor_names_the_nearest_robot_in_the_way():
    p = Pose2D(0.0, 0.0, 0.0)
    assert robot_in_corridor(p, 1, [(0.9, 0.0), (0.5, 0.6), (0.5, 0.1)], length_m=1.0, clearance_m=0.46) == 2


# ---- a box corner no ray ended on ------------------------------------------------------------------

BOX_C, BOX_HALF_M, BOX_YAW = np.array([1.0, 0.4]), 0.2, math.radians(15.0)  # a 0.4 m box at 15° to the grid


def _box_frame(u: float, v: float) -> np.ndarray:
    """Return the point ``u`` along the box's south face and ``v`` south of its centre (m), in the map frame:
    the box's south-east corner is (0.2, 0.2)."""
    c, s = math.cos(BOX_YAW), math.sin(BOX_YAW)
    return BOX_C + u * np.array([c, s]) + v * np.array([s, -c])


def _ray_rows(vmap: VoxelMap, ends: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """Insert max-range rays from each (start, end) pair at every height of the band."""
    for a, b in ends:
        for z in centres(0.0, 0.6):
            vmap.insert_scan(np.array([a[0], a[1], z]), np.zeros((0, 3)), np.array([[b[0], b[1], z]]))


def _map_grazing_the_corner() -> VoxelMap:
    """Return a map of the floor round the 0.4 m box's south-east corner, cleared by horizontal rays along
    its south and its east face, 5 mm to 0.6 m outside them, and of the band over its top, cleared by rays
    from above that stop on it: none ends on a face, so the box's inside stays unknown under a free top."""
    vmap = VoxelMap(RES)
    gaps = np.arange(0.005, 0.6, 0.01)
    h = BOX_HALF_M
    _ray_rows(vmap, [(_box_frame(-1.0, h + g), _box_frame(1.0, h + g)) for g in gaps])
    _ray_rows(vmap, [(_box_frame(h + g, -1.0), _box_frame(h + g, 1.0)) for g in gaps])
    for u in np.arange(-h + 0.01, h, 0.02):
        for v in np.arange(-h + 0.01, h, 0.02):
            x, y = _box_frame(u, v)
            vmap.insert_scan(np.array([x, y, 1.2]), np.zeros((0, 3)), np.array([[x, y, 0.41]]))
    return vmap


def _passing_the_corner(vmap: VoxelMap, clearance_m: float) -> np.ndarray:
    """Return the 0.6 m corridor of a 0.18 m body driving east along the south face, ``clearance_m`` off
    its line; the corridor begins 2 cm before the corner."""
    x, y = _box_frame(0.05, BOX_HALF_M + RADIUS_M + clearance_m)
    return corridor_probe(vmap).points(Pose2D(float(x), float(y), BOX_YAW), 1, 0.6)


def test_grazing_rays_clear_a_rotated_box_corner():
    """The collision's cause: at the corner the columns read known free, though part of each is box, and
    a corridor that cuts the corner by 3 cm (the body by 1 cm) passes as clear on the map alone."""
    vmap = _map_grazing_the_corner()
    corner = np.array([_box_frame(BOX_HALF_M - 0.01, BOX_HALF_M - 0.01)])
    occupied, free = column_states(vmap, corner, *BAND)
    assert not occupied[0] and free[0]
    pts = _passing_the_corner(vmap, -0.01)
    assert check_corridor(vmap, _swept(), _memory(), pts, *BAND) is Corridor.CLEAR


def test_a_corridor_beside_the_unknown_inside_of_a_box_is_not_clear():
    """The probe counts a free column with a part-seen one (the box's inside, under its free top) a voxel
    away as unknown: the corridor that cuts the corner is unknown; with more than a voxel to spare it is
    clear again."""
    vmap = _map_grazing_the_corner()
    probe = corridor_probe(vmap)
    assert probe.state(_passing_the_corner(vmap, -0.01)) is Corridor.UNKNOWN
    assert probe.state(_passing_the_corner(vmap, 0.02)) is Corridor.UNKNOWN
    assert probe.state(_passing_the_corner(vmap, 0.08)) is Corridor.CLEAR


def test_a_wall_seen_face_on_does_not_make_its_free_side_unknown():
    """Behind a hit wall the map is unknown, but the wall's occupied voxels stand between: the corridor
    along it stays clear."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 1.5, -0.5, 0.5)
    wall_y(vmap, 0.52, -0.5, 1.5, from_y=0.0)
    probe = corridor_probe(vmap)
    assert probe.state(probe.points(Pose2D(0.0, 0.25, 0.0), 1, 0.8)) is Corridor.CLEAR


def test_floor_never_seen_beside_the_corridor_does_not_make_it_unknown():
    """A column never seen at all (floor not yet looked at) a voxel beside the corridor is left out."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 1.2, -0.25, 0.25)  # the corridor (0.2 m each side) and a voxel more, no further
    probe = corridor_probe(vmap)
    assert probe.state(probe.points(Pose2D(0.0, 0.0, 0.0), 1, 0.8)) is Corridor.CLEAR


def test_a_swept_neighbour_is_no_unknown_one():
    """The floor the body covered is free by construction: a free column beside an unseen but swept strip
    stays free."""
    vmap = VoxelMap(RES)
    free_box(vmap, -0.5, 1.2, -0.5, -0.1)
    free_box(vmap, -0.5, 1.2, 0.1, 0.5)  # the strip |y| < 0.1 is never seen
    swept = _swept()
    for x in np.arange(-0.3, 1.2, 0.05):
        swept.add(float(x), 0.0)
    probe = corridor_probe(vmap, swept)
    pts = probe.points(Pose2D(0.0, 0.0, 0.0), 1, 0.8)
    assert probe.state(pts) is Corridor.CLEAR
    assert corridor_probe(vmap).state(pts) is Corridor.UNKNOWN


def test_beside_part_seen_looks_each_column_up_once_with_the_same_answer():
    """The ring's lookup of unique columns against the spelled-out rule, one neighbour at a time."""
    vmap = _map_grazing_the_corner()
    swept = _swept()
    swept.add(1.6, -0.1)
    rng = np.random.default_rng(5)
    xy = rng.uniform((0.6, -0.4), (1.9, 0.9), size=(300, 2))
    res = vmap.resolution_m
    zs = np.arange(BAND[0] + res / 2, BAND[1], res)
    expected = np.zeros(len(xy), dtype=bool)
    for off in np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]) * res:
        nb = xy + off
        st = np.stack([vmap.states_at(np.column_stack([nb, np.full(len(nb), z)])) for z in zs])
        share = np.mean(st == FREE, axis=0)
        part = ~np.any(st == OCCUPIED, axis=0) & (share > 0) & (share < 0.75) & ~swept.contains(nb)
        expected |= part
    got = beside_part_seen(vmap, swept, xy, *BAND, res)
    assert expected.any() and not expected.all()
    np.testing.assert_array_equal(got, expected)


def test_a_part_seen_neighbour_the_body_swept_is_not_counted():
    """The ring leaves out a part-seen column that the body has covered: it is free by construction."""
    vmap = VoxelMap(RES)
    x, y = 0.525, 0.525  # a column seen only above 0.31 m
    vmap.insert_scan(np.array([x, y, 1.2]), np.zeros((0, 3)), np.array([[x, y, 0.31]]))
    beside = np.array([[x + RES, y]])
    assert beside_part_seen(vmap, _swept(), beside, *BAND, RES).tolist() == [True]
    swept = SweptArea(RES, 0.0)
    swept.add(x, y)
    assert beside_part_seen(vmap, swept, beside, *BAND, RES).tolist() == [False]
