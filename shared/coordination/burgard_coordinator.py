"""Coordinated multi-robot exploration after Burgard, Moors, Stachniss and Schneider (2005), Table I.

Every target starts with utility U = 1. While a robot has no target, pick the (robot, target) pair that
maximises U_t − β·V_t^i, give t to robot i, and discount the utility of every target t' within sensor
range of t by P(d) = 1 − d / range (so t itself drops by 1): what a robot will see there is worth less
to the others.

Two choices where the paper's setting differs from ours, both documented:
- Targets are the server's Algorithm-1 cluster goals on the merged map (the Coordinator interface hands
  over goals and robot positions only), not frontier cells; they mark the same unexplored boundary.
- V_t^i is the straight-line distance from robot i to t divided by the largest such distance this round
  (the paper uses value-iteration path costs scaled alike); β = 1.
As for the Voronoi coordinator, targets closer to a robot than ``min_goal_distance_m`` rank last for it
(the depth sensor cannot see the floor that close).

The server runs the assignment every cycle, but Table I assigns a target only to a robot that has none.
So a robot keeps its target while that target is still a candidate (``keep_goals``), and its discount is
taken before the others choose. Without that, the pick flips as robots move: the costs are normalised by
the round's largest distance, and a target comes within ``min_goal_distance_m`` as its robot nears it. On
workshop-unseen with 2 robots (seed 1) both robots then swapped between two or three targets every few
seconds for 500 s, reached none, and the fleet never ended (docs/results/unseen/FINDINGS.md, session 19).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.coordination.coordinator import Coordinator, register
from shared.sensor import SensorSpec

CLOSE_PENALTY = 1e6
KEEP_MATCH_M = 1e-6  # a candidate this close (per coordinate, m) to last round's target is that target


def visibility_discount(targets_xy: np.ndarray, chosen: int, sensor_range_m: float) -> np.ndarray:
    """Return P(||t − t'||) for every target: 1 − d/range within the sensor range, else 0."""
    d = np.hypot(targets_xy[:, 0] - targets_xy[chosen, 0], targets_xy[:, 1] - targets_xy[chosen, 1])
    return np.where(d < sensor_range_m, 1.0 - d / sensor_range_m, 0.0)


def greedy_assignment(
    targets_xy: np.ndarray,
    robots_xy: np.ndarray,
    beta: float,
    sensor_range_m: float,
    min_goal_distance_m: float = 0.0,
    kept: dict[int, int] | None = None,
) -> list[int]:
    """Return each robot's target index, chosen greedily by utility minus β·normalised travel cost;
    ``kept`` (robot index: target index) are robots that keep a target: theirs are discounted first."""
    d = np.hypot(
        robots_xy[:, None, 0] - targets_xy[None, :, 0], robots_xy[:, None, 1] - targets_xy[None, :, 1]
    )
    cost = d / max(float(d.max()), 1e-9) + np.where(d < min_goal_distance_m, CLOSE_PENALTY, 0.0)
    utility = np.ones(len(targets_xy))
    out = [-1] * len(robots_xy)
    for i, t in sorted((kept or {}).items()):
        out[i] = t
        utility -= visibility_discount(targets_xy, t, sensor_range_m)
    for _ in range(len(robots_xy) - sum(t >= 0 for t in out)):
        score = utility[None, :] - beta * cost
        score[[i for i, t in enumerate(out) if t >= 0], :] = -np.inf
        i, t = np.unravel_index(int(np.argmax(score)), score.shape)
        out[int(i)] = int(t)
        utility -= visibility_discount(targets_xy, int(t), sensor_range_m)
    return out


@dataclass(frozen=True)
class BurgardSettings:
    """β (the weight of travel cost against utility), the discount's range, and the near-goal rule (m)."""

    beta: float = 1.0
    sensor_range_m: float = SensorSpec().max_range_m
    min_goal_distance_m: float = 0.8
    keep_goals: bool = True  # a robot keeps its target while that target is still a candidate


@register
class BurgardCoordinator(Coordinator):
    """Greedy utility-minus-cost assignment with the visibility discount."""

    name = "burgard"
    Settings = BurgardSettings

    def __init__(self, settings: BurgardSettings | None = None) -> None:
        super().__init__(settings)
        self.beta = self.settings.beta
        self.sensor_range_m = self.settings.sensor_range_m
        self.min_goal_distance_m = self.settings.min_goal_distance_m
        self.keep_goals = self.settings.keep_goals
        self.current: dict[str, np.ndarray] = {}  # each robot's target of the last round

    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return each robot's target (None for all when there is no target)."""
        names = sorted(robots)
        if len(goals) == 0 or not names:
            self.current = {}
            return {n: None for n in names}
        xy = np.array([robots[n] for n in names], dtype=float)
        kept = self._kept(goals, names)
        s = self
        picks = greedy_assignment(goals[:, :2], xy, s.beta, s.sensor_range_m, s.min_goal_distance_m, kept)
        out = {n: goals[t] for n, t in zip(names, picks, strict=True)}
        self.current = dict(out)
        return out

    def _kept(self, goals: np.ndarray, names: list[str]) -> dict[int, int]:
        """Return (robot index: target index) for the robots whose last target is still a candidate (each
        target kept by one robot only)."""
        kept: dict[int, int] = {}
        if not self.keep_goals:
            return kept
        for i, name in enumerate(names):
            prev = self.current.get(name)
            if prev is None:
                continue
            match = np.flatnonzero(np.all(np.abs(goals - prev) < KEEP_MATCH_M, axis=1))
            if len(match) and int(match[0]) not in kept.values():
                kept[i] = int(match[0])
        return kept
