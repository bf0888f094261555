"""A bench run's summary as the suites write it, for report tests: one system's seeded run."""

from __future__ import annotations


def run_summary(strategy: str, seed: int, t: float, t95: float, ep: float = 99.0, robots: int = 1) -> dict:
    """Return the summary of one run of ``strategy`` on world "w" (table "w") that ended by itself."""
    return {
        "table": "w", "world": "w", "strategy": strategy, "robots": robots, "seed": seed,
        "done_reason": "no_goals",
        "explored_percent": ep, "time_to_explore_s": t, "time_to_95_percent_s": t95,
        "path_length_total_m": 10.0, "path_length_mean_m": 10.0, "path_length_sd_m": 0.0,
        "lateral_stress_total": 1.0, "tangential_stress_total": 1.0, "collisions_total": 0,
        "wall_s": 1.0, "cpu_s": 1.0,
    }  # fmt: skip
