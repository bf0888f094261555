"""The thesis's evaluation measures (ch. 5.1), computed from sampled true robot states.

Per robot, from samples (t, x, y, v, ω) taken at a fixed rate (≥ 20 Hz):
- exploration path length  L  = Σ |p_k − p_{k−1}|                       (m)
- lateral stress           LS = ∫ |v(t)·ω(t)| dt ≈ Σ |v_k ω_k| Δt        (eq. 5.1, unit mass)
- tangential stress        TS = ∫ |a(t)| dt ≈ Σ |v_k − v_{k−1}|           (eq. 5.2, a = dv/dt)
Fleet: totals are sums over robots; mean and SD of path length are over robots (population SD).
Explored percentage EP = 100 · explored / explorable (eq. 5.3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass
class RobotMeasures:
    """Running measures of one robot."""

    name: str
    path_length_m: float = 0.0
    lateral_stress: float = 0.0
    tangential_stress: float = 0.0
    collisions: int = 0
    collisions_robot: int = 0  # of ``collisions``: those that touched another robot
    collisions_world: int = 0  # of ``collisions``: those that touched the world (walls, obstacles)
    _last: tuple[float, float, float, float] | None = field(default=None, repr=False)

    def add_sample(
        self, t_s: float, x: float, y: float, v_mps: float, w_radps: float, collisions: int
    ) -> None:
        """Accumulate one true-state sample taken at sim time ``t_s``."""
        if self._last is not None:
            t0, x0, y0, v0 = self._last
            dt = t_s - t0
            if dt > 0:
                self.path_length_m += math.hypot(x - x0, y - y0)
                self.lateral_stress += abs(v_mps * w_radps) * dt
                self.tangential_stress += abs(v_mps - v0)
        self._last = (t_s, x, y, v_mps)
        self.collisions = collisions

    def as_dict(self) -> dict:
        """Return the per-robot summary fields."""
        return {
            "name": self.name,
            "path_length_m": round(self.path_length_m, 6),
            "lateral_stress": round(self.lateral_stress, 6),
            "tangential_stress": round(self.tangential_stress, 6),
            "collisions": self.collisions,
            "collisions_robot": self.collisions_robot,
            "collisions_world": self.collisions_world,
        }


def mean_sd(values: list[float]) -> tuple[float, float]:
    """Return the mean and population standard deviation (0, 0 for an empty list)."""
    if not values:
        return 0.0, 0.0
    m = sum(values) / len(values)
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / len(values))


def explored_percent(explored_voxels: int, explorable_voxels: int) -> float:
    """Return EP = 100·explored/explorable (0 when nothing is explorable)."""
    return 100.0 * explored_voxels / explorable_voxels if explorable_voxels else 0.0


def fleet_fields(robots: list[RobotMeasures]) -> dict:
    """Return the fleet-level summary fields of the episode contract."""
    lengths = [r.path_length_m for r in robots]
    mean, sd = mean_sd(lengths)
    return {
        "path_length_total_m": round(sum(lengths), 6),
        "path_length_mean_m": round(mean, 6),
        "path_length_sd_m": round(sd, 6),
        "lateral_stress_total": round(sum(r.lateral_stress for r in robots), 6),
        "tangential_stress_total": round(sum(r.tangential_stress for r in robots), 6),
        "collisions_total": sum(r.collisions for r in robots),
        "collisions_robot_total": sum(r.collisions_robot for r in robots),
        "collisions_world_total": sum(r.collisions_world for r in robots),
        "per_robot": [r.as_dict() for r in robots],
    }
