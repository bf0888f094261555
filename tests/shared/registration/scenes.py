"""Hand-made planar scenes for the registration tests: wall segments sampled as 2D cells."""

from __future__ import annotations

import numpy as np

from shared.geometry import Pose2D
from shared.registration.planar import grid_cells, transform_xy

CELL_M = 0.05


def segments_points(segments: list[tuple[float, float, float, float]], step_m: float = 0.01) -> np.ndarray:
    """Return points every ``step_m`` along each segment (x0, y0, x1, y1)."""
    out = []
    for x0, y0, x1, y1 in segments:
        n = max(2, int(np.hypot(x1 - x0, y1 - y0) / step_m))
        t = np.linspace(0.0, 1.0, n)
        out.append(np.column_stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]))
    return np.concatenate(out)


def box(cx: float, cy: float, w: float, h: float) -> list[tuple[float, float, float, float]]:
    """Return the four sides of an axis-aligned box."""
    x0, x1, y0, y1 = cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


def office_scene() -> np.ndarray:
    """Return an asymmetric 8 x 6 m room with an inner wall and boxes (points)."""
    segs = box(0.0, 0.0, 8.0, 6.0) + [(-1.0, -3.0, -1.0, 0.5), (2.0, 1.0, 4.0, 1.0)]
    segs += box(2.5, -1.5, 0.6, 0.9) + box(-2.8, 1.8, 0.8, 0.5) + box(0.6, 2.0, 0.4, 0.4)
    return segments_points(segs)


def symmetric_scene() -> np.ndarray:
    """Return a room symmetric under a half turn: two identical boxes at mirrored places."""
    segs = box(0.0, 0.0, 8.0, 6.0) + box(2.0, 1.0, 1.0, 0.6) + box(-2.0, -1.0, 1.0, 0.6)
    return segments_points(segs)


def corridor_scene() -> np.ndarray:
    """Return a long featureless corridor (two parallel walls, 20 m long, 1.5 m apart)."""
    return segments_points([(-10.0, -0.75, 10.0, -0.75), (-10.0, 0.75, 10.0, 0.75)])


def observe(points: np.ndarray, T_world_robot: Pose2D, keep: np.ndarray | None = None, noise_m: float = 0.01,
            seed: int = 0) -> np.ndarray:
    """Return the cells a robot at ``T_world_robot`` holds in its own frame (noisy, optionally a subset)."""
    rng = np.random.default_rng(seed)
    pts = points if keep is None else points[keep]
    own = transform_xy(T_world_robot.inverse(), pts) + rng.normal(0.0, noise_m, (len(pts), 2))
    return grid_cells(own, CELL_M)


def twin_rooms_scene() -> tuple[np.ndarray, np.ndarray]:
    """Return (room A's points, room B's points) of two rooms alike under a half turn about the origin: a
    12 x 6 m hall split at x = 0 by a wall with a 1 m door at y in [-0.5, 0.5]; room A alone holds a marker
    (a small box by its south wall), the only thing that tells the rooms apart."""
    def room(sign: float) -> list[tuple[float, float, float, float]]:
        segs = [(0.0, -3.0, 6.0, -3.0), (6.0, -3.0, 6.0, 3.0), (6.0, 3.0, 0.0, 3.0),  # room B's outer walls
                (0.0, 3.0, 0.0, 0.5), (0.0, -0.5, 0.0, -3.0)]  # the dividing wall, either side of the door
        segs += box(3.0, -1.5, 0.8, 0.4) + box(4.5, 1.5, 0.6, 0.6)
        return [(sign * a, sign * b, sign * c, sign * d) for a, b, c, d in segs]

    a, b = segments_points(room(-1.0) + box(-1.5, -2.6, 0.5, 0.4)), segments_points(room(1.0))
    return a, b
