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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.coordination.coordinator import Coordinator, register
from shared.sensor import SensorSpec

CLOSE_PENALTY = 1e6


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
) -> list[int]:
    """Return each robot's target index, chosen greedily by utility minus β·normalised travel cost."""
    d = np.hypot(
        robots_xy[:, None, 0] - targets_xy[None, :, 0], robots_xy[:, None, 1] - targets_xy[None, :, 1]
    )
    cost = d / max(float(d.max()), 1e-9) + np.where(d < min_goal_distance_m, CLOSE_PENALTY, 0.0)
    utility = np.ones(len(targets_xy))
    out = [-1] * len(robots_xy)
    for _ in range(len(robots_xy)):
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

    def assign(
        self, goals: np.ndarray, robots: dict[str, tuple[float, float]]
    ) -> dict[str, np.ndarray | None]:
        """Return each robot's target (None for all when there is no target)."""
        names = sorted(robots)
        if len(goals) == 0 or not names:
            return {n: None for n in names}
        xy = np.array([robots[n] for n in names], dtype=float)
        picks = greedy_assignment(goals[:, :2], xy, self.beta, self.sensor_range_m, self.min_goal_distance_m)
        return {n: goals[t] for n, t in zip(names, picks, strict=True)}
