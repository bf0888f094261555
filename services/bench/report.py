"""The suite's outputs: report.md (tables, the thesis's numbers beside ours, claim checks, figures),
CSVs (every run; every table cell) and the explored-%-over-time PNGs."""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

from services.bench.aggregate import (
    FLEET_MEASURES,
    ROBOT_MEASURES,
    Bounds,
    Cell,
    bound_rows,
    group_runs,
    mean_cell,
    oracle_defects,
    oracle_time,
    robot_level,
    system_cells,
)
from services.bench.plots import fastest, highest_ep, plot_runs, time_to_reach
from services.bench.thesis_numbers import TABLE_5_1, TABLE_5_2, TABLE_5_3
from services.bench.tour_floors import fleet_floor_lines, one_robot_floor_lines

RUN_FIELDS = [
    "table",
    "world",
    "strategy",
    "robots",
    "seed",
    "done_reason",
    "explored_percent",
    "time_to_explore_s",
    "time_to_95_percent_s",
    "path_length_total_m",
    "path_length_mean_m",
    "path_length_sd_m",
    "lateral_stress_total",
    "tangential_stress_total",
    "collisions_total",
    "wall_s",
    "cpu_s",
]
TITLES = {
    "5.1": "Table 5.1: single robot, thesis-single",
    "5.2": "Table 5.2: multi-robot, fleet level, thesis-multi",
    "5.3": "Table 5.3: multi-robot, robot level (fleet totals / robots), thesis-multi",
}
NOTES = """\
## How to read this

- `explore-lite` re-implements explore_lite (hrnr/m-explore) with its ROS 1 `explore.launch` parameters
  (planner_frequency 0.33, potential_scale 3.0, gain_scale 1.0, min_frontier_size 0.75, progress_timeout
  30.0). It drives through the same planner and controller as `oens`, so only goal selection differs
  (the thesis ran explore_lite with the ROS navigation stack).
- `burgard` is the `oens` robot with Burgard et al.'s (2005) greedy utility-minus-cost assignment on the
  server; `oens-independent` is N `oens` robots with no server.
- `oracle` knows the world and plans with it (shared/strategies/oracle.py). It is the reference for "how
  close to the limit", and should be the fastest system with its robot count: where another strategy with
  as many robots on the same world is faster (to explore or to 95 %), the report's first lines say so as a
  defect of the oracle. "Time / oracle time" is a system's mean time over the one-robot oracle's mean time
  on the same world.
- Every cell is mean ± sample SD over the seeded runs (seeds 1..K). Table 5.3's values are fleet totals
  divided by the number of robots, as in the thesis.
- Absolute times are not comparable with the thesis's: it ran ROS and Gazebo with the navigation stack on
  its own hardware, with its own robot limits, controller, sensor rate and compute latency, while these runs
  step a PyBullet simulator in lockstep with the robots' logic, so computation costs no sim time. Within one
  simulator both sides of a comparison share the world, robot, sensor, planner and controller, so the
  ratios between systems (the thesis's claims are ratios) are comparable.
"""


BOUND_NOTES = """\
- The lower bound ([docs/lower-bound.md](../../lower-bound.md)) is the least time in which the fleet's
  robots could have seen a share of the explorable volume, with the robots' own speed, turn-rate and
  acceleration limits, from their own starts: no system can reach that share sooner. "Lower bound to 95 %"
  is the bound for 95 %; "lower bound at done" is, per run, the bound for the share that run had explored
  when it ended (then averaged); the ratios are per run, then averaged.
"""


def write_runs_csv(summaries: list[dict], path: Path) -> None:
    """Write one row per run."""
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RUN_FIELDS + list(robot_level(summaries[0])), extrasaction="ignore")
        w.writeheader()
        for s in summaries:
            w.writerow({**s, **robot_level(s)})


def _label(key: tuple[str, str, int, str]) -> str:
    return f"{key[3]} ({key[2]} robot{'s' if key[2] > 1 else ''})"


