"""Mean and SD over seeded runs, per system: the cells of the report's tables."""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from shared.lower_bound import LowerBound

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


def mean_cell(systems: dict, strategy: str, robots: int, key: str) -> Cell | None:
    """Return one measure's cell of the system running ``strategy`` with ``robots``, if it ran."""
    for (_t, _w, n, s), runs in systems.items():
        if s == strategy and n == robots:
            return system_cells(runs)[key]
    return None


def oracle_time(groups: dict, world: str) -> float | None:
    """Return the mean time of the one-robot oracle on ``world``, if it ran."""
    for (_table, w, robots, strategy), runs in groups.items():
        if w == world and robots == 1 and strategy == "oracle":
            return system_cells(runs)["time_to_explore_s"].mean
    return None


# (world, robots) -> the world's lower bound for that many robots (sim/lower_bound.py's LowerBound).
Bounds = dict[tuple[str, int], "LowerBound"]
REFERENCE = "oracle"
PERCENT = 100.0


def _bound_of(bounds: Bounds, key: tuple[str, str, int, str]) -> LowerBound | None:
    """Return the bound of a system's (world, robots), if known."""
    return bounds.get((key[1], key[2]))


def _ratio_cell(runs: list[dict], time_key: str, bound_s) -> Cell:
    """Return the cell of time / bound over the runs that have the time and a positive bound."""
    values = []
    for r in runs:
        b = bound_s(r)
        if time_key in r and b > 0:
            values.append(float(r[time_key]) / b)
    return cell(values)


def _done_bound_s(bound: LowerBound, run: dict) -> float:
    """Return the bound for the share a run had explored when it ended."""
    return bound.lower_bound_s(min(max(float(run["explored_percent"]) / PERCENT, 1e-9), 1.0))


def bound_rows(systems: dict, bounds: Bounds) -> list[tuple[str, list[str]]]:
    """Return the lower-bound rows of a table: (label, one value per system)."""
    rows: dict[str, list[str]] = {
        "Lower bound to 95 % (s)": [],
        "Time to 95 % / lower bound": [],
        "Lower bound at done (s)": [],
        "Time to explore / lower bound at done": [],
        "Lower bound to 100 % (s)": [],
    }
    for key, runs in systems.items():
        b = _bound_of(bounds, key)
        if b is None:
            for v in rows.values():
                v.append("–")
            continue
        b95 = b.lower_bound_s(0.95)
        rows["Lower bound to 95 % (s)"].append(f"{b95:.2f}")
        ratio95 = _ratio_cell(runs, "time_to_95_percent_s", lambda _r, b95=b95: b95)
        rows["Time to 95 % / lower bound"].append(str(ratio95))
        rows["Lower bound at done (s)"].append(str(cell([_done_bound_s(b, r) for r in runs])))
        rows["Time to explore / lower bound at done"].append(
            str(_ratio_cell(runs, "time_to_explore_s", lambda r, b=b: _done_bound_s(b, r)))
        )
        rows["Lower bound to 100 % (s)"].append(f"{b.lower_bound_s(1.0):.2f}")
    return list(rows.items())


def _seed_wins(runs: list[dict], oracle_runs: list[dict], key: str) -> list[tuple]:
    """Return (seed, run's time, oracle's time) where a run beats the oracle's run of the same seed."""
    oracle = {r["seed"]: _seconds(r.get(key)) for r in oracle_runs}
    out = []
    for r in runs:
        mine, ref = _seconds(r.get(key)), oracle.get(r["seed"])
        if mine is not None and ref is not None and mine < ref:
            out.append((r["seed"], mine, ref))
    return out


def _seconds(value) -> float | None:
    """Return a run's time as a float, None where it has none (not reached: an empty CSV cell)."""
    if value is None or value == "":
        return None
    return float(value)


def oracle_defects(groups: dict, bounds: Bounds) -> list[str]:
    """Return the report's defect lines: a strategy faster than the oracle with as many robots on the same
    world (to explore or to 95 %), and a run faster than the lower bound (a defect of the bound)."""
    out = []
    measures = (("time_to_explore_s", "to explore"), ("time_to_95_percent_s", "to 95 %"))
    for (table, world, robots, strategy), runs in groups.items():
        if strategy != REFERENCE:
            continue
        oracle = system_cells(runs)
        for (t2, w2, n2, s2), other in groups.items():
            if (t2, w2, n2) != (table, world, robots) or s2 == REFERENCE:
                continue
            mine = system_cells(other)
            for key, label in measures:
                if mine[key].n and oracle[key].n and mine[key].mean < oracle[key].mean:
                    out.append(
                        f"Defect of the oracle: {s2} ({n2} robot(s), {w2}) is faster {label} than "
                        "the oracle: "
                        f"{mine[key].mean:.1f} s vs {oracle[key].mean:.1f} s (table {table})."
                    )
                elif wins := _seed_wins(other, runs, key):
                    out.append(
                        f"Defect of the oracle, seed by seed: {s2} ({n2} robot(s), {w2}) is faster {label} "
                        "than the oracle's run of the same seed on seed "
                        + ", ".join(f"{seed} ({a:.1f} s vs {b:.1f} s)" for seed, a, b in wins)
                        + f" (table {table})."
                    )
    for (world, robots), b in bounds.items():
        if b.unwitnessed:
            out.append(
                f"Defect of the lower bound: on {world} with {robots} robot(s), {b.unwitnessed} explorable "
                "voxels "
                "had no place that could see them (counted as seen at 0 s, which keeps it a bound)."
            )
    for key, runs in groups.items():
        b = _bound_of(bounds, key)
        if b is None:
            continue
        for r in runs:
            slow95 = "time_to_95_percent_s" in r and float(r["time_to_95_percent_s"]) < b.lower_bound_s(0.95)
            if slow95 or float(r["time_to_explore_s"]) < _done_bound_s(b, r):
                out.append(
                    f"Defect of the lower bound: {key[3]} ({key[2]} robot(s), {key[1]}) seed {r['seed']} "
                    "is faster than the bound."
                )
    return out
