"""``random-walk``: a baseline that drives to random points of the area until a time budget is spent."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shared.strategies.base import ExplorationContext, ExplorationStrategy, register

# Random points drawn per candidate wanted: most of the area's bounding box may lie outside a rotated area.
DRAWS_PER_CANDIDATE = 4


@dataclass(frozen=True)
class RandomWalkSettings:
    """The sim-time budget (s) and how many random goals are offered per round."""

    budget_s: float = 300.0
    n_candidates: int = 8


@register
class RandomWalk(ExplorationStrategy):
    """Uniformly random goals inside the boundary; ends after ``budget_s`` of sim time."""

    name = "random-walk"
    Settings = RandomWalkSettings
    coordinator = None
    scan_on_arrival = False

    def __init__(self, settings: RandomWalkSettings | None = None) -> None:
        super().__init__(settings)
        self.budget_s = self.settings.budget_s
        self.n_candidates = self.settings.n_candidates

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return a few random in-area points, or none once the budget is spent."""
        if ctx.now_s >= self.budget_s:
            return np.zeros((0, 3))
        area = ctx.boundary.aabb_local()
        pts = ctx.rng.uniform(area.lo, area.hi, size=(self.n_candidates * DRAWS_PER_CANDIDATE, 3))
        pts = pts[ctx.boundary.contains_xy(pts)][: self.n_candidates]
        return ctx.unreachable.filter(pts) if len(pts) else pts
