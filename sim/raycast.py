"""Ray casting for the simulated depth sensor.

``Open3dRaycaster`` casts against triangle meshes of the static world (built once) and intersects the
robots' vertical cylinders analytically; ``PyBulletRaycaster`` asks the physics engine (slow, the
reference). Both return the distance along each unit ray to the first hit, ``inf`` for none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import open3d as o3d

from shared.world import Box, Cylinder, Obstacle, Sphere, World
from sim.bullet import p

# pybullet's rayTestBatch silently returns nothing for batches above this many rays.
PYBULLET_MAX_RAYS_PER_BATCH = 16383
# Polygon resolution of round obstacles: a chord sags r * (1 - cos(pi / N)), 0.02 mm for r = 0.5 m.
ROUND_SEGMENTS = 360
# The floor mesh reaches this far beyond the arena, in metres, so no downward ray misses it.
FLOOR_MARGIN_M = 100.0


@dataclass(frozen=True)
class RobotCylinder:
    """A robot's body as an upright cylinder: centre (x, y) in metres, spanning z in [z_lo_m, z_hi_m]."""

    x_m: float
    y_m: float
    radius_m: float
    z_lo_m: float
    z_hi_m: float


class _MeshBuilder:
    """Collects vertices and triangles (counter-clockwise seen from outside)."""

    def __init__(self) -> None:
        self.vertices: list[np.ndarray] = []
        self.triangles: list[np.ndarray] = []
        self.n_vertices = 0

    def add(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        """Append one part; its triangle indices are local to ``vertices``."""
        self.vertices.append(np.asarray(vertices, dtype=np.float64))
        self.triangles.append(np.asarray(triangles, dtype=np.int64) + self.n_vertices)
        self.n_vertices += len(vertices)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Return (vertices (V, 3) float32, triangles (T, 3) uint32)."""
        return (
            np.concatenate(self.vertices).astype(np.float32),
            np.concatenate(self.triangles).astype(np.uint32),
        )


_BOX_FACES = np.array(
    [[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4],
     [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]]
)  # fmt: skip


def box_mesh(center: tuple[float, float, float], size: tuple[float, float, float], yaw_rad: float):
    """Return (vertices, triangles) of a box turned ``yaw_rad`` about z."""
    hx, hy, hz = (s / 2.0 for s in size)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    xy = corners @ np.array([[c, s], [-s, c]]) + np.array(center[:2])
    lo = np.column_stack([xy, np.full(4, center[2] - hz)])
    hi = np.column_stack([xy, np.full(4, center[2] + hz)])
    return np.vstack([lo, hi]), _BOX_FACES


def cylinder_mesh(center: tuple[float, float, float], radius: float, height: float, n: int = ROUND_SEGMENTS):
    """Return (vertices, triangles) of an upright cylinder with ``n`` sides."""
    a = np.arange(n) * (2.0 * math.pi / n)
    ring = np.column_stack([center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)])
    z0, z1 = center[2] - height / 2.0, center[2] + height / 2.0
    verts = np.vstack(
        [
            np.column_stack([ring, np.full(n, z0)]),
            np.column_stack([ring, np.full(n, z1)]),
            [[center[0], center[1], z0], [center[0], center[1], z1]],
        ]
    )
    i = np.arange(n)
    j = (i + 1) % n
    side = np.vstack([np.column_stack([i, j, j + n]), np.column_stack([i, j + n, i + n])])
    bottom = np.column_stack([np.full(n, 2 * n), j, i])
    top = np.column_stack([np.full(n, 2 * n + 1), i + n, j + n])
    return verts, np.vstack([side, bottom, top])


def sphere_mesh(center: tuple[float, float, float], radius: float, n: int = ROUND_SEGMENTS):
    """Return (vertices, triangles) of a latitude-longitude sphere, ``n`` meridians, n/2 rings."""
    n_lat = max(n // 2, 2)
    theta = np.arange(1, n_lat) * (math.pi / n_lat)  # polar angle of each inner ring
    phi = np.arange(n) * (2.0 * math.pi / n)
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring_pts = np.stack([st * np.cos(phi), st * np.sin(phi), np.broadcast_to(ct, (n_lat - 1, n))], axis=-1)
    verts = np.vstack([ring_pts.reshape(-1, 3), [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]]) * radius + center
    n_ring = n_lat - 1
    north, south = n_ring * n, n_ring * n + 1
    i = np.arange(n)
    j = (i + 1) % n
    tris = [np.column_stack([np.full(n, north), i, j])]
    for k in range(n_ring - 1):
        a, b = k * n, (k + 1) * n
        tris.append(np.column_stack([a + i, b + i, b + j]))
        tris.append(np.column_stack([a + i, b + j, a + j]))
    last = (n_ring - 1) * n
    tris.append(np.column_stack([np.full(n, south), last + j, last + i]))
    return verts, np.vstack(tris)


def obstacle_mesh(ob: Obstacle):
    """Return (vertices, triangles) of one obstacle."""
    if isinstance(ob, Box):
        return box_mesh(ob.center, ob.size, math.radians(ob.yaw_deg))
    if isinstance(ob, Cylinder):
        return cylinder_mesh(ob.center, ob.radius, ob.height)
    if isinstance(ob, Sphere):
        return sphere_mesh(ob.center, ob.radius)
    raise TypeError(f"unknown obstacle type {type(ob).__name__}")


def wall_boxes(world: World) -> list[tuple[tuple[float, float, float], tuple[float, float, float]]]:
    """Return the perimeter walls as (centre, size) boxes just outside the arena; none if height 0."""
    a = world.arena
    h, t = a.wall_height_m, a.wall_thickness_m
    if h <= 0 or t <= 0:
        return []
    (x0, y0), (x1, y1) = a.min_xy, a.max_xy
    w_x, w_y = x1 - x0 + 2 * t, y1 - y0  # the x-walls cover the corners
    cx, cy = (x0 + x1) / 2.0, (y0 + y1) / 2.0
    return [
        ((cx, y0 - t / 2, h / 2), (w_x, t, h)),
        ((cx, y1 + t / 2, h / 2), (w_x, t, h)),
        ((x0 - t / 2, cy, h / 2), (t, w_y, h)),
        ((x1 + t / 2, cy, h / 2), (t, w_y, h)),
    ]


def world_mesh(world: World) -> tuple[np.ndarray, np.ndarray]:
    """Return (vertices float32, triangles uint32) of the floor, walls and obstacles."""
    mb = _MeshBuilder()
    (x0, y0), (x1, y1) = world.arena.min_xy, world.arena.max_xy
    m = FLOOR_MARGIN_M
    floor = np.array(
        [[x0 - m, y0 - m, 0.0], [x1 + m, y0 - m, 0.0], [x1 + m, y1 + m, 0.0], [x0 - m, y1 + m, 0.0]]
    )
    mb.add(floor, np.array([[0, 1, 2], [0, 2, 3]]))
    for center, size in wall_boxes(world):
        mb.add(*box_mesh(center, size, 0.0))
    for ob in world.obstacles:
        mb.add(*obstacle_mesh(ob))
    return mb.arrays()


def ray_cylinder_distance(origins: np.ndarray, dirs: np.ndarray, cyl: RobotCylinder) -> np.ndarray:
    """Return the distance along each unit ray to where it enters the cylinder, ``inf`` if it misses.

    Rays starting inside the cylinder miss it (a sensor does not see the body it sits in)."""
    out = np.full(len(dirs), np.inf)
    o, d = _as_f64(origins), _as_f64(dirs)
    _cylinder_entry_min(o, d, cyl.x_m, cyl.y_m, cyl.radius_m, cyl.z_lo_m, cyl.z_hi_m, out)
    return out


def _as_f64(a: np.ndarray) -> np.ndarray:
    """Return ``a`` as a C-contiguous float64 array (no copy when it is one)."""
    return np.ascontiguousarray(a, dtype=np.float64)


@numba.njit(cache=True)
def _cylinder_entry_min(origins, dirs, cx, cy, radius, z_lo, z_hi, t):
    """Lower each ray's ``t`` to where it enters the upright cylinder (side, then top and bottom caps), if it
    does so sooner; rays that start inside the cylinder's circle never hit its side."""
    r2 = radius * radius
    for i in range(dirs.shape[0]):
        ox, oy, oz = origins[i, 0] - cx, origins[i, 1] - cy, origins[i, 2]
        dx, dy, dz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        best = np.inf
        a = dx * dx + dy * dy
        b = ox * dx + oy * dy
        c = ox * ox + oy * oy - r2
        disc = b * b - a * c
        if disc >= 0 and a > 0 and c > 0:
            t_side = (-b - math.sqrt(disc)) / a
            z_side = oz + t_side * dz
            if t_side > 0 and z_lo <= z_side <= z_hi:
                best = t_side
        for z_cap, outside in ((z_hi, oz > z_hi), (z_lo, oz < z_lo)):
            if not outside or dz == 0.0:  # a level ray never reaches a cap's plane
                continue
            t_cap = (z_cap - oz) / dz
            px, py = ox + t_cap * dx, oy + t_cap * dy
            if t_cap > 0 and px * px + py * py <= r2 and t_cap < best:
                best = t_cap
        if best < t[i]:
            t[i] = best


class Open3dRaycaster:
    """Casts rays against the static world's meshes (Open3D BVH) and the robots' cylinders (analytic)."""

    def __init__(self, world: World) -> None:
        vertices, triangles = world_mesh(world)
        self._scene = o3d.t.geometry.RaycastingScene()
        self._scene.add_triangles(o3d.core.Tensor(vertices), o3d.core.Tensor(triangles))

    def cast(
        self, origins: np.ndarray, dirs: np.ndarray, robots: tuple[RobotCylinder, ...] = ()
    ) -> np.ndarray:
        """Return (N,) float64 distances along unit rays ``dirs`` from ``origins`` (N, 3); inf for no hit."""
        rays = np.empty((len(dirs), 6), dtype=np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        t = self.cast_packed(rays).astype(np.float64)
        o, d = _as_f64(origins), _as_f64(dirs)
        for cyl in robots:
            _cylinder_entry_min(o, d, cyl.x_m, cyl.y_m, cyl.radius_m, cyl.z_lo_m, cyl.z_hi_m, t)
        return t

    def cast_packed(self, rays: np.ndarray) -> np.ndarray:
        """Return (N,) float32 distances for (N, 6) float32 rays (origin, unit direction); inf for no hit.

        The static world only, without conversions: for callers that cast millions of rays."""
        return self._scene.cast_rays(o3d.core.Tensor.from_numpy(rays))["t_hit"].numpy()


class PyBulletRaycaster:
    """Casts rays in a pybullet client with rayTestBatch (chunked); the reference for Open3dRaycaster."""

    def __init__(self, client_id: int, ray_length_m: float) -> None:
        self._client = client_id
        self._length_m = ray_length_m

    def cast(self, origins: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Return (N,) distances along unit rays up to the ray length; inf for no hit.

        Bodies containing a ray's origin are not hit by it (Bullet's rule), so a sensor misses its robot."""
        origins = np.broadcast_to(np.asarray(origins, dtype=np.float64), dirs.shape)
        ends = origins + dirs * self._length_m
        out = np.full(len(dirs), np.inf)
        for lo in range(0, len(dirs), PYBULLET_MAX_RAYS_PER_BATCH):
            hi = min(lo + PYBULLET_MAX_RAYS_PER_BATCH, len(dirs))
            hits = p.rayTestBatch(origins[lo:hi].tolist(), ends[lo:hi].tolist(), physicsClientId=self._client)
            for k, hit in enumerate(hits):
                if hit[0] >= 0:
                    out[lo + k] = hit[2] * self._length_m
        return out
