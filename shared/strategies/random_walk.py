"""``random-walk``: a baseline that drives to random points of the area until a time budget is spent."""

from __future__ import annotations

import numpy as np

from shared.strategies.base import ExplorationContext, ExplorationStrategy, register


@register
class RandomWalk(ExplorationStrategy):
    """Uniformly random goals inside the boundary; ends after ``budget_s`` of sim time."""

    name = "random-walk"
    coordinator = None
    scan_on_arrival = False

    def __init__(self, budget_s: float = 300.0, n_candidates: int = 8) -> None:
        self.budget_s = budget_s
        self.n_candidates = n_candidates

    def candidates(self, ctx: ExplorationContext) -> np.ndarray:
        """Return a few random in-area points, or none once the budget is spent."""
        if ctx.now_s >= self.budget_s:
            return np.zeros((0, 3))
        area = ctx.boundary.aabb_local()
        pts = ctx.rng.uniform(area.lo, area.hi, size=(self.n_candidates * 4, 3))
        pts = pts[ctx.boundary.contains_xy(pts)][: self.n_candidates]
        return ctx.unreachable.filter(pts) if len(pts) else pts