def _table_md(
    systems: dict, measures: list[tuple[str, str]], oracle_s: float | None, bounds: Bounds | None = None
) -> list[str]:
    """Return the markdown rows of one table: a column per system, a row per measure (the lower-bound rows
    when ``bounds`` has them)."""
    cells = {k: system_cells(v) for k, v in systems.items()}
    lines = ["| Measure | " + " | ".join(_label(k) for k in systems) + " |"]
    lines.append("|---" * (len(systems) + 1) + "|")
    for key, label in measures:
        lines.append(f"| {label} | " + " | ".join(str(cells[k][key]) for k in systems) + " |")
    if oracle_s:
        ratios = [f"{cells[k]['time_to_explore_s'].mean / oracle_s:.2f}" for k in systems]
        lines.append("| Time / oracle time | " + " | ".join(ratios) + " |")
    if bounds is not None:
        for label, values in bound_rows(systems, bounds):
            lines.append(f"| {label} | " + " | ".join(values) + " |")
    ended = [_count(cells[k]["ended_by_itself"]) for k in systems]
    lines.append("| Runs that ended by themselves | " + " | ".join(ended) + " |")
    lines.append("| Wall s per run | " + " | ".join(f"{cells[k]['wall_s'].mean:.0f}" for k in systems) + " |")
    return lines


def _count(c: Cell) -> str:
    """Return "hits/runs" of a 0/1 cell."""
    return f"{c.mean * c.n:.0f}/{c.n}"


def _thesis_md(numbers: dict, measures: list[tuple[str, str]]) -> list[str]:
    """Return the thesis's own table for the systems it has."""
    keys = list(numbers)
    lines = ["| Measure (thesis) | " + " | ".join(_label(("", "", n, s)) for s, n in keys) + " |"]
    lines.append("|---" * (len(keys) + 1) + "|")
    for key, label in measures:
        if key in numbers[keys[0]]:
            vals = [f"{numbers[k][key][0]:.2f} ± {numbers[k][key][1]:.2f}" for k in keys]
            lines.append(f"| {label} | " + " | ".join(vals) + " |")
    return lines


def _verdict(ok: bool) -> str:
    return "reproduced" if ok else "**not reproduced**"


def claims_5_1(systems: dict) -> list[str]:
    """Return the check of "a single robot is 38 % faster than explore_lite" at equal or better EP."""
    t_o, t_e = (
        mean_cell(systems, "oens", 1, "time_to_explore_s"),
        mean_cell(systems, "explore-lite", 1, "time_to_explore_s"),
    )
    ep_o, ep_e = (
        mean_cell(systems, "oens", 1, "explored_percent"),
        mean_cell(systems, "explore-lite", 1, "explored_percent"),
    )
    if None in (t_o, t_e, ep_o, ep_e):
        return []
    ratio = t_o.mean / t_e.mean
    ok = ratio <= 0.62 and ep_o.mean >= ep_e.mean
    lines = [
        "- Claim: oens time ≤ 0.62 × explore-lite time at equal or better EP "
        f"(thesis: {855.02 / 1377.39:.2f}). "
        f"Measured: {ratio:.2f}, EP {ep_o.mean:.2f} % vs {ep_e.mean:.2f} %: {_verdict(ok)}."
    ]
    t95_o = mean_cell(systems, "oens", 1, "time_to_95_percent_s")
    t95_e = mean_cell(systems, "explore-lite", 1, "time_to_95_percent_s")
    if t95_o and t95_e and t95_o.n and t95_e.n:
        lines.append(
            f"- To 95 % explored: oens {t95_o.mean:.1f} s, explore-lite {t95_e.mean:.1f} s "
            f"(ratio {t95_o.mean / t95_e.mean:.2f})."
        )
    return lines


def claims_5_2(systems: dict) -> list[str]:
    """Return the checks of time(2) ≤ 0.60 × time(1) and time(3) < time(2), and EP ≥ 97 %."""
    t = {n: mean_cell(systems, "oens", n, "time_to_explore_s") for n in (1, 2, 3)}
    if None in t.values():
        return []
    r2, r3 = t[2].mean / t[1].mean, t[3].mean / t[1].mean
    eps = {n: mean_cell(systems, "oens", n, "explored_percent").mean for n in (1, 2, 3)}
    return [
        f"- Claim: time(2) ≤ 0.60 × time(1) (thesis: {672.62 / 1294.84:.2f}). Measured: {r2:.2f}: "
        f"{_verdict(r2 <= 0.60)}.",
        f"- Claim: three robots 38 % faster than one (thesis: {807.66 / 1294.84:.2f}); the server issue asks "
        f"time(3) < time(2). Measured: time(3)/time(1) = {r3:.2f}, "
        f"time(3)/time(2) = {t[3].mean / t[2].mean:.2f}: "
        f"{_verdict(t[3].mean < t[2].mean)}.",
        "- Explored ≥ 97 %: "
        + ", ".join(f"{n} robot(s) {eps[n]:.2f} %" for n in (1, 2, 3))
        + f": {_verdict(min(eps.values()) >= 97.0)}.",
    ]


