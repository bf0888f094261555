"""Hand-made VoxelMaps for the robot tests: free boxes and thin walls, built from real ray insertions."""

from __future__ import annotations

import math

import numpy as np

from shared.mapping.voxel_map import VoxelMap
from shared.robot.obstacle_memory import ObstacleMemory
from shared.robot.safety import CorridorProbe, SweptArea

RES = 0.05


def centres(lo: float, hi: float) -> np.ndarray:
    """Return voxel-centre coordinates between lo and hi (so rays never run along voxel borders)."""
    i0, i1 = math.floor(lo / RES + 1e-9), math.ceil(hi / RES - 1e-9)
    return (np.arange(i0, i1) + 0.5) * RES


def free_box(vmap: VoxelMap, x0: float, x1: float, y0: float, y1: float, z0=0.0, z1=0.6) -> None:
    """Make a box known free with horizontal max-range rays along +x (one scan per row)."""
    for y in centres(y0, y1):
        for z in centres(z0, z1):
            vmap.insert_scan(np.array([x0, y, z]), np.zeros((0, 3)), np.array([[x1, y, z]]))


def wall_x(vmap: VoxelMap, x: float, y0: float, y1: float, from_x: float, z0=0.0, z1=0.6) -> None:
    """Hit a thin wall at ``x`` for y in [y0, y1) with horizontal rays from ``from_x`` (twice)."""
    for _ in range(2):
        for y in centres(y0, y1):
            for z in centres(z0, z1):
                vmap.insert_scan(np.array([from_x, y, z]), np.array([[x, y, z]]), np.zeros((0, 3)))


def wall_y(vmap: VoxelMap, y: float, x0: float, x1: float, from_y: float, z0=0.0, z1=0.6) -> None:
    """Hit a thin wall at ``y`` for x in [x0, x1) with rays along y from ``from_y`` (twice)."""
    for _ in range(2):
        for x in centres(x0, x1):
            for z in centres(z0, z1):
                vmap.insert_scan(np.array([x, from_y, z]), np.array([[x, y, z]]), np.zeros((0, 3)))


BAND_M = (0.08, 0.55)  # the planner's default height band
RADIUS_M = 0.18


def room_behind_a_gap(gap_m: float) -> VoxelMap:
    """Floor known free up to x = 4 but an unknown room beyond; a wall at x = 2 with a gap of ``gap_m``
    about y = 0 (0.5 m: narrower than the full margin lets a 0.18 m body through, wider than the narrow),
    and a screen behind it."""
    vmap = VoxelMap(RES)
    free_box(vmap, 0.0, 4.0, -2.0, 2.0)
    wall_x(vmap, 2.0, -2.0, -gap_m / 2, from_x=0.0)
    wall_x(vmap, 2.0, gap_m / 2, 2.0, from_x=0.0)
    wall_x(vmap, 2.8, -0.8, 0.8, from_x=2.1)  # a screen behind the gap: no look into the room through it
    wall_x(vmap, 5.5, -2.0, 2.0, from_x=5.4)  # the room's far wall, seen from inside once
    return vmap


def corridor_probe(
    vmap: VoxelMap, swept: SweptArea | None = None, memory: ObstacleMemory | None = None
) -> CorridorProbe:
    """Return a CorridorProbe for a 0.18 m body on ``vmap`` (an empty swept area and memory by default)."""
    swept = swept if swept is not None else SweptArea(RES, RADIUS_M)
    memory = memory if memory is not None else ObstacleMemory(RES, *BAND_M)
    return CorridorProbe(vmap, swept, memory, BAND_M, RADIUS_M)
