"""OctoMap .bt export: OctoMap reads our files back, and writes the same bytes for the same map."""

import numpy as np
import octomap
import pytest

from services.bench.mapping_bench import room_ranges
from shared.mapping import FREE, OCCUPIED, UNKNOWN
from shared.mapping.octomap_io import states_to_bt_bytes
from shared.mapping.voxel_map import VoxelMap
from shared.sensor import SensorSpec, ranges_to_points

RES = 0.05
POSES = [(0.5, 0.3, 0.3), (-1.0, -1.0, 1.2), (2.0, 1.5, -2.5)]


def room_maps() -> tuple[VoxelMap, octomap.OcTree]:
    """Return our map and an OctoMap tree built from the same room scans."""
    spec = SensorSpec()
    rng = np.random.default_rng(3)
    vmap, tree = VoxelMap(RES), octomap.OcTree(RES)
    for x, y, yaw in POSES:
        origin, hits, ends = ranges_to_points(spec, room_ranges(spec, x, y, yaw, rng), x, y, yaw)
        directions = (ends - origin) / spec.max_range_m
        beyond = origin + directions * (spec.max_range_m + 1.0)  # OctoMap cuts these back to max range
        tree.insertPointCloud(np.vstack([hits, beyond]), origin, spec.max_range_m)
        vmap.insert_scan(origin, hits, ends)
    return vmap, tree


def read_with_octomap(data: bytes, tmp_path) -> octomap.OcTree:
    """Return the tree OctoMap's readBinary builds from .bt content."""
    path = tmp_path / "map.bt"
    path.write_bytes(data)
    tree = octomap.OcTree(RES)
    assert tree.readBinary(str(path).encode())
    return tree


def labels_over_extent(vmap: VoxelMap, tree: octomap.OcTree) -> tuple[np.ndarray, np.ndarray]:
    """Return our states and the tree's labels at the centres of every voxel of our allocated grid."""
    lo, hi = vmap.extent()
    ours, corner = vmap.states_box(tuple((np.array(lo) + 0.5) * RES), tuple((np.array(hi) - 0.5) * RES))
    idx = np.indices(ours.shape).reshape(3, -1).T
    theirs = tree.getLabels(corner + (idx + 0.5) * RES).reshape(ours.shape)
    return ours, theirs


def test_octomap_reads_our_map_back_voxel_for_voxel(tmp_path):
    vmap, _ = room_maps()
    vmap.write_bt(tmp_path / "written.bt")
    tree = read_with_octomap((tmp_path / "written.bt").read_bytes(), tmp_path)
    assert tree.getResolution() == pytest.approx(RES)
    ours, theirs = labels_over_extent(vmap, tree)
    known = ours != UNKNOWN
    assert known.sum() > 50_000
    assert np.mean(theirs[known] == ours[known]) >= 0.999
    assert np.all(theirs[~known] == UNKNOWN)


def test_same_map_gives_the_same_bytes_as_octomap_write_binary():
    vmap, tree = room_maps()
    assert vmap.to_bt_bytes() == tree.writeBinary()


def test_uniform_aligned_block_is_pruned_like_octomap(tmp_path):
    states = np.full((2, 2, 2), FREE, dtype=np.int8)
    data = states_to_bt_bytes(states, (0, 0, 0), RES)
    # Root, then one inner node per level from 15 down to 2, then the pruned level-1 free leaf.
    assert b"\nsize 16\n" in data
    tree = octomap.OcTree(RES)
    for idx in np.indices((2, 2, 2)).reshape(3, -1).T:
        tree.updateNode((idx + 0.5) * RES, False)
    assert data == tree.writeBinary()
    read = read_with_octomap(data, tmp_path)
    probes = (np.array([[0, 0, 0], [1, 1, 1], [2, 0, 0], [-1, 0, 0]]) + 0.5) * RES
    assert read.getLabels(probes).tolist() == [FREE, FREE, UNKNOWN, UNKNOWN]


def test_mixed_and_misaligned_blocks_stay_voxel_exact(tmp_path):
    rng = np.random.default_rng(5)
    states = rng.choice(np.array([UNKNOWN, FREE, OCCUPIED], dtype=np.int8), size=(7, 5, 6))
    states[:4, :4, :4] = OCCUPIED  # a prunable corner, misaligned below
    lo_index = (-3, 1, -2)
    tree = read_with_octomap(states_to_bt_bytes(states, lo_index, RES), tmp_path)
    idx = np.indices(states.shape).reshape(3, -1).T
    labels = tree.getLabels((idx + lo_index + 0.5) * RES).reshape(states.shape)
    np.testing.assert_array_equal(labels, states)


def test_empty_map_writes_an_empty_tree(tmp_path):
    data = VoxelMap(RES).to_bt_bytes()
    assert data.startswith(b"# Octomap OcTree binary file\n")
    assert data.endswith(b"id OcTree\nsize 0\nres 0.05\ndata\n")
    assert read_with_octomap(data, tmp_path).size() == 0


def test_indices_beyond_the_key_range_are_refused():
    with pytest.raises(ValueError):
        states_to_bt_bytes(np.full((1, 1, 1), FREE, dtype=np.int8), (32768, 0, 0), RES)
