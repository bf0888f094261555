"""The thesis's coordinator (§4.2.4): Voronoi partition of the goals (Algorithm 2), then each robot's
nearest goal in its own cell (Algorithm 3).

Four additions, all switchable: a robot keeps its goal while that goal is still a candidate (without this
the nearest goal changes as the robot moves, and it never arrives); goals closer to a robot than
``min_goal_distance_m`` rank last when a new goal is chosen (the depth sensor cannot see the floor that
close, so such a goal is better seen from further away); a robot whose cell is empty takes the nearest
goal that no other robot was given, instead of idling; and (off by default) no robot is sent to a goal
within ``others_clear_m`` of another robot, whose body stands on that floor and hides it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.coordination.coordinator import Coordinator, register
from shared.coordination.voronoi import assign_goals_to_robots, nearest_goal_in_cell


@dataclass(frozen=True)
class VoronoiSettings:
    """The additions' switches; lengths in metres."""

    min_goal_distance_m: float = 0.8  # goals closer than this rank last (the sensor cannot see that close)
    fill_empty_cells: bool = True  # a robot with an empty cell takes the nearest goal nobody was given
    keep_goals: bool = True  # a robot keeps its goal while that goal is still a candidate
    exclusive_m: float = 1.0  # a filling-in robot takes no goal this close to one already chosen
    # A goal this close to another robot is not given (0 = off): the floor under a robot and its sensor's
    # blind disk (0.45 m minimum range) stay unknown while it stands there, and it stands in the way. The
    # robot standing there may still take it (it ranks last for it, as any goal within min_goal_distance_m).
    others_clear_m: float = 0.0


@register
class VoronoiCoordinator(Coordinator):
    """Algorithms 2 and 3."""

    name = "voronoi"
    Settings = VoronoiSettings

    def __init__(self, settings: VoronoiSettings | None = None) -> None:
        super().__init__(settings)
        s = self.settings
        self.min_goal_distance_m = s.min_goal_distance_m
        self.fill_empty_cells = s.fill_empty_cells
        self.keep_goals = s.keep_goals
        self.exclusive_m = s.exclusive_m
        self.others_clear_m = s.others_clear_m
        self.current: dict[str, np.ndarray] = {}

    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return each robot's goal from its Voronoi cell (None for an empty cell unless filled)."""
        out: dict[str, np.ndarray | None] = {name: None for name in robots}
        if len(goals) == 0 or not robots:
            return out
        cells = assign_goals_to_robots(goals, robots)
        under = self._under_others(goals, robots)
        taken = self._kept(goals, robots, out, under)
        for name in sorted(robots):
            if out[name] is not None:
                continue
            chosen = [g for g in out.values() if g is not None]
            pool = self._away_from(goals, np.setdiff1d(cells[name], list(taken | under[name])), chosen)
            idx = self._nearest(goals, pool, robots[name])
            if idx is not None:
                out[name] = goals[idx]
                taken.add(idx)
        if self.fill_empty_cells:
            free = np.array([i for i in range(len(goals)) if i not in taken], dtype=int)
            for name in sorted(robots):
                chosen = [g for g in out.values() if g is not None]
                pool = self._away_from(goals, np.setdiff1d(free, list(under[name])), chosen)
                if out[name] is None and len(pool):
                    idx = self._nearest(goals, pool, robots[name])
                    out[name] = goals[idx]
                    free = free[free != idx]
        self.current = {n: g for n, g in out.items() if g is not None}
        return out

    def _under_others(self, goals: np.ndarray, robots: dict[str, tuple[float, float]]) -> dict[str, set[int]]:
        """Return, per robot, the indices of the goals within ``others_clear_m`` of any other robot."""
        out: dict[str, set[int]] = {name: set() for name in robots}
        if self.others_clear_m <= 0.0 or len(robots) < 2:
            return out
        names = sorted(robots)
        xy = np.array([robots[n] for n in names], dtype=float)
        dist_m = np.hypot(goals[:, None, 0] - xy[None, :, 0], goals[:, None, 1] - xy[None, :, 1])
        near = dist_m < self.others_clear_m
        for j, name in enumerate(names):
            others = np.delete(near, j, axis=1)
            out[name] = set(np.flatnonzero(others.any(axis=1)).tolist())
        return out

    def _kept(self, goals: np.ndarray, robots: dict, out: dict, under: dict[str, set[int]]) -> set[int]:
        """Give each robot back its previous goal where that is still a candidate and no other robot stands
        on it; return their indices."""
        taken: set[int] = set()
        if not self.keep_goals:
            return taken
        for name in sorted(robots):
            prev = self.current.get(name)
            if prev is None:
                continue
            match = np.flatnonzero(np.all(np.abs(goals - prev) < 1e-6, axis=1))
            if len(match) and int(match[0]) not in taken and int(match[0]) not in under[name]:
                out[name] = goals[int(match[0])]
                taken.add(int(match[0]))
        return taken

    def _away_from(self, goals: np.ndarray, indices: np.ndarray, chosen: list[np.ndarray]) -> np.ndarray:
        """Return the indices whose goals lie further than ``exclusive_m`` from every chosen goal: a robot
        filling in must not drive to where another robot is already going."""
        if not chosen or len(indices) == 0:
            return indices
        c = np.asarray(chosen)
        d = np.hypot(goals[indices, None, 0] - c[None, :, 0], goals[indices, None, 1] - c[None, :, 1]).min(
            axis=1
        )
        return indices[d > self.exclusive_m]

    def _nearest(self, goals: np.ndarray, indices: np.ndarray, xy: tuple[float, float]) -> int | None:
        """Return the index (from ``indices``) of the nearest observable goal (Algorithm 3), or None."""
        return nearest_goal_in_cell(goals, indices, xy, self.min_goal_distance_m)
