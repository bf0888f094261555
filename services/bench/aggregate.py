"""Mean and SD over seeded runs, per system: the cells of the report's tables."""

from __future__ import annotations

import statistics
from dataclasses import dataclass

# (key, label): fleet-level measures (Tables 5.1, 5.2) and robot-level ones (Table 5.3).
FLEET_MEASURES = [
    ("explored_percent", "Explored Percentage"),
    ("time_to_explore_s", "Time to explore (s)"),
    ("time_to_95_percent_s", "Time to 95 % explored (s)"),
    ("path_length_total_m", "Total Path Length (m)"),
    ("lateral_stress_total", "Lateral Stress (Ns)"),
    ("tangential_stress_total", "Tangential Stress (Ns)"),
    ("collisions_total", "Collisions"),
]
ROBOT_MEASURES = [
    ("path_length_per_robot_m", "Total Path Length (m)"),
    ("lateral_stress_per_robot", "Lateral Stress (Ns)"),
    ("tangential_stress_per_robot", "Tangential Stress (Ns)"),
]


@dataclass(frozen=True)
class Cell:
    """Mean and sample SD of one measure over the runs of one system."""

    mean: float
    sd: float
    n: int

    def __str__(self) -> str:
        return "–" if self.n == 0 else f"{self.mean:.2f} ± {self.sd:.2f}"


def cell(values: list[float]) -> Cell:
    """Return the mean and sample SD (0 for a single run)."""
    if not values:
        return Cell(float("nan"), float("nan"), 0)
    sd = statistics.stdev(values) if len(values) > 1 else 0.0
    return Cell(statistics.fmean(values), sd, len(values))


def robot_level(summary: dict) -> dict[str, float]:
    """Return the measures averaged over the fleet's robots (Table 5.3's "per robot" values)."""
    n = max(1, int(summary["robots"]))
    return {
        "path_length_per_robot_m": summary["path_length_total_m"] / n,
        "lateral_stress_per_robot": summary["lateral_stress_total"] / n,
        "tangential_stress_per_robot": summary["tangential_stress_total"] / n,
    }


def system_key(summary: dict) -> tuple[str, str, int, str]:
    """Return (table, world, robots, strategy) of a run's summary."""
    return summary["table"], summary["world"], int(summary["robots"]), summary["strategy"]


def group_runs(summaries: list[dict]) -> dict[tuple[str, str, int, str], list[dict]]:
    """Return the runs of each system, seeds ascending, systems in first-seen order."""
    out: dict[tuple[str, str, int, str], list[dict]] = {}
    for s in summaries:
        out.setdefault(system_key(s), []).append(s)
    return {k: sorted(v, key=lambda s: s["seed"]) for k, v in out.items()}


def system_cells(runs: list[dict]) -> dict[str, Cell]:
    """Return every measure's cell for one system's runs."""
    rows = [{**r, **robot_level(r)} for r in runs]
    keys = [k for k, _ in FLEET_MEASURES + ROBOT_MEASURES] + ["wall_s", "cpu_s"]
    out = {k: cell([float(r[k]) for r in rows if k in r]) for k in keys}
    out["ended_by_itself"] = cell([1.0 if r["done_reason"] == "no_goals" else 0.0 for r in rows])
    return out


def oracle_time(groups: dict, world: str) -> float | None:
    """Return the mean time of the one-robot oracle on ``world``, if it ran."""
    for (_table, w, robots, strategy), runs in groups.items():
        if w == world and robots == 1 and strategy == "oracle":
            return system_cells(runs)["time_to_explore_s"].mean
    return None