def _figures(table: str, systems: dict, out_dir: Path) -> list[str]:
    """Draw the fastest and highest-EP figures of one table; return their markdown links."""
    lines = []
    for kind, pick in (("fastest", fastest), ("highest_ep", highest_ep)):
        picked = []
        for key, runs in systems.items():
            r = pick(runs)
            path = out_dir / r["run_dir"] / "timeline.csv"
            picked.append((f"{_label(key)} seed {r['seed']}", r, path))
        name = f"fig_{table.replace('.', '_')}_{kind}.png"
        plot_runs(picked, f"{TITLES.get(table, table)}: {kind.replace('_', ' ')} run", out_dir / name)
        lines.append(f"![{kind}]({name})")
    return lines


def write_cells_csv(groups: dict, path: Path) -> None:
    """Write one row per (system, measure) with mean, SD and n."""
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["table", "world", "strategy", "robots", "measure", "mean", "sd", "n"])
        for (table, world, robots, strategy), runs in groups.items():
            for measure, c in system_cells(runs).items():
                w.writerow([table, world, strategy, robots, measure, _num(c.mean), _num(c.sd), c.n])


def _num(v: float) -> str:
    return "" if math.isnan(v) else f"{v:.4f}"


def write_report(
    summaries: list[dict],
    out_dir: Path,
    command: str,
    wall_s: float,
    workers: int,
    bounds: Bounds | None = None,
    draw: bool = True,
) -> Path:
    """Write report.md, runs.csv, cells.csv and the figures into ``out_dir``; return report.md's path.

    ``bounds`` (world, robots) -> LowerBound, computed (or read from their cache) when None; ``draw``
    False links the figures already in ``out_dir`` instead of drawing them from the runs' timelines."""
    for r in summaries:
        _add_time_to_95(r, out_dir)
    groups = group_runs(summaries)
    bounds = bounds if bounds is not None else world_bounds(groups)
    write_runs_csv(summaries, out_dir / "runs.csv")
    write_cells_csv(groups, out_dir / "cells.csv")
    runs_k = max(len(v) for v in groups.values())
    defects = oracle_defects(groups, bounds)
    lines = ["# OctoFleet benchmark report", ""]
    if defects:
        lines += ["**Defects found by this report:**", ""] + [f"- {d}" for d in defects] + [""]
    lines += [
        f"Command: `{command}`",
        "",
        f"{len(summaries)} runs ({runs_k} seeds per system) on {workers} worker process(es), "
        f"{wall_s / 60:.1f} min wall in all.",
        "",
        NOTES,
        BOUND_NOTES,
    ]
    if (out_dir / "FINDINGS.md").is_file():
        lines += ["Why claims did or did not reproduce, with the experiments behind the reasons: "
                  "[FINDINGS.md](FINDINGS.md) (written by hand, not by the suite).", ""]
    for table in dict.fromkeys(k[0] for k in groups):
        systems = {k: v for k, v in groups.items() if k[0] == table}
        world = next(iter(systems))[1]
        lines += _table_section(table, systems, oracle_time(groups, world), out_dir, bounds, draw)
    path = out_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _add_time_to_95(summary: dict, out_dir: Path) -> None:
    """Add the time to 95 % explored from the run's timeline, when it has one and got there: it compares
    systems that stop at different final explored percentages."""
    path = out_dir / summary.get("run_dir", "-") / "timeline.csv"
    t = time_to_reach(path, 95.0) if path.is_file() else None
    if t is not None:
        summary["time_to_95_percent_s"] = t


def _table_section(
    table: str, systems: dict, oracle_s: float | None, out_dir: Path, bounds: Bounds, draw: bool = True
) -> list[str]:
    """Return the markdown of one table (and of Table 5.3 after Table 5.2), figures included."""
    lines = [f"## {TITLES.get(table, f'Comparison on {table}')}", ""]
    lines += _table_md(systems, FLEET_MEASURES, oracle_s, bounds) + [""]
    floors = one_robot_floor_lines(systems) + fleet_floor_lines(systems)
    lines += floors + ([""] if floors else [])
    if table == "5.1":
        lines += _thesis_md(TABLE_5_1, FLEET_MEASURES) + [""] + claims_5_1(systems) + [""]
    if table == "5.2":
        lines += _thesis_md(TABLE_5_2, FLEET_MEASURES) + [""] + claims_5_2(systems) + [""]
        lines += [f"## {TITLES['5.3']}", ""] + _table_md(systems, ROBOT_MEASURES, None) + [""]
        lines += _thesis_md(TABLE_5_3, ROBOT_MEASURES) + [""]
    return lines + (_figures(table, systems, out_dir) if draw else _figure_links(table, out_dir)) + [""]


