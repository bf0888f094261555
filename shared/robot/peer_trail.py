"""Where an unplaced peer has been (initial poses unknown, issue 15).

Until the server places both robots, a robot cannot tell where a peer stands in its own frame, so it cannot
cut the peer's body out of its depth frames, and the sticky obstacle memory keeps the body as a wall (office
seed 1: a peer's start-up spin left 26 columns across a corridor, and the robot never moved again). The
robot keeps the positions the peer reported in the peer's own frame; once both are placed, it forgets the
memory along them. Bounded: past ``max_points`` every other point is dropped and the spacing doubles.
"""

from __future__ import annotations

import math

import numpy as np

TRAIL_SPACING_M = 0.1  # half the body's radius: discs of the trail-clear radius overlap along the path
TRAIL_MAX_POINTS = 4000  # 400 m of path at the first spacing (~64 kB per peer)


class PeerTrail:
    """The decimated positions (x, y) that one peer reported in its own frame while it could not be placed."""

    def __init__(self, spacing_m: float = TRAIL_SPACING_M, max_points: int = TRAIL_MAX_POINTS) -> None:
        if not (math.isfinite(spacing_m) and spacing_m > 0.0) or max_points < 2:
            raise ValueError(f"PeerTrail needs spacing_m > 0 and max_points >= 2: {spacing_m}, {max_points}")
        self.spacing_m = spacing_m
        self.max_points = max_points
        self._points: list[tuple[float, float]] = []
        self.thinned = 0  # times the trail was thinned to stay within max_points

    def add(self, x: float, y: float) -> None:
        """Keep a finite reported position lying ``spacing_m`` or more from the last one kept."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return
        if self._points and math.hypot(x - self._points[-1][0], y - self._points[-1][1]) < self.spacing_m:
            return
        self._points.append((x, y))
        if len(self._points) > self.max_points:
            self._points = self._points[::2]
            self.spacing_m *= 2.0
            self.thinned += 1

    def points(self) -> np.ndarray:
        """Return the kept positions as an (N, 2) array."""
        return np.asarray(self._points, dtype=np.float64).reshape(-1, 2)

    def __len__(self) -> int:
        return len(self._points)
