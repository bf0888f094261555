"""How far the shared min-makespan solver (shared/routing/ortools_routing.py, guided local search under
its time limit) lands from the optimum on 12 random 3-robot, 6-viewpoint Euclidean instances.

Run: .venv/bin/python docs/results/routing/solver_gap.py
"""

import numpy as np

from shared.routing import ortools_routing as orr

gaps = []
for seed in range(12):
    rng = np.random.default_rng(seed)
    robots, goals = rng.uniform(-4, 4, (3, 2)), rng.uniform(-4, 4, (6, 2))
    sc = np.hypot(*(goals[None] - robots[:, None]).transpose(2, 0, 1))
    c = np.hypot(*(goals[None] - goals[:, None]).transpose(2, 0, 1))
    best = max(orr.route_costs(orr._exact_min_makespan(sc, c), sc, c))
    got = orr.min_makespan_routes(sc, c, orr.RoutingSettings(time_limit_s=0.05, exact_small=False)).makespan_s
    gaps.append(got / best - 1.0)
print("gap per instance:", [round(g, 3) for g in gaps])
missed = sum(g > 1e-6 for g in gaps)
print(f"missed the optimum: {missed}/12, worst +{max(gaps):.1%}, mean +{np.mean(gaps):.1%}")