def _figure_links(table: str, out_dir: Path) -> list[str]:
    """Return the markdown links of the table's figures already drawn in ``out_dir``."""
    names = [f"fig_{table.replace('.', '_')}_{kind}.png" for kind in ("fastest", "highest_ep")]
    return [f"![{n[:-4].split('_', 3)[-1]}]({n})" for n in names if (out_dir / n).is_file()]


def world_bounds(groups: dict) -> Bounds:
    """Return the lower bound of every (world, robots) in ``groups``, from the bound cache when it has it."""
    from services.runner.episode import EpisodeConfig
    from services.worlds import load_world
    from sim.lower_bound import BoundInputs, cache_path, cached_lower_bound
    from sim.truth import TruthSettings

    out: Bounds = {}
    for _table, world, robots, _strategy in groups:
        if (world, robots) in out:
            continue
        w = load_world(world)
        sim = EpisodeConfig(w, robots, "oens", 0).sim  # the episodes' own sensor and body
        truth = TruthSettings.of_body(sim.body, sensor=sim.sensor)
        inputs = BoundInputs(robots=robots, truth=truth)
        if not cache_path(w, inputs).exists():
            print(f"lower bound of {world} with {robots} robot(s): computing (cached after)", file=sys.stderr)
        out[(world, robots)] = cached_lower_bound(w, inputs)
    return out


def read_runs_csv(path: Path) -> list[dict]:
    """Return the runs of a runs.csv as summaries (numbers as floats, robots and seed as ints)."""
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    text = {"table", "world", "strategy", "done_reason", "run_dir"}
    out = []
    for row in rows:
        out.append({k: (v if k in text else _number(v)) for k, v in row.items() if v != ""})
    return out


def _number(text: str) -> int | float:
    """Return a CSV cell as the int or float it was written from."""
    try:
        return int(text)
    except ValueError:
        return float(text)


def rewrite_report(out_dir: Path) -> Path:
    """Re-write ``out_dir``/report.md from its committed runs.csv and manifest.json, no episode re-run.

    The figures already drawn are linked, not drawn again (the runs' timelines are not committed)."""
    import json

    manifest = json.loads((out_dir / "manifest.json").read_text())
    summaries = read_runs_csv(out_dir / "runs.csv")
    cmd = manifest["command"]
    workers = int(cmd.split("--workers")[1].split()[0]) if "--workers" in cmd else 1
    return write_report(summaries, out_dir, manifest["command"], manifest["wall_s"], workers, draw=False)


def bound_lines(specs: list[str]) -> list[str]:
    """Return a markdown table of the lower bound of each ``WORLD[:N,N..]`` (robot counts, default 1)."""
    groups = {}
    for spec in specs:
        world, _, counts = spec.partition(":")
        for n in [int(c) for c in counts.split(",")] if counts else [1]:
            groups[("", world, n, "")] = []
    bounds = world_bounds(groups)
    lines = ["| World | Robots | Voxels | 50 % (s) | 95 % (s) | 99 % (s) | 100 % (s) |", "|---" * 7 + "|"]
    for (world, n), b in bounds.items():
        q = " | ".join(f"{b.lower_bound_s(p):.2f}" for p in (0.5, 0.95, 0.99, 1.0))
        lines.append(f"| {world} | {n} | {len(b.times_s)} | {q} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    """``python -m services.bench.report DIR``: re-write DIR/report.md with the current columns;
    ``python -m services.bench.report --bounds WORLD[:N,N..] ...``: print the worlds' lower bounds."""
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--bounds"] and len(args) > 1:
        print("\n".join(bound_lines(args[1:])))
        return 0
    if len(args) != 1:
        print("usage: python -m services.bench.report DIR (with runs.csv and manifest.json)\n"
              "       python -m services.bench.report --bounds WORLD[:N,N..] ...", file=sys.stderr)
        return 2
    print(rewrite_report(Path(args[0])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
